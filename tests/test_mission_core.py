"""Missions in the core: the cable state carried from leg to leg, the default drive, the
unwinding advice, and the replay that the Scenario 2 generator shares."""

from __future__ import annotations

import math

import pytest

from tcfpp_core.exceptions import InvalidOption, InvalidPath, InvalidProblem
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.hsearch import enumerate_classes, shortest_path_in_class
from tcfpp_core.homotopy.reference import compute_reference_path
from tcfpp_core.homotopy.signature import concat, h_signature
from tcfpp_core.learning.guide import guide_path
from tcfpp_core.maps import load_problem
from tcfpp_core.mission import (
    advance,
    initial_state,
    mission_from_dict,
    new_mission,
    report_progress,
    request_leg,
)
from tcfpp_core.mission.settle import settle_cable
from tcfpp_core.sim.evaluate import evaluate_path
from tests.mission_helpers import (
    FAR_GOAL,
    LOOP_ROUND_6,
    THREE_GOALS,
    class_and_taut,
    mission_body,
    poses_along,
)


def _goal(p: tuple[float, float]) -> dict[str, float]:
    return {"x": p[0], "y": p[1]}


@pytest.mark.parametrize("name", ["dots-1", "complex-3"])
def test_replaying_the_simulators_track_gives_its_cable_bit_for_bit(name: str) -> None:
    p = load_problem(name)
    ref = compute_reference_path(p)
    assert ref.reference_path is not None
    ev = evaluate_path(p, guide_path(p, ref.h_signature or (), ref.reference_path))
    after = advance(initial_state(p), ev.track, p.map, p.robot)
    assert after.nodes == settle_cable(p.map, ev.final_cable)
    assert (after.pose.x, after.pose.y, after.pose.theta) == ev.metrics.final_pose
    assert after.shape == "simulated"


def test_three_leg_mission_class_and_taut_length_equal_the_concatenated_tracks() -> None:
    m = new_mission(mission_body())
    initial = m.state.nodes
    tracks = []
    for goal in THREE_GOALS:
        m, plan, leg = request_leg(m, _goal(goal))
        assert leg is not None and plan.guide is not None
        track = poses_along(plan.guide)
        tracks.append(track)
        m = report_progress(m, track)
    h, taut = class_and_taut(m.map, m.state.base, initial, tracks)
    assert m.state.h_signature == h == (1, 4, 2, 5, 3, 6)
    assert m.state.taut_length == pytest.approx(taut, abs=1e-9)
    assert m.state.remaining_length == pytest.approx(22.5 - taut, abs=1e-9)
    assert [leg.status for leg in m.legs] == ["driven"] * 3
    assert [r["h_signature"] for r in m.history()] == [[], [1, 4], [1, 4, 2, 5], list(h)]
    # the stored mission gives back the same mission
    assert mission_from_dict(m.to_dict()).to_dict() == m.to_dict()


def test_a_detour_the_other_way_changes_the_class_and_the_next_plan() -> None:
    m = new_mission(mission_body())
    m, plan, _ = request_leg(m, _goal(THREE_GOALS[0]))
    assert plan.reference.h_signature == (1, 4)  # above square 4
    # The robot goes below square 4 instead: between squares 1 and 4, then up.
    detour = poses_along([(1.5, 7.5), (2.0, 5.625), (5.625, 5.625), THREE_GOALS[0]])
    m = report_progress(m, detour)
    assert m.state.h_signature == (1,)
    m, nxt, _ = request_leg(m, _goal(THREE_GOALS[1]))
    assert nxt.reference.current_cable_h_signature == (1,)
    assert nxt.reference.cable_h_signature == concat((1,), nxt.reference.h_signature or ())
    # the required cable is the taut cable of that class, computed here from scratch
    req = path_length(
        shortest_path_in_class(
            m.map, 0.0, m.state.base, THREE_GOALS[1], nxt.reference.cable_h_signature or ()
        )
    )
    assert nxt.reference.required_cable_length == pytest.approx(req, abs=1e-9)
    # as planned, the cable would have been [1, 4] ◇ [2, 5]
    assert nxt.reference.cable_h_signature == (1, 2, 5)


def _wound(**planner: int) -> object:
    m = new_mission(mission_body(planner=planner))
    for goal in THREE_GOALS:
        m, plan, _ = request_leg(m, _goal(goal))
        assert plan.guide is not None
        m = report_progress(m, poses_along(plan.guide))
    return report_progress(m, poses_along(LOOP_ROUND_6))


