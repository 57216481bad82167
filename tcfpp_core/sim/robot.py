"""Kinematics-based robot: the velocity motion model, Eq. 5 of the paper (Thrun 2002).

The state is ``(x, y, θ)``; the control ``(v, ω)`` is applied for one step Δt using the
heading at the start of the step (explicit Euler, exactly Eq. 5). The heading is kept in
``[-π, π)``.
"""

from __future__ import annotations

import math

from numba import njit

from tcfpp_core.problem import Pose

__all__ = ["ACTIONS", "motion_step", "step_pose", "wrap_angle"]

ACTIONS: tuple[tuple[float, float], ...] = ((0.0, -2.0), (1.0, 0.0), (0.0, 2.0))
"""The discrete actions (v [m/s], ω [rad/s]) of §6.1: turn right, go straight, turn left."""


@njit(cache=True)
def wrap_angle(a: float) -> float:
    """``a`` [rad] wrapped into ``[-π, π)``."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def motion_step(
    x: float, y: float, theta: float, v: float, omega: float, dt: float
) -> tuple[float, float, float]:
    """One step of Eq. 5: ``x += v cos θ Δt``, ``y += v sin θ Δt``, ``θ += ω Δt``."""
    return (
        x + v * math.cos(theta) * dt,
        y + v * math.sin(theta) * dt,
        wrap_angle(theta + omega * dt),
    )


def step_pose(pose: Pose, v: float, omega: float, dt: float) -> Pose:
    """Eq. 5 on a :class:`~tcfpp_core.problem.Pose` (convenience wrapper)."""
    x, y, th = motion_step(pose.x, pose.y, pose.theta, v, omega, dt)
    return Pose(x, y, th)
