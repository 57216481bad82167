"""Real maps end to end: import, plan in the map's frame, keep the clearance, track the guide.

The clearance check does not trust our polygons: it is a distance transform of the PGM
itself (``scipy.ndimage.distance_transform_edt`` of the blocked pixels, on a 1 cm
supersampled grid), evaluated along the returned path.
"""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import ndimage

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.homotopy.reference import compute_reference_path
from tcfpp_core.learning.pipeline import replay_policy, train_and_plan
from tcfpp_core.learning.presets import preset_params
from tcfpp_core.learning.train import read_policy_metadata
from tcfpp_core.maps.mapio import import_map_server
from tcfpp_core.maps.mapio.mapserver import read_pgm
from tcfpp_core.mission import mission_from_dict, new_mission, report_progress, request_leg
from tcfpp_core.problem import problem_from_dict
from tcfpp_core.sim.paths import path_from_document
from tcfpp_core.viz import trace_from_dict
from tests.mission_helpers import poses_along

REPO = Path(__file__).resolve().parent.parent
DATA = REPO / "tests" / "data" / "maps"
SANDBOX_YAML = (DATA / "tb3_sandbox.yaml").read_text()
SANDBOX_PGM = (DATA / "tb3_sandbox.pgm").read_bytes()
RES = 0.05
ORIGIN = (-10.0, -10.0)
SUB = 5  # supersampling of the distance transform: 1 cm

RADIUS, CLEARANCE = 0.15, 0.1
START = (-1.6, -0.55)
# goals in the gaps of the 3 x 3 lattice of pillars (about 1.1 m apart, map frame)
PILLAR_GOALS = [(0.55, 0.55), (-0.55, 0.55), (0.55, -0.55), (-0.55, -0.55), (0.0, 0.55)]


