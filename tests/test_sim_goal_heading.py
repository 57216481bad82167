"""A goal heading: tracking ends with the turn in place to it, and the metrics count it."""

from __future__ import annotations

import math

from tcfpp_core.homotopy.reference import compute_reference_path
from tcfpp_core.maps import load_map_dict
from tcfpp_core.problem import problem_from_dict
from tcfpp_core.sim.evaluate import HEADING_TOLERANCE, evaluate_path


def _run(theta: float | None) -> tuple[int, float | None, int, bool]:
    data = load_map_dict("two-bars-1")
    data["goal"].pop("theta", None)
    if theta is not None:
        data["goal"]["theta"] = theta
    problem = problem_from_dict(data)
    guide = compute_reference_path(problem).guide
    assert guide is not None
    m = evaluate_path(problem, guide).metrics
    return m.turn_in_place_steps, m.goal_heading_error, m.steps, m.reached_goal


def test_without_a_heading_tracking_is_as_before() -> None:
    turns, err, _, reached = _run(None)
    assert reached and turns == 0 and err is None


def test_a_heading_adds_a_turn_in_place_counted_in_the_steps() -> None:
    _, _, plain_steps, _ = _run(None)
    for theta in (math.pi / 2, -math.pi / 2, math.pi):
        turns, err, steps, reached = _run(theta)
        assert reached
        assert turns > 0 and steps == plain_steps + turns
        assert err is not None and err <= HEADING_TOLERANCE
