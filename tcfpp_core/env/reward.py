"""Reward of the TCFPP environment: Eq. 1–4 of the paper (§4.3), with its parameters.

``r = f + g`` (Eq. 1). Every applicable term of Eq. 2 is added in the same step (the
terms are not exclusive: a step that reaches the goal also pays ``p_time``):

* ``f`` (Eq. 2): ``r_goal`` on reaching the goal, ``p_robot_obstacle`` on a robot–obstacle
  collision or leaving the map, ``p_cable_obstacle`` when Eq. 8 holds, ``p_cable_robot``
  when Eq. 9 holds, ``p_rotation`` for a turn action, ``p_time`` every step.
* ``g`` (Eq. 3): ``r_progress`` for each reference waypoint reached for the first time in
  the episode, and the deviation penalty of Eq. 4, subtracted:
  ``−w · (d_nearest − d_th)`` when ``d_nearest > d_th``, ``d_th = 2.5 · r_rbt``.

The reference path is densely resampled (every ``waypoint_spacing`` m, the state grid),
so that the distance to the nearest waypoint is the distance to the path within
``spacing / 2``; ``n_ref`` in ``r_progress = r_goal / n_ref`` counts the resampled
waypoints, so the progress reward over the whole path sums to ``r_goal``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numba import njit

from tcfpp_core._params import params_from_overrides
from tcfpp_core._types import FloatArray
from tcfpp_core.exceptions import InvalidOption

__all__ = ["REWARD_TERMS", "RewardParams", "reward_params_from_dict"]

REWARD_TERMS: tuple[str, ...] = (
    "r_goal",
    "p_robot_obstacle",
    "p_cable_obstacle",
    "p_cable_robot",
    "p_rotation",
    "p_time",
    "r_progress",
    "p_deviation",
)
"""Names of the reward terms reported in ``info["reward_terms"]`` (first six: f, last: g)."""

_OPTIONAL = ("r_progress", "waypoint_radius")


@dataclass(frozen=True, slots=True)
class RewardParams:
    """Reward weights (paper §4.3 defaults).

    Attributes:
        r_goal: reward for reaching the goal, Eq. 2 (50).
        p_robot_obstacle: penalty for a robot–obstacle collision (or leaving the map),
            Eq. 2 (−1.0); the episode then terminates.
        p_cable_obstacle: penalty p_co per step in which Eq. 8 holds, Eq. 2 (−1.0).
        p_cable_robot: penalty p_cr per step in which Eq. 9 holds, Eq. 2 (−0.5).
        p_rotation: penalty per in-place turn action, Eq. 2 (−0.1).
        p_time: penalty every time step, Eq. 2 (−0.001).
        r_progress: reward per reference waypoint reached, Eq. 3; ``None`` means
            ``r_goal / n_ref`` with ``n_ref`` the number of resampled waypoints.
        deviation_weight: w in the deviation penalty ``−w (d_nearest − d_th)``, Eq. 4
            (the paper: 1) [1/m].
        deviation_threshold_radii: d_th in robot radii, Eq. 4 (2.5, i.e. d_th = 2.5 r_rbt).
        waypoint_spacing: resampling step of the reference path [m] (the 0.2 m state grid).
        waypoint_radius: a waypoint is reached when the robot centre is within this
            distance [m]; ``None`` means the robot radius (the disc covers it).
    """

    r_goal: float = 50.0
    p_robot_obstacle: float = -1.0
    p_cable_obstacle: float = -1.0
    p_cable_robot: float = -0.5
    p_rotation: float = -0.1
    p_time: float = -0.001
    r_progress: float | None = None
    deviation_weight: float = 1.0
    deviation_threshold_radii: float = 2.5
    waypoint_spacing: float = 0.2
    waypoint_radius: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name in _OPTIONAL:
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidOption(f"must be a number, got {type(value).__name__}", f.name)
            if not math.isfinite(value):
                raise InvalidOption("must be finite", f.name)
        for name in ("waypoint_spacing",):
            if getattr(self, name) <= 0.0:
                raise InvalidOption("must be positive", name)
        for name in ("deviation_threshold_radii", "deviation_weight"):
            if getattr(self, name) < 0.0:
                raise InvalidOption("must be non-negative", name)
        if self.waypoint_radius is not None and self.waypoint_radius <= 0.0:
            raise InvalidOption("must be positive", "waypoint_radius")

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON object."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def reward_params_from_dict(data: Mapping[str, Any] | None, prefix: str = "reward") -> RewardParams:
    """Build :class:`RewardParams` from a JSON object of overrides.

    Raises:
        InvalidOption: an unknown key or a bad value, naming ``prefix.key``.
    """
    return params_from_overrides(RewardParams, data, prefix)


@njit(cache=True)
def _guide_step(
    waypoints: FloatArray, reached: np.ndarray, x: float, y: float, radius: float
) -> tuple[float, int]:
    """Distance [m] to the nearest waypoint, and how many waypoints are newly reached.

    Marks newly reached waypoints (within ``radius``) in ``reached``.
    """
    best = np.inf
    new = 0
    r2 = radius * radius
    for i in range(waypoints.shape[0]):
        dx = waypoints[i, 0] - x
        dy = waypoints[i, 1] - y
        d2 = dx * dx + dy * dy
        if d2 < best:
            best = d2
        if d2 <= r2 and not reached[i]:
            reached[i] = True
            new += 1
    return math.sqrt(best), new