def test_an_over_wound_leg_is_refused_with_advice_and_following_it_makes_it_feasible() -> None:
    # The planner examines at most 10 classes (Algorithm 2 over a bounded list, as the
    # paper's Yen-based enumeration is): all ten need more cable than there is.
    m = _wound(max_candidates=10)
    assert m.state.h_signature == (1, 4, 2, 5, 3, 6, 6)  # wound twice round square 6
    m2, plan, leg = request_leg(m, _goal(FAR_GOAL))
    assert leg is None and not plan.feasible and len(m2.legs) == len(m.legs)
    assert len(plan.reference.candidates) == 10
    for c in plan.reference.candidates:  # why: each class needs more than the 22.5 m
        need = c.required_cable_length or c.required_cable_length_at_least
        assert need is not None and need >= 22.5 and not c.feasible
    advice = plan.advice
    assert advice is not None and advice.kind == "via_point"
    assert advice.unwound == (6,) and advice.h_signature == (-6,)
    assert advice.via_cable_h_signature == (1, 4, 2, 5, 3, 6)
    assert advice.min_required_length is not None and advice.min_required_length < 22.5
    # Follow it: the return leg in the advised class, driven, then the goal again.
    assert advice.via_point is not None
    m3, back, leg = request_leg(m2, _goal(advice.via_point), h_signature=advice.h_signature)
    assert leg is not None and back.feasible and back.guide is not None
    m3 = report_progress(m3, poses_along(back.guide))
    assert m3.state.h_signature == (1, 4, 2, 5, 3, 6)
    _m4, again, leg = request_leg(m3, _goal(FAR_GOAL))
    assert leg is not None and again.feasible
    assert again.reference.required_cable_length is not None
    assert again.reference.required_cable_length < 22.5


def test_a_goal_beyond_the_cable_gets_the_nearest_reachable_point() -> None:
    body = mission_body()
    body["cable"] = {**body["cable"], "length": 12.0}
    m = new_mission(body)
    goal = (13.5, 13.5)
    m2, plan, leg = request_leg(m, _goal(goal))
    assert leg is None and plan.advice is not None
    assert plan.reference.proof == "exhaustive"
    a = plan.advice
    shortest = next(enumerate_classes(m.map, 0.0, m.state.base, goal))
    assert a.kind == "nearest_reachable"
    assert a.min_required_length == pytest.approx(shortest.length, abs=1e-9)
    assert a.point is not None and a.distance_to_goal is not None
    # no point the cable reaches is nearer the goal (along the way) than this bound
    assert a.distance_to_goal >= shortest.length - 12.0 - 1e-9
    assert a.distance_to_goal < shortest.length - 12.0 + 1.5
    _, there, leg = request_leg(m2, _goal(a.point))
    assert leg is not None and there.feasible


def test_an_unreported_leg_is_taken_as_driven_at_the_next_leg_request() -> None:
    m = new_mission(mission_body())
    m, plan, _ = request_leg(m, _goal(THREE_GOALS[0]))
    assert m.legs[0].status == "planned" and len(m.states) == 1
    m, _, _ = request_leg(m, _goal(THREE_GOALS[1]))
    first = m.legs[0]
    assert first.status == "driven" and first.reports[0].source == "assumed"
    assert first.reports[0].termination == "goal"
    end = first.reports[0].track[-1]
    assert math.dist(end[:2], THREE_GOALS[0]) <= 0.25
    assert m.states[1].h_signature == plan.reference.cable_h_signature == (1, 4)
    assert m.legs[1].start_state == 1


def test_progress_in_parts_a_sparse_track_and_a_measured_cable() -> None:
    m = new_mission(mission_body())
    m, plan, _ = request_leg(m, _goal(THREE_GOALS[0]))
    assert plan.guide is not None
    poses = poses_along(plan.guide)
    half = len(poses) // 2
    m = report_progress(m, poses[: half + 1], done=False)
    assert m.legs[0].status == "driving"
    m = report_progress(m, poses[half:])
    assert m.legs[0].status == "driven" and len(m.legs[0].reports) == 2
    assert m.state.h_signature == (1, 4)
    # A sparse track (one pose every 2 m) is subdivided; its class is the same.
    sparse = new_mission(mission_body())
    sparse = report_progress(sparse, [*poses[::20], poses[-1]])
    assert sparse.state.h_signature == (1, 4)
    # A measured cable replaces the simulated shape, if its class agrees.
    cable = [list(m.state.base), [3.0, 9.0], [5.0, 9.0], list(THREE_GOALS[0])]
    measured = report_progress(new_mission(mission_body()), poses, measured_cable=cable)
    assert measured.state.shape == "measured" and measured.state.nodes[1] == (3.0, 9.0)
    with pytest.raises(InvalidPath) as err:
        report_progress(
            new_mission(mission_body()),
            poses,
            measured_cable=[list(m.state.base), [5.0, 6.0], list(THREE_GOALS[0])],
        )
    assert err.value.field == "measured_cable"


