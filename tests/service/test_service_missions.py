"""Missions over HTTP, against the real Redis: legs, reports, advice, concurrency, pictures.

The API is a fresh app on the session's Redis database (``make_client``); no eager mode,
no fake Redis. The same goals and tracks as the core tests (``tests/mission_helpers.py``).
"""

from __future__ import annotations

import itertools
import threading
from typing import Any

import pytest

from services.mission_store import MissionStore
from tcfpp_core.homotopy.signature import concat, h_signature
from tcfpp_core.mission import new_mission, report_progress
from tests.mission_helpers import (
    FAR_GOAL,
    LOOP_ROUND_6,
    THREE_GOALS,
    class_and_taut,
    mission_body,
    poses_along,
)

pytestmark = pytest.mark.service


def _goal(p: Any) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1])}


def _create(client: Any, body: dict[str, Any], **kw: Any) -> dict[str, Any]:
    r = client.post("/v1/missions", json=body, **kw)
    assert r.status_code == 201, r.text
    assert r.headers["location"] == f"/v1/missions/{r.json()['id']}"
    return r.json()


def _leg(client: Any, mid: str, goal: Any, status: int = 201, **extra: Any) -> dict[str, Any]:
    r = client.post(f"/v1/missions/{mid}/legs", json={"goal": _goal(goal), **extra})
    assert r.status_code == status, r.text
    return r.json()


def _progress(client: Any, mid: str, body: dict[str, Any]) -> dict[str, Any]:
    r = client.post(f"/v1/missions/{mid}/progress", json=body)
    assert r.status_code == 200, r.text
    return r.json()


def test_three_leg_mission_then_an_over_wound_leg_refused_with_advice_that_works(
    client: Any,
) -> None:
    # Algorithm 2 over at most 10 classes per leg (a bounded planner).
    m = _create(client, mission_body(planner={"max_candidates": 10}))
    mid = m["id"]
    initial = m["state"]["cable"]["nodes"]
    base = tuple(m["state"]["cable"]["base"])
    tracks = []
    for i, goal in enumerate(THREE_GOALS):
        leg = _leg(client, mid, goal)
        assert leg["leg"] == i and leg["feasible"]
        assert leg["reference_path"][-1] == list(goal) and leg["guide"][-1] == list(goal)
        cable = leg["cable"]
        assert cable["remaining_length"] == pytest.approx(22.5 - cable["required_length"])
        after = concat(cable["current_h_signature"], leg["h_signature"])
        assert cable["h_signature"] == list(after)
        track = poses_along(leg["guide"])
        tracks.append(track)
        _progress(client, mid, {"poses": track})
    got = client.get(f"/v1/missions/{mid}").json()
    new = new_mission(mission_body())
    h, taut = class_and_taut(new.map, base, initial, tracks)
    assert got["state"]["cable"]["h_signature"] == list(h) == [1, 4, 2, 5, 3, 6]
    assert got["state"]["cable"]["taut_length"] == pytest.approx(taut, abs=1e-9)
    assert [row["h_signature"] for row in got["history"]] == [[], [1, 4], [1, 4, 2, 5], list(h)]
    assert [leg["driven_by"] for leg in got["legs"]] == ["reported"] * 3
    # Wind the cable once more round square 6, then ask for the far goal.
    _progress(client, mid, {"poses": poses_along(LOOP_ROUND_6)})
    refused = _leg(client, mid, FAR_GOAL, status=200)
    assert refused["leg"] is None and not refused["feasible"]
    assert all(not c["feasible"] for c in refused["candidates"])
    advice = refused["advice"]
    assert advice["kind"] == "via_point" and advice["unwound"] == [6]
    assert client.get(f"/v1/missions/{mid}").json()["version"] == got["version"] + 1
    back = _leg(client, mid, advice["via_point"], h_signature=advice["h_signature"])
    assert back["feasible"] and back["cable"]["h_signature"] == advice["via_cable_h_signature"]
    _progress(client, mid, {"poses": poses_along(back["guide"])})
    again = _leg(client, mid, FAR_GOAL)
    assert again["feasible"] and again["cable"]["required_length"] < 22.5


def test_a_detour_the_other_way_changes_the_class_and_the_next_plan(client: Any) -> None:
    mid = _create(client, mission_body())["id"]
    planned = _leg(client, mid, THREE_GOALS[0])
    assert planned["h_signature"] == [1, 4]  # above square 4
    detour = poses_along([(1.5, 7.5), (2.0, 5.625), (5.625, 5.625), THREE_GOALS[0]])
    m = _progress(client, mid, {"poses": detour})
    assert m["state"]["cable"]["h_signature"] == [1]  # it went below square 4
    nxt = _leg(client, mid, THREE_GOALS[1])
    assert nxt["cable"]["current_h_signature"] == [1]
    assert nxt["cable"]["h_signature"] == list(concat((1,), tuple(nxt["h_signature"])))
    # The default: the next leg, unreported, is taken as driven when asked to.
    m = _progress(client, mid, {"planned": True})
    assert m["legs"][1]["driven_by"] == "assumed" and m["open_leg"] is None
    assert m["state"]["cable"]["h_signature"] == nxt["cable"]["h_signature"]


