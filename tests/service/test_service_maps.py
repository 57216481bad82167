"""Real maps over HTTP: ``POST /v1/maps`` on a real ``tcfpp serve``, then ``map_id``.

The answer's path is checked against a distance transform of the PGM the client sent, not
against anything the server computed.
"""

from __future__ import annotations

import io
import itertools
import math
import socket
from pathlib import Path

import httpx
import numpy as np
import pytest
from PIL import Image
from scipy import ndimage
from test_service_serve import _serve, _stop

from tcfpp_core.maps.mapio.mapserver import read_pgm

pytestmark = pytest.mark.service

DATA = Path(__file__).resolve().parents[1] / "data" / "maps"
YAML = (DATA / "tb3_sandbox.yaml").read_bytes()
PGM = (DATA / "tb3_sandbox.pgm").read_bytes()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _clearance(path: list[list[float]]) -> float:
    """Least distance [m] from ``path`` (map frame) to a blocked pixel centre of the PGM."""
    pixels, _ = read_pgm(PGM)
    blocked = pixels[::-1] < 250
    sub = 5
    h = 0.05 / sub
    dist = ndimage.distance_transform_edt(~np.kron(blocked, np.ones((sub, sub), bool))) * h
    worst = math.inf
    for (ax, ay), (bx, by) in itertools.pairwise(path):
        for t in np.linspace(0, 1, max(2, math.ceil(math.dist((ax, ay), (bx, by)) / 0.005))):
            x, y = ax + t * (bx - ax) + 10.0, ay + t * (by - ay) + 10.0
            worst = min(worst, float(dist[int(y / h), int(x / h)]))
    return worst + h


def _problem_fields(**extra: object) -> dict[str, object]:
    return {
        "robot": {"radius": 0.15, "clearance": 0.1},
        "start": {"x": -1.6, "y": -0.55},
        "goal": {"x": 0.55, "y": 0.55, "theta": 1.2},
        "cable": {"base": [-1.6, -1.6], "length": 12.0},
        **extra,
    }


def _check_problem(r: httpx.Response, status: int, field: str) -> None:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    assert field in [e["field"] for e in r.json()["errors"]], r.text