@pytest.mark.parametrize(
    ("poses", "field"),
    [
        ([[4.0, 7.5, 0.0]], "poses[0]"),  # not where the robot is
        ([[1.5, 7.5, 0.0], [5.0, 7.5, 0.0]], "poses[1]"),  # through square 4
        ([[1.5, 7.5, 0.0], [1.5, 16.0, 0.0]], "poses[1]"),  # off the map
        ([[1.5, 7.5]], "poses[0]"),  # no heading
        ([], "poses"),
    ],
)
def test_bad_tracks_name_the_pose(poses: list[list[float]], field: str) -> None:
    with pytest.raises(InvalidPath) as err:
        report_progress(new_mission(mission_body()), poses)
    assert err.value.field == field


def test_bad_missions_and_goals_name_the_field() -> None:
    with pytest.raises(InvalidProblem) as e1:
        new_mission({**mission_body(), "start": {"x": 3.75, "y": 7.5}})
    assert e1.value.field == "start"
    with pytest.raises(InvalidOption) as e2:
        new_mission(mission_body(planner={"max_candidates": 0}))
    assert e2.value.field == "planner.max_candidates"
    with pytest.raises(InvalidOption) as e3:
        new_mission(mission_body(planner={"colour": 1}))
    assert e3.value.field == "planner.colour"
    m = new_mission(mission_body())
    with pytest.raises(InvalidProblem) as e4:
        request_leg(m, {"x": 3.75, "y": 3.75})
    assert e4.value.field == "goal"
    with pytest.raises(InvalidOption) as e5:
        request_leg(m, _goal(THREE_GOALS[0]), h_signature=[12])
    assert e5.value.field == "h_signature[0]"


def test_the_class_is_the_previous_class_followed_by_the_track() -> None:
    """A loop round a square adds its letter; the reverse loop takes it off again."""
    m = new_mission(mission_body())
    h0 = m.state.h_signature
    loop = [(1.5, 7.5), (1.5, 9.375), (5.625, 9.375), (5.625, 5.625), (1.5, 5.625), (1.5, 7.5)]
    m = report_progress(m, poses_along(loop))
    assert m.state.h_signature == concat(h0, h_signature(loop, m.map.anchors)) == (1, 4, -1)
    m = report_progress(m, poses_along(loop[::-1]))
    assert m.state.h_signature == h0


def test_a_track_the_cable_cannot_have_allowed_is_refused() -> None:
    body = mission_body()
    body["cable"] = {**body["cable"], "length": 12.0}
    m = new_mission(body)
    for goal in THREE_GOALS[:2]:  # the cable needs 6.51, then 11.46 m of the 12
        m, plan, _ = request_leg(m, _goal(goal))
        assert plan.guide is not None
        m = report_progress(m, poses_along(plan.guide))
    onward = poses_along([THREE_GOALS[1], (9.375, 9.375), THREE_GOALS[2]])
    with pytest.raises(InvalidPath) as err:  # over square 6 the cable would need 13.66 m
        report_progress(m, onward)
    # named: the first pose that not even the taut cable reaches
    assert err.value.field is not None and err.value.field.startswith("poses[")
    assert "even pulled taut" in err.value.message
    index = int(err.value.field[len("poses[") : -1])
    h = h_signature([p[:2] for p in onward[: index + 1]], m.map.anchors)
    need = shortest_path_in_class(
        m.map, 0.0, m.state.base, onward[index][:2], concat(m.state.h_signature, h)
    )
    assert path_length(need) >= 12.0


def test_a_mission_whose_cable_gives_its_links_drives_every_leg_with_them() -> None:
    from tcfpp_core.sim.params import SimParams

    body = mission_body()
    body["cable"]["link_length"] = 1.0
    unit = SimParams(link_length=1.0)
    m = new_mission(body)
    assert m.link_length == 1.0 and new_mission(mission_body()).link_length is None
    m, plan, _ = request_leg(m, _goal(THREE_GOALS[0]))
    assert plan.guide is not None
    # taken as driven: the simulated tracking of the guide, with unit links
    m, _, _ = request_leg(m, _goal(THREE_GOALS[1]))
    ev = evaluate_path(load_problem("dots-1"), plan.guide, unit)
    expected = advance(m.states[0], ev.track, m.map, m.robot, sim=unit)
    assert m.states[1].nodes == expected.nodes
    with_default = advance(m.states[0], ev.track, m.map, m.robot)
    assert with_default.nodes != expected.nodes  # the links make a difference here
    # reported: the driven poses replayed with unit links too
    poses = poses_along(plan.guide)
    reported = report_progress(new_mission(body), poses)
    replayed = advance(reported.states[0], [tuple(p) for p in poses], m.map, m.robot, sim=unit)
    assert reported.states[1].nodes == replayed.nodes
    default = advance(reported.states[0], [tuple(p) for p in poses], m.map, m.robot)
    assert default.nodes != replayed.nodes
    # and the stored mission keeps them
    assert mission_from_dict(m.to_dict()).link_length == 1.0
