"""Cable model (Eq. 6–7, pay-out, tether limit): invariants and hand-worked cases."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tcfpp_core.problem import problem_from_dict
from tcfpp_core.sim.cable import build_chain
from tcfpp_core.sim.params import SimParams
from tcfpp_core.sim.simulator import TetheredSim, attach_point

LINK = 0.2


def _problem(
    length: float = 15.0,
    nodes: list[list[float]] | None = None,
    theta: float = 0.0,
    start: tuple[float, float] = (3.0, 5.0),
) -> object:
    cable: dict[str, object] = {"base": [1.0, 5.0], "length": length}
    if nodes is not None:
        cable["nodes"] = nodes
    return problem_from_dict(
        {
            "map": {"width": 20.0, "height": 10.0, "obstacles": []},
            "start": {"x": start[0], "y": start[1], "theta": theta},
            "goal": {"x": 18.0, "y": 5.0},
            "cable": cable,
        }
    )


def _check_invariants(sim: TetheredSim, base: tuple[float, float], length: float) -> None:
    nodes = sim.cable_array
    assert tuple(nodes[0]) == base  # node 0 fixed at the base
    links = np.hypot(*np.diff(nodes, axis=0).T)
    assert links[0] <= LINK + 1e-9  # paying-out link
    np.testing.assert_allclose(links[1:], LINK, atol=1e-9)  # constant link length
    assert links.sum() <= length + 1e-9  # never more than the cable
    x, y, th = sim.pose
    ax, ay = attach_point(float(x), float(y), float(th), sim.offset)
    assert math.hypot(nodes[-1, 0] - ax, nodes[-1, 1] - ay) <= 1e-7  # last node at the robot


def test_build_chain_straight_segment() -> None:
    nodes, n, length = build_chain([(0.0, 0.0), (1.0, 0.0)], LINK, 5.0)
    # From the robot end: 1.0, 0.8, ..., 0.2, then the base; the remainder link is 0.2.
    np.testing.assert_allclose(nodes[:n, 0], [0.0, 0.2, 0.4, 0.6, 0.8, 1.0], atol=1e-12)
    assert length == 5.0


def test_build_chain_keeps_links_on_an_l_shaped_polyline() -> None:
    nodes, n, _ = build_chain([(0.0, 0.0), (1.0, 0.0), (1.0, 1.05)], LINK, 5.0)
    links = np.hypot(*np.diff(nodes[:n], axis=0).T)
    np.testing.assert_allclose(links[1:], LINK, atol=1e-9)
    assert 0.0 < links[0] <= LINK
    # every node lies on the polyline: on y = 0 (x in [0, 1]) or on x = 1
    for x, y in nodes[:n]:
        assert abs(y) < 1e-9 or abs(x - 1.0) < 1e-9


def test_straight_pull_pays_out_exactly_the_distance_driven() -> None:
    sim = TetheredSim(_problem())
    # base (1, 5), robot at (3, 5) heading +x, attachment at its rear (2.5, 5): 1.5 m out.
    assert math.isclose(sim.deployed_length, 1.5)
    for k in range(1, 31):
        flags = sim.step(1.0, 0.0)
        assert not flags.tether_limit
        assert math.isclose(sim.deployed_length, 1.5 + 0.1 * k, abs_tol=1e-9)
    _check_invariants(sim, (1.0, 5.0), 15.0)


def test_full_length_clips_the_step_and_reports_a_tether_limit() -> None:
    sim = TetheredSim(_problem(length=2.0))
    events = 0
    for _ in range(20):
        events += sim.step(1.0, 0.0).tether_limit
    # 2 m of cable from the base at x = 1: the attachment point stops at x = 3,
    # the centre at x = 3.5 (within the 2^-10 step bisection).
    assert math.isclose(float(sim.pose[0]), 3.5, abs_tol=1e-3)
    assert float(sim.pose[0]) <= 3.5 + 1e-9
    assert events == 15  # 5 free steps (0.5 m), then limited
    _check_invariants(sim, (1.0, 5.0), 2.0)


def test_scenario2_cable_is_resampled_and_ends_at_the_rear() -> None:
    nodes = [[1.0, 5.0], [2.0, 7.0], [4.0, 7.0], [3.0, 5.0]]
    sim = TetheredSim(_problem(nodes=nodes, theta=math.pi / 2))
    _check_invariants(sim, (1.0, 5.0), 15.0)
    assert sim.cable[-1] == attach_point(3.0, 5.0, math.pi / 2, 0.5)


@settings(max_examples=40, deadline=None)
@given(
    actions=st.lists(
        st.tuples(st.sampled_from([0.0, 0.5, 1.0]), st.sampled_from([-2.0, 0.0, 2.0])),
        min_size=1,
        max_size=120,
    ),
    length=st.sampled_from([1.7, 3.0, 8.0]),
)
def test_invariants_hold_for_any_command_sequence(
    actions: list[tuple[float, float]], length: float
) -> None:
    sim = TetheredSim(_problem(length=length, start=(2.5, 5.0)), SimParams())
    for v, w in actions:
        sim.step(v, w)
        _check_invariants(sim, (1.0, 5.0), length)


def test_after_a_u_turn_the_robot_drives_over_its_cable_and_folds_the_tail() -> None:
    sim = TetheredSim(_problem())
    for _ in range(30):  # out to x = 6: 4.5 m deployed
        sim.step(1.0, 0.0)
    for _ in range(16):  # turn round in place (16 x 0.2 rad ≈ π)
        sim.step(0.0, 2.0)
    out = sim.deployed_length
    for _ in range(25):  # drive back towards the base, over the cable
        sim.step(1.0, 0.0)
        _check_invariants(sim, (1.0, 5.0), 15.0)
    # the cable is not pushed: it stays deployed, its tail folded behind the robot
    assert math.isclose(sim.deployed_length, out, abs_tol=0.3)
    nodes = sim.cable_array
    assert nodes[:, 0].min() >= 1.0 - 1e-9
    assert nodes[:, 0].max() > float(sim.pose[0]) + 1.0


def test_head_on_push_slides_the_cable_onto_the_reel() -> None:
    # the deployed cable runs straight from the base (1, 5) under the robot to its rear;
    # the robot faces the base, so driving pushes the rigid chain straight back
    nodes = [[1.0, 5.0], [7.0, 5.0]]
    sim = TetheredSim(_problem(nodes=nodes, theta=math.pi, start=(6.5, 5.0)))
    assert math.isclose(sim.deployed_length, 6.0)
    for _ in range(25):
        assert not sim.step(1.0, 0.0).tether_limit
        _check_invariants(sim, (1.0, 5.0), 15.0)
    assert math.isclose(sim.deployed_length, 6.0 - 2.5, abs_tol=1e-9)
    cable = sim.cable_array
    assert cable[:, 0].min() >= 1.0 - 1e-12
    np.testing.assert_allclose(cable[:, 1], 5.0, atol=1e-12)


def test_turning_in_place_wraps_the_cable_round_the_body() -> None:
    # the rim attachment keeps node N-2 outside the disc for small turns; from about
    # 1 rad of in-place turning the first link wraps the body and Eq. 9 holds
    sim = TetheredSim(_problem(start=(5.0, 5.0)))
    flags = [sim.step(0.0, 2.0).cable_robot for _ in range(8)]
    assert flags == [False] * 4 + [True] * 4
    # skipping the first three nodes at the robot end ignores that wrap
    sim = TetheredSim(_problem(start=(5.0, 5.0)), SimParams(cr_excluded_nodes=3))
    assert not any(sim.step(0.0, 2.0).cable_robot for _ in range(8))
