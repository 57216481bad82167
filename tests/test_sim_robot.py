"""Velocity motion model, Eq. 5."""

from __future__ import annotations

import math

from tcfpp_core.problem import Pose
from tcfpp_core.sim.robot import ACTIONS, motion_step, step_pose, wrap_angle


def test_eq5_straight_uses_the_heading_at_the_start_of_the_step() -> None:
    x, y, th = motion_step(1.0, 2.0, math.pi / 2, 1.0, 2.0, 0.1)
    assert math.isclose(x, 1.0, abs_tol=1e-12)
    assert math.isclose(y, 2.1)
    assert math.isclose(th, math.pi / 2 + 0.2)


def test_eq5_turn_in_place() -> None:
    p = step_pose(Pose(3.0, 4.0, 0.0), *ACTIONS[0], 0.1)
    assert (p.x, p.y) == (3.0, 4.0)
    assert math.isclose(p.theta, -0.2)


def test_heading_wraps_into_minus_pi_pi() -> None:
    assert math.isclose(wrap_angle(math.pi + 0.1), -math.pi + 0.1)
    assert wrap_angle(math.pi) == -math.pi
    assert math.isclose(wrap_angle(-math.pi - 0.1), math.pi - 0.1)