def test_post_a_map_then_plan_evaluate_and_list_by_map_id(tmp_path: Path) -> None:
    port = _free_port()
    proc = _serve(tmp_path / "data", port, tmp_path / "serve.log")
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=120) as c:
            files = {"yaml": ("tb3_sandbox.yaml", YAML), "image": ("tb3_sandbox.pgm", PGM)}
            r = c.post("/v1/maps", files=files, params={"name": "sandbox"})
            assert r.status_code == 201, r.text
            stored = r.json()
            map_id = stored["id"]
            assert r.headers["location"] == f"/v1/maps/{map_id}"
            assert len(stored["obstacles"]) == 9 and "boundary" in stored["map"]
            # the same map again: the same id, nothing new
            again = c.post("/v1/maps", files=files, params={"name": "sandbox"})
            assert again.status_code == 200 and again.json()["id"] == map_id
            listed = [m for m in c.get("/v1/maps").json() if m.get("stored")]
            assert [(m["id"], m["name"], m["obstacles"]) for m in listed] == [
                (map_id, "sandbox", 9)
            ]
            assert c.get(f"/v1/maps/{map_id}").json()["map"] == stored["map"]
            # its picture, and a plan on it as a picture: PNGs with the obstacles' grey fill
            for url, call in (
                (f"/v1/maps/{map_id}?format=png", lambda u: c.get(u)),
                (
                    "/v1/reference-paths?format=png",
                    lambda u: c.post(u, json=_problem_fields(map_id=map_id)),
                ),
            ):
                pic = call(url)
                assert pic.status_code == 200 and pic.headers["content-type"] == "image/png", url
                rgb = np.asarray(Image.open(io.BytesIO(pic.content)).convert("RGB")).astype(int)
                assert rgb.shape == (800, 800, 3)
                assert (np.abs(rgb - 115) <= 6).all(axis=2).sum() > 200, url
            assert c.get("/v1/maps/m-nope?format=png").status_code == 404

            r = c.post("/v1/reference-paths", json=_problem_fields(map_id=map_id))
            assert r.status_code == 200, r.text
            out = r.json()
            assert out["feasible"] is True and out["frame_id"] == "map"
            pts = out["reference_path"]
            assert pts[0] == pytest.approx([-1.6, -0.55]) and pts[-1] == pytest.approx([0.55, 0.55])
            assert out["path"]["poses"][-1]["yaw"] == pytest.approx(1.2)
            assert _clearance(pts) >= 0.25 - 0.01
            guide = [[p["x"], p["y"]] for p in out["guide"]["poses"]]
            assert _clearance(guide) >= 0.25 - 0.01

            # tracking the guide (map frame) on the stored map touches nothing
            ev = c.post(
                "/v1/evaluations",
                json={"problem": _problem_fields(map_id=map_id), "path": guide},
            )
            assert ev.status_code == 200, ev.text
            m = ev.json()["metrics"]
            assert m["reached_goal"] is True and m["robot_obstacle_steps"] == 0

            # a mission on the stored map
            mission = {
                "map_id": map_id,
                "robot": {"radius": 0.15},
                "cable": {"base": [-1.6, -1.6], "length": 12.0},
                "start": {"x": -1.6, "y": -0.55},
            }
            r = c.post("/v1/missions", json=mission)
            assert r.status_code == 201, r.text
            created = r.json()
            assert created["problem"]["map"]["obstacles"] == stored["map"]["obstacles"]
            assert created["state"]["pose"][:2] == pytest.approx([-1.6, -0.55])
            assert created["state"]["cable"]["base"] == pytest.approx([-1.6, -1.6])
            # its legs and reports speak the map's frame, as every answer does (the grid
            # frame lies 10 m off it)
            mid = created["id"]
            leg = c.post(f"/v1/missions/{mid}/legs", json={"goal": {"x": 0.55, "y": 0.55}})
            assert leg.status_code == 201, leg.text
            plan = leg.json()
            assert plan["goal"] == pytest.approx({"x": 0.55, "y": 0.55})
            assert plan["guide"][0] == pytest.approx([-1.6, -0.55], abs=1e-6)
            assert plan["guide"][-1] == pytest.approx([0.55, 0.55], abs=1e-6)
            assert _clearance(plan["guide"]) >= 0.15 - 0.01
            poses = [[x, y, 0.0] for x, y in plan["guide"]]
            done = c.post(f"/v1/missions/{mid}/progress", json={"poses": poses})
            assert done.status_code == 200, done.text
            state = done.json()["state"]
            assert state["pose"] == pytest.approx([0.55, 0.55, 0.0], abs=1e-6)
            assert state["cable"]["nodes"][0] == pytest.approx([-1.6, -1.6])
            assert math.dist(state["cable"]["nodes"][-1], [0.55, 0.55]) <= 0.15 + 1e-6
            assert done.json()["legs"][0]["reports"][0]["track"][-1] == pytest.approx(poses[-1])
            assert done.json()["history"][-1]["pose"] == pytest.approx(state["pose"])
            # a reported pose off the map is named in the map frame
            off = c.post(
                f"/v1/missions/{mid}/progress",
                json={"poses": [[0.55, 0.55, 0.0], [30.0, 0.55, 0.0]]},
            )
            _check_problem(off, 422, "poses[1]")
            assert "(30, 0.55)" in off.json()["errors"][0]["message"], off.text

            # bad input: one problem+json naming the field, nothing stored
            bad = c.post(
                "/v1/maps", files={"yaml": ("m.yaml", YAML), "image": ("m.pgm", PGM[:999])}
            )
            _check_problem(bad, 422, "image")
            no_res = YAML.replace(b"resolution", b"resolutio")
            _check_problem(
                c.post("/v1/maps", files={"yaml": ("m", no_res), "image": ("p", PGM)}),
                422,
                "resolution",
            )
            grid = {"info": {"resolution": 0.1, "width": 4, "height": 4}, "data": [0] * 15}
            _check_problem(c.post("/v1/maps", json=grid), 422, "data")
            unknown = c.post("/v1/reference-paths", json=_problem_fields(map_id="m-nosuchmap"))
            _check_problem(unknown, 404, "map_id")
            assert len([m for m in c.get("/v1/maps").json() if m.get("stored")]) == 1
    finally:
        _stop(proc, 2)