def tcfpp(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cli.main", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _distance_field() -> tuple[np.ndarray, float]:
    """Distance [m] from each 1 cm subcell centre (row 0 at the origin) to the nearest
    blocked (occupied or unknown) subcell centre of the sandbox PGM."""
    pixels, _ = read_pgm(SANDBOX_PGM)
    blocked = pixels[::-1] < 250  # 0 occupied, 205 unknown; 254 free
    fine = np.kron(blocked, np.ones((SUB, SUB), dtype=bool))
    h = RES / SUB
    return ndimage.distance_transform_edt(~fine) * h, h


DIST, H = _distance_field()


def _min_clearance(path: list[list[float]]) -> float:
    """Least distance-transform value along ``path`` (map frame), sampled every 5 mm."""
    worst = math.inf
    for (ax, ay), (bx, by) in itertools.pairwise(path):
        n = max(2, math.ceil(math.dist((ax, ay), (bx, by)) / 0.005) + 1)
        for t in np.linspace(0.0, 1.0, n):
            x, y = ax + t * (bx - ax) - ORIGIN[0], ay + t * (by - ay) - ORIGIN[1]
            j, i = int(x / H), int(y / H)
            worst = min(worst, float(DIST[i, j]))
    return worst


def _problem(goal: tuple[float, float], **extra: object) -> dict[str, object]:
    return {
        "robot": {"radius": RADIUS, "clearance": CLEARANCE},
        "start": {"x": START[0], "y": START[1]},
        "goal": {"x": goal[0], "y": goal[1], **extra},
        "cable": {"base": [-1.6, -1.6], "length": 12.0},
    }


YAW, OX, OY = 0.6, 3.0, -2.0
"""A moved and turned origin for the sandbox: the same grid, placed elsewhere in its frame."""
TURNED_YAML = SANDBOX_YAML.replace(
    "origin: [-10.000000, -10.000000, 0.000000]", f"origin: [{OX}, {OY}, {YAW}]"
)


def to_turned(p: Sequence[float]) -> list[float]:
    """A point ``[x, y]`` or pose ``[x, y, θ]`` of the sandbox's own map frame in the turned
    one: the same grid point (own frame -> grid -> turned frame)."""
    c, s = math.cos(YAW), math.sin(YAW)
    gx, gy = p[0] + 10.0, p[1] + 10.0
    out = [OX + c * gx - s * gy, OY + s * gx + c * gy]
    return out + ([math.remainder(float(p[2]) + YAW, 2 * math.pi)] if len(p) > 2 else [])


def _turned_problem(goal: tuple[float, float]) -> dict[str, Any]:
    """:func:`_problem` on the turned sandbox, every position moved into its frame."""
    gx, gy = to_turned(goal)
    data = _problem((gx, gy))
    data["start"] = dict(zip("xy", to_turned(START), strict=True))
    data["cable"] = {"base": to_turned((-1.6, -1.6)), "length": 12.0}
    data["map"] = import_map_server(TURNED_YAML, SANDBOX_PGM).map
    return data


@pytest.fixture(scope="module")
def sandbox_map(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("maps") / "sandbox-map.json"
    r = tcfpp("import-map", str(DATA / "tb3_sandbox.yaml"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    return out


def test_cli_import_then_reference_path_on_the_sandbox(sandbox_map: Path, tmp_path: Path) -> None:
    doc = json.loads(sandbox_map.read_text())
    assert len(doc["obstacles"]) == 9 and "boundary" in doc["map"]
    prob = tmp_path / "p.json"
    goal = PILLAR_GOALS[0]
    prob.write_text(json.dumps(_problem(goal, theta=1.0)))
    r = tcfpp("reference-path", str(prob), "--map", str(sandbox_map))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["feasible"] is True
    pts = out["reference_path"]
    assert pts[0] == pytest.approx(list(START), abs=1e-9)
    assert pts[-1] == pytest.approx(list(goal), abs=1e-9)
    poses = out["path"]["poses"]
    assert out["path"]["frame_id"] == "map" and len(poses) == len(pts)
    assert poses[-1]["yaw"] == pytest.approx(1.0)  # the goal heading
    assert out["clearance"] == {"kept": CLEARANCE, "below_margin": []}


@pytest.mark.parametrize("goal", PILLAR_GOALS)
def test_paths_between_pillars_keep_radius_plus_clearance_from_every_blocked_pixel(
    sandbox_map: Path, goal: tuple[float, float]
) -> None:
    doc = json.loads(sandbox_map.read_text())
    problem = problem_from_dict({**_problem(goal), "map": doc["map"]})
    out = compute_reference_path(problem).to_dict()
    assert out["feasible"] is True
    assert out["clearance"]["kept"] == CLEARANCE and out["clearance"]["below_margin"] == []
    for name in ("reference_path",):
        d = _min_clearance(out[name])
        # the transform's subcells are 1 cm: a point at distance D of the blocked pixels is
        # at least D - H/sqrt(2) from the nearest blocked subcell centre
        assert d >= RADIUS + CLEARANCE - H, (name, d)
    guide = [[p["x"], p["y"]] for p in out["guide"]["poses"]]
    assert _min_clearance(guide) >= RADIUS + CLEARANCE - H


def test_a_gap_narrower_than_the_margin_keeps_what_room_there_is(sandbox_map: Path) -> None:
    doc = json.loads(sandbox_map.read_text())
    # a robot for which the pillar gaps leave less than the clearance
    data = {**_problem((0.55, 0.55)), "map": doc["map"]}
    data["robot"] = {"radius": 0.26, "clearance": 0.1}
    out = compute_reference_path(problem_from_dict(data)).to_dict()
    assert out["feasible"] is True
    assert out["clearance"]["kept"] == 0.0
    below = out["clearance"]["below_margin"]
    assert below and all(0.0 <= b["clearance"] < 0.1 for b in below)
    assert _min_clearance(out["reference_path"]) >= 0.26 - H  # still clear of every pixel


def test_an_origin_with_yaw_gives_paths_in_the_map_frame() -> None:
    yaw, ox, oy = 0.6, 3.0, -2.0
    rotated_yaml = SANDBOX_YAML.replace(
        "origin: [-10.000000, -10.000000, 0.000000]", f"origin: [{ox}, {oy}, {yaw}]"
    )
    assert rotated_yaml != SANDBOX_YAML
    plain = import_map_server(SANDBOX_YAML, SANDBOX_PGM).map
    turned = import_map_server(rotated_yaml, SANDBOX_PGM).map
    c, s = math.cos(yaw), math.sin(yaw)

    def to_turned(p: tuple[float, float]) -> tuple[float, float]:
        # the same grid point: plain map frame -> grid -> turned map frame
        gx, gy = p[0] + 10.0, p[1] + 10.0
        return (ox + c * gx - s * gy, oy + s * gx + c * gy)

    goal = PILLAR_GOALS[1]
    base = (-1.6, -1.6)
    a = compute_reference_path(problem_from_dict({**_problem(goal), "map": plain})).to_dict()
    data = _problem(to_turned(goal), theta=0.3)
    data["start"] = dict(zip("xy", to_turned(START), strict=True))
    data["cable"] = {"base": list(to_turned(base)), "length": 12.0}
    b = compute_reference_path(problem_from_dict({**data, "map": turned})).to_dict()
    assert b["feasible"] is True and b["h_signature"] == a["h_signature"]
    assert b["reference_path"][0] == pytest.approx(list(to_turned(START)), abs=1e-9)
    assert b["reference_path"][-1] == pytest.approx(list(to_turned(goal)), abs=1e-9)
    expected = [list(to_turned((x, y))) for x, y in a["reference_path"]]
    assert np.allclose(b["reference_path"], expected, atol=1e-9)
    yaws = [p["yaw"] for p in b["path"]["poses"]]
    assert yaws[-1] == pytest.approx(0.3)
    # the first pose faces along the first segment, in the turned frame
    (x0, y0), (x1, y1) = b["reference_path"][:2]
    assert yaws[0] == pytest.approx(math.atan2(y1 - y0, x1 - x0))


def test_cli_import_then_reference_path_on_the_warehouse(tmp_path: Path) -> None:
    out = tmp_path / "warehouse-map.json"
    r = tcfpp("import-map", str(DATA / "warehouse.yaml"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert len(doc["map"]["obstacles"]) >= 100
    prob = tmp_path / "p.json"
    start, goal = (-3.5, -8.5), (20.0, 33.0)
    prob.write_text(
        json.dumps(
            {
                "start": {"x": start[0], "y": start[1]},
                "goal": {"x": goal[0], "y": goal[1]},
                "cable": {"base": [-3.8, -9.0], "length": 80.0},
            }
        )
    )
    r = tcfpp("reference-path", str(prob), "--map", str(out))
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["feasible"] is True and res["complete"] is True
    assert len(res["h_signature"]) >= 20  # a word of dozens of letters
    assert res["reference_path"][0] == pytest.approx(list(start))
    assert res["reference_path"][-1] == pytest.approx(list(goal))
    assert res["clearance"]["below_margin"] == []


def test_cli_import_map_reads_json_grids_and_names_the_bad_field(tmp_path: Path) -> None:
    grid = {
        "header": {"frame_id": "odom"},
        "info": {
            "resolution": 0.1,
            "width": 20,
            "height": 10,
            "origin": {"position": {"x": 1.0, "y": 2.0}, "orientation": {"z": 0.0, "w": 1.0}},
        },
        "data": [0] * 200,
    }
    grid["data"][5 * 20 + 10] = 100  # one occupied cell, row 5 from the origin, column 10
    good = tmp_path / "grid.json"
    good.write_text(json.dumps(grid))
    r = tcfpp("import-map", str(good))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["map"]["frame"] == {"frame_id": "odom", "origin": [1.0, 2.0, 0.0]}
    assert out["obstacles"][0]["anchor"] == pytest.approx([1.0 + 1.05, 2.0 + 0.55])
    grid["data"] = grid["data"][:-1]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(grid))
    r = tcfpp("import-map", str(bad))
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("error: data:")


def test_an_evaluation_answers_in_the_map_frame() -> None:
    from services.planning import evaluate

    turned = SANDBOX_YAML.replace(
        "origin: [-10.000000, -10.000000, 0.000000]", "origin: [3.0, -2.0, 0.6]"
    )
    plain_map = import_map_server(SANDBOX_YAML, SANDBOX_PGM).map
    turned_map = import_map_server(turned, SANDBOX_PGM).map
    c, s = math.cos(0.6), math.sin(0.6)

    def to_turned(p: tuple[float, float]) -> list[float]:
        gx, gy = p[0] + 10.0, p[1] + 10.0
        return [3.0 + c * gx - s * gy, -2.0 + s * gx + c * gy]

    goal = PILLAR_GOALS[1]
    a = compute_reference_path(problem_from_dict({**_problem(goal), "map": plain_map}))
    assert a.reference_path is not None
    plain = evaluate(
        {**_problem(goal), "map": plain_map},
        [list(p) for p in a.to_dict()["reference_path"]],
        max_obstacles=200,
        max_path_points=10_000,
        record_trace=True,
    )
    data = _problem(tuple(to_turned(goal)))  # type: ignore[arg-type]
    data["start"] = dict(zip("xy", to_turned(START), strict=True))
    data["cable"] = {"base": to_turned((-1.6, -1.6)), "length": 12.0}
    path = [to_turned((x, y)) for x, y in a.to_dict()["reference_path"]]
    out = evaluate(
        {**data, "map": turned_map},
        path,
        max_obstacles=200,
        max_path_points=10_000,
        record_trace=True,
    )
    assert out["metrics"]["reached_goal"] is True
    assert out["metrics"]["steps"] == plain["metrics"]["steps"]
    fx, fy, fth = out["metrics"]["final_pose"]
    px, py, pth = plain["metrics"]["final_pose"]
    assert [fx, fy] == pytest.approx(to_turned((px, py)), abs=1e-6)
    assert math.remainder(fth - (pth + 0.6), 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    assert out["final_cable"][0] == pytest.approx(to_turned((-1.6, -1.6)), abs=1e-6)
    last = out["trace"]["steps"][-1]
    assert last["pose"][:2] == pytest.approx([fx, fy], abs=1e-5)


def test_a_mission_on_a_turned_origin_carries_the_same_cable_as_on_the_plain_one() -> None:
    """Three legs on the sandbox, once in its own frame and once with the origin moved to
    (3, -2) and turned by 0.6 rad: the same grid, so in the mission's JSON every leg's
    class, taut length and remaining length must agree, and every goal, guide, pose and
    cable node must be the plain one moved into the turned frame. The first leg is reported
    as driven along its guide (map frame, as a robot reports it); the second is not
    reported, so the simulator drives it at the next request; the third is reported with
    a measured cable, the second state's cable moved to the goal."""

    def plain_frame(p: Sequence[float]) -> list[float]:
        return [float(v) for v in p]

    turned_frame = to_turned

    def run(yaml_text: str, to: Callable[[Sequence[float]], list[float]]) -> dict[str, Any]:
        sx, sy = to(START)
        m = new_mission(
            {
                "map": import_map_server(yaml_text, SANDBOX_PGM).map,
                "robot": {"radius": RADIUS, "clearance": CLEARANCE},
                "cable": {"base": to((-1.6, -1.6)), "length": 12.0},
                "start": {"x": sx, "y": sy, "theta": to((0.0, 0.0, 0.0))[2]},
            }
        )
        plans = []
        for i, goal in enumerate((PILLAR_GOALS[0], PILLAR_GOALS[3], PILLAR_GOALS[1])):
            gx, gy = to(goal)
            m, plan, leg = request_leg(m, {"x": gx, "y": gy})
            assert leg is not None, (to, goal)
            plans.append(plan.to_dict())
            guide = plans[-1]["guide"]
            if i == 0:
                m = report_progress(m, poses_along(guide))
        # the third leg driven along its guide, with the cable measured at its end
        cable = [*m.to_dict(m.map.frame)["states"][-1]["cable"]["nodes"], guide[-1]]
        m = report_progress(m, poses_along(guide), measured_cable=cable)
        # a leg in a requested class (as an unwinding advice asks) speaks the frame too;
        # the mission is a value, so asking leaves ``m`` as it was
        gx, gy = to(PILLAR_GOALS[2])
        h = request_leg(m, {"x": gx, "y": gy})[1].reference.h_signature
        _, asked, _ = request_leg(m, {"x": gx, "y": gy}, h_signature=h)
        assert asked.requested_h_signature == h and asked.feasible
        plans.append(asked.to_dict())
        # what the mission stores it gives back, bit for bit; what it shows is refused
        stored = json.loads(json.dumps(m.to_dict()))
        assert mission_from_dict(stored).to_dict() == m.to_dict()
        with pytest.raises(InvalidProblem) as shown:
            mission_from_dict(m.to_dict(m.map.frame))
        assert shown.value.field == "frame"
        return {"plans": plans, "doc": m.to_dict(m.map.frame), "history": m.history()}

    plain = run(SANDBOX_YAML, plain_frame)
    turned = run(TURNED_YAML, turned_frame)

    def close(a: Any, b: Any) -> bool:
        return bool(np.allclose(np.asarray(a, float), np.asarray(b, float), atol=1e-6))

    for a, b in zip(plain["plans"], turned["plans"], strict=True):
        assert b["h_signature"] == a["h_signature"]
        assert b["cable"]["h_signature"] == a["cable"]["h_signature"]
        assert b["cable"]["remaining_length"] == pytest.approx(a["cable"]["remaining_length"])
        assert close(
            [b["goal"]["x"], b["goal"]["y"]], turned_frame([a["goal"]["x"], a["goal"]["y"]])
        )
        assert close(b["guide"], [turned_frame(p) for p in a["guide"]])
        assert close(b["reference_path"], [turned_frame(p) for p in a["reference_path"]])
    states_a, states_b = plain["doc"]["states"], turned["doc"]["states"]
    assert len(states_a) == len(states_b) == 4
    assert [s["cable"]["shape"] for s in states_b] == [
        "initial",
        "simulated",
        "simulated",
        "measured",
    ]
    for a, b in zip(states_a, states_b, strict=True):
        ca, cb = a["cable"], b["cable"]
        assert cb["h_signature"] == ca["h_signature"]
        assert cb["taut_length"] == pytest.approx(ca["taut_length"], abs=1e-6)
        assert cb["remaining_length"] == pytest.approx(ca["remaining_length"], abs=1e-6)
        assert close(b["pose"][:2], turned_frame(a["pose"])[:2])
        assert math.remainder(b["pose"][2] - turned_frame(a["pose"])[2], 2 * math.pi) == (
            pytest.approx(0.0, abs=1e-6)
        )
        assert close(cb["base"], turned_frame(ca["base"]))
        assert close(cb["nodes"], [turned_frame(p) for p in ca["nodes"]])
    assert len(states_b[-1]["cable"]["h_signature"]) > 0  # the cable winds round pillars
    for a, b in zip(plain["doc"]["legs"], turned["doc"]["legs"], strict=True):
        assert close(b["guide"], [turned_frame(p) for p in a["guide"]])
        for ra, rb in zip(a["reports"], b["reports"], strict=True):
            assert close([p[:2] for p in rb["track"]], [turned_frame(p)[:2] for p in ra["track"]])
    for a, b in zip(plain["history"], turned["history"], strict=True):
        assert close(b["pose"][:2], turned_frame(a["pose"])[:2])


def test_a_blocked_goal_is_named_where_the_caller_put_it(sandbox_map: Path) -> None:
    doc = json.loads(sandbox_map.read_text())
    # (0, 0) of the map frame is the centre pillar; the grid frame's (0, 0) is 10 m off
    with pytest.raises(InvalidProblem) as err:
        problem_from_dict({**_problem((0.0, 0.0)), "map": doc["map"]})
    assert err.value.field == "goal"
    assert "goal at (0, 0) is inside obstacle" in err.value.message


def test_a_trained_plan_on_a_turned_origin_is_answered_in_the_map_frame(tmp_path: Path) -> None:
    """The fast preset (a small budget) on the sandbox with its origin moved and turned:
    every path and pose of the answer, and of the policy's metadata and replay, is in the
    map frame, as the problem was given and as the reference path is answered."""
    goal = to_turned(PILLAR_GOALS[0])
    problem = problem_from_dict(_turned_problem(PILLAR_GOALS[0]))
    reference = compute_reference_path(problem).to_dict()["reference_path"]
    out = tmp_path / "p.zip"
    fast = preset_params("fast", {"total_timesteps": 1000})
    # the answer's frame is the point here, not the plan's quality: a short pre-training
    assert fast.fast is not None
    params = replace(fast, fast=replace(fast.fast, pretrain_steps=500, dagger_rounds=1))
    plan = train_and_plan(problem, params, out_path=out)
    answer = plan.to_dict()
    assert np.allclose(answer["reference_path"], reference, atol=1e-9)
    for key in ("planned_path", "guide_path", "training_path"):
        assert answer[key][0] == pytest.approx(to_turned(START), abs=0.05), key
    for key in ("guide_path", "training_path"):  # the planned path may stop short
        assert answer[key][-1] == pytest.approx(goal, abs=1e-6), key
    # the answer is a path document: read back (map frame -> grid) it is the plan's path
    _, back = path_from_document({"result": answer}, problem.map)
    assert np.allclose(back, plan.planned_path, atol=1e-9)
    fx, fy, _ = answer["metrics"]["final_pose"]
    assert math.dist((fx, fy), answer["planned_path"][-1]) < 0.5
    meta = read_policy_metadata(out)
    assert np.allclose(meta["reference_path"], reference, atol=1e-9)
    replayed = replay_policy(out).to_dict()
    # (its problem is the metadata's map-frame JSON: the same up to the rotation's rounding)
    assert np.allclose(replayed["planned_path"], answer["planned_path"], atol=1e-6)


def test_the_command_line_answers_in_the_map_frame_on_a_turned_origin(tmp_path: Path) -> None:
    """``tcfpp baseline``, ``tcfpp simulate --trace`` and ``tcfpp render --trace`` on the
    sandbox with its origin moved and turned: the baseline's path and every pose and
    cable of the trace are in the map frame, and the picture reads the trace back into
    the grid frame it draws in."""
    goal = to_turned(PILLAR_GOALS[0])
    data = _turned_problem(PILLAR_GOALS[0])
    prob = tmp_path / "turned.json"
    prob.write_text(json.dumps(data))

    r = tcfpp("baseline", "dijkstra", str(prob))
    assert r.returncode == 0, r.stderr
    base = json.loads(r.stdout)
    assert base["path"][0] == pytest.approx(to_turned(START), abs=1e-6)
    assert base["path"][-1] == pytest.approx(goal, abs=1e-6)
    assert base["metrics"]["reached_goal"] is True
    assert math.dist(base["metrics"]["final_pose"][:2], goal) < 0.3

    path = tmp_path / "path.json"
    path.write_text(json.dumps({"path": base["path"]}))
    trace = tmp_path / "trace.json"
    r = tcfpp("simulate", str(prob), "--path", str(path), "--trace", str(trace))
    assert r.returncode == 0, r.stderr
    metrics = json.loads(r.stdout)
    # the baseline's own tracking, up to the rounding of the path's trip through the frame
    assert metrics["reached_goal"] is True and metrics["steps"] == base["metrics"]["steps"]
    assert metrics["final_pose"] == pytest.approx(base["metrics"]["final_pose"], abs=1e-6)
    steps = json.loads(trace.read_text())["steps"]
    assert steps[0]["pose"][:2] == pytest.approx(to_turned(START), abs=1e-6)
    assert steps[-1]["pose"] == pytest.approx(metrics["final_pose"], abs=1e-5)  # rounded
    assert steps[-1]["cable"][0] == pytest.approx(to_turned((-1.6, -1.6)), abs=1e-6)

    # a path point off the map is named where the caller put it, in the map frame
    off = tmp_path / "off.json"
    off.write_text(json.dumps({"path": [base["path"][0], [40.0, 40.0]]}))
    r = tcfpp("simulate", str(prob), "--path", str(off))
    assert r.returncode == 2 and "(40, 40) lies outside the map" in r.stderr, r.stderr

    problem = problem_from_dict(data)
    view = trace_from_dict(json.loads(trace.read_text()), frame=problem.map.frame)
    grid_start = problem.start.xy
    assert (view.poses[0].x, view.poses[0].y) == pytest.approx(grid_start, abs=1e-6)
    assert view.cables[-1][0] == pytest.approx(problem.cable.base, abs=1e-6)
    r = tcfpp("render", str(prob), "--trace", str(trace), "--out", str(tmp_path / "t.png"))
    assert r.returncode == 0, r.stderr