# Three closed loops from the start (1.5, 7.5) of dots-1: round square 4, round square 1,
# round squares 4 and 7. Each returns to the start, so they can be reported in any order;
# the free group is not commutative, so the final class tells the order. A 40 m cable, so
# that every order is drivable.
LOOPS = (
    [(1.5, 7.5), (1.5, 9.375), (5.625, 9.375), (5.625, 5.625), (1.5, 5.625), (1.5, 7.5)],
    [(1.5, 7.5), (1.5, 2.0), (5.625, 2.0), (5.625, 5.625), (1.5, 5.625), (1.5, 7.5)],
    [(1.5, 7.5), (1.5, 13.0), (5.625, 13.0), (5.625, 9.375), (1.5, 9.375), (1.5, 7.5)],
)


def _long_cable() -> dict[str, Any]:
    body = mission_body()
    body["cable"] = {**body["cable"], "length": 40.0}
    return body


def test_concurrent_progress_reports_are_serialised(make_client: Any) -> None:
    clients = [make_client() for _ in LOOPS]
    mid = _create(clients[0], _long_cable())["id"]
    tracks = [poses_along(loop) for loop in LOOPS]
    anchors = new_mission(mission_body()).map.anchors
    words = [h_signature(loop, anchors) for loop in LOOPS]
    assert words == [(1, 4, -1), (-1,), (1, 4, 7, -4, -1)]
    barrier = threading.Barrier(len(LOOPS))
    codes: list[int] = []

    def send(i: int) -> None:
        barrier.wait()
        r = clients[i].post(f"/v1/missions/{mid}/progress", json={"poses": tracks[i]})
        codes.append(r.status_code)

    threads = [threading.Thread(target=send, args=(i,)) for i in range(len(LOOPS))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(300)
    assert codes == [200, 200, 200]
    final = clients[0].get(f"/v1/missions/{mid}").json()
    assert final["version"] == 1 + len(LOOPS)  # one write per report, none lost
    # The stored legs are the reports in some order; the final state is that serial order's.
    order = [
        next(i for i, t in enumerate(tracks) if leg["reports"][0]["track"] == t)
        for leg in final["legs"]
    ]
    assert sorted(order) == [0, 1, 2]
    word: tuple[int, ...] = ()
    for i in order:
        word = concat(word, words[i])
    assert final["state"]["cable"]["h_signature"] == list(word)
    serial = {}
    for perm in itertools.permutations(range(len(LOOPS))):
        m = new_mission(_long_cable())
        for i in perm:
            m = report_progress(m, tracks[i])
        serial[perm] = m.state.to_dict()
    assert final["state"] == serial[tuple(order)]
    # and the six serial orders give six different cables, so the check has teeth
    assert len({str(s["cable"]["h_signature"]) for s in serial.values()}) == 6


def test_compare_and_set_lets_one_of_two_writers_win(ctx: Any) -> None:
    store: MissionStore = ctx.missions
    rec = store.create(tenant="t1", doc={"n": 0})
    assert store.replace(rec.id, "t1", expected_version=1, doc={"n": 1}) == 2
    assert store.replace(rec.id, "t1", expected_version=1, doc={"n": 2}) is None
    assert store.get(rec.id, "t1").doc == {"n": 1}
    with pytest.raises(Exception, match="no mission"):
        store.get(rec.id, "t2")


def test_picture_tenants_and_bad_input(make_client: Any) -> None:
    client = make_client(api_keys="alpha-key,beta-key")
    alpha = {"Authorization": "Bearer alpha-key"}
    beta = {"Authorization": "Bearer beta-key"}
    mid = _create(client, mission_body(), headers=alpha)["id"]
    r = client.post(f"/v1/missions/{mid}/legs", json={"goal": _goal(THREE_GOALS[0])}, headers=alpha)
    assert r.status_code == 201
    for kw in ({"params": {"format": "png"}}, {"headers": {"Accept": "image/png"}}):
        headers = {**alpha, **kw.get("headers", {})}
        png = client.get(f"/v1/missions/{mid}", params=kw.get("params"), headers=headers)
        assert png.status_code == 200 and png.headers["content-type"] == "image/png"
        assert png.content[:8] == b"\x89PNG\r\n\x1a\n"
    svg = client.get(f"/v1/missions/{mid}?format=svg", headers=alpha)
    assert svg.headers["content-type"].startswith("image/svg+xml") and b"<svg" in svg.content
    assert client.get(f"/v1/missions/{mid}", headers=beta).status_code == 404
    assert client.get("/v1/missions/mis_nope", headers=alpha).status_code == 404
    cases = [
        ("/progress", {"poses": [[4.0, 7.5, 0.0]]}, "poses[0]"),
        ("/progress", {"poses": [[1.5, 7.5, 0.0], [5.0, 7.5, 0.0]]}, "poses[1]"),
        ("/progress", {}, "poses"),
        ("/legs", {"goal": {"x": 3.75, "y": 3.75}}, "goal"),
        ("/legs", {"goal": {"x": 5.0, "y": 9.0}, "h_signature": [42]}, "h_signature[0]"),
        ("/legs", {"goal": {"x": 5.0, "y": 9.0}, "train": {"device": "cuda"}}, "train.device"),
    ]
    for path, body, field in cases:
        r = client.post(f"/v1/missions/{mid}{path}", json=body, headers=alpha)
        assert r.status_code == 422, (path, body, r.text)
        assert r.headers["content-type"] == "application/problem+json"
        assert [e["field"] for e in r.json()["errors"]] == [field], r.text
    by_id = client.post(
        "/v1/missions", json={**mission_body(), "map": None, "map_id": "m1"}, headers=alpha
    )
    # an unknown stored map is not found, naming the field
    assert by_id.status_code == 404 and by_id.json()["errors"][0]["field"] == "map_id"


def test_a_leg_can_start_a_training_job(client: Any) -> None:
    body = mission_body()
    body["cable"]["link_length"] = 1.0  # the job's problem keeps the cable's own links
    mid = _create(client, body)["id"]
    train = {"total_timesteps": 1000, "learning_starts": 200, "net_arch": [16], "seed": 0}
    leg = _leg(client, mid, THREE_GOALS[0], train=train)
    job = leg["training_job"]
    assert job["id"].startswith("job_") and job["links"]["self"] == f"/v1/training-jobs/{job['id']}"
    record = client.get(f"/v1/training-jobs/{job['id']}").json()
    assert record["problem"]["goal"] == {"x": THREE_GOALS[0][0], "y": THREE_GOALS[0][1]}
    assert record["problem"]["cable"]["nodes"] == [[0.75, 5.25], [1.5, 7.5]]
    assert record["problem"]["cable"]["link_length"] == 1.0
    got = client.get(f"/v1/missions/{mid}").json()
    assert got["legs"][0]["training_job"]["id"] == job["id"]
    client.delete(f"/v1/training-jobs/{job['id']}")


def test_a_mission_past_the_planning_limits_is_refused_and_not_stored(make_client: Any) -> None:
    client = make_client(max_total_vertices=20)  # dots-1's nine squares have 36 vertices
    r = client.post("/v1/missions", json=mission_body())
    assert r.status_code == 422, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    assert r.json()["type"] == "urn:tcfpp:problem:limit-exceeded"
    err = r.json()["errors"][0]
    assert (err["field"], err["limit"]) == ("map.obstacles", "max_total_vertices")
    assert "location" not in r.headers
    # a measured cable is held to the cable-node limit too, and nothing is written
    small = make_client(max_cable_nodes=5)
    mid = _create(small, mission_body())["id"]
    cable = [[0.75 + 0.1 * i, 5.25] for i in range(6)]
    r = small.post(
        f"/v1/missions/{mid}/progress", json={"poses": [[1.5, 7.5, 0.0]], "measured_cable": cable}
    )
    assert r.status_code == 422, r.text
    err = r.json()["errors"][0]
    assert (err["field"], err["limit"]) == ("measured_cable", "max_cable_nodes")
    assert small.get(f"/v1/missions/{mid}").json()["version"] == 1


def test_a_legs_planning_runs_in_a_planning_lane_within_the_services_budgets(
    make_client: Any,
) -> None:
    client = make_client()
    mid = _create(client, mission_body())["id"]
    # The leg's work runs in a planning lane's process: past the kill timeout it is
    # stopped, and past the search deadline the search stops itself. Either way the
    # answer names the limit, and the stored mission is as it was.
    for settings, limit in (
        ({"task_timeout_s": 0.01}, "task_timeout_s"),
        ({"plan_deadline_s": 1e-9}, "deadline_s"),
    ):
        r = make_client(**settings).post(
            f"/v1/missions/{mid}/legs", json={"goal": _goal(THREE_GOALS[0])}
        )
        assert r.status_code == 422, (settings, r.text)
        assert r.json()["type"] == "urn:tcfpp:problem:too-complex", r.text
        assert r.json()["errors"][0]["limit"] == limit, r.text
    stored = client.get(f"/v1/missions/{mid}").json()
    assert stored["version"] == 1 and stored["legs"] == []
    # the service's budget is not the mission's: it is not stored with it
    assert stored["planner"]["deadline_s"] is None
    # within the budgets, the same leg is planned
    assert _leg(client, mid, THREE_GOALS[0])["leg"] == 0
