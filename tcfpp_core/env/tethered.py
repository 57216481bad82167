"""The TCFPP Gymnasium environment, ``tcfpp/TetheredRobot-v0`` (paper §4.3, §6.1).

* Observation: the robot pose ``(x, y, θ)`` discretised to the paper's grid, 0.2 m in
  ``x, y`` and π/18 in θ (§6.1): each value is rounded to the nearest grid value, θ in
  ``[-π, π)``; a ``Box`` of float32 in metres and radians.
* Action: ``Discrete(3)``: 0 turn right ``(v, ω) = (0, −2)``, 1 straight ``(1, 0)``,
  2 turn left ``(0, 2)`` [m/s, rad/s], applied for Δt = 0.1 s by Eq. 5.
* Reward: Eq. 1–4, see :mod:`tcfpp_core.env.reward`; ``info["reward_terms"]`` holds every
  term of the step and sums to the reward.
* Termination: the goal is reached (centre within ``SimParams.goal_tolerance``), or the
  robot collides with an obstacle or leaves the map. Truncation: ``max_steps``, by
  default ``ceil(3 · L / (1 m/s · Δt)) + 100`` with ``L`` the longer of the reference path
  length and the start–goal distance.
* The dynamics are deterministic; the start is the problem's start pose, so ``reset``
  needs no randomness (it still seeds ``self.np_random`` as Gymnasium requires).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tcfpp_core._types import FloatArray, Point
from tcfpp_core.env.reward import REWARD_TERMS, RewardParams, _guide_step
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.problem import Problem
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.paths import path_length, resample_polyline, validate_path
from tcfpp_core.sim.robot import ACTIONS
from tcfpp_core.sim.simulator import TetheredSim

__all__ = [
    "ANGLE_RESOLUTION",
    "DEFAULT_REWARD",
    "ENV_ID",
    "POSITION_RESOLUTION",
    "TetheredRobotEnv",
]

ENV_ID = "tcfpp/TetheredRobot-v0"
"""The registered Gymnasium id."""

POSITION_RESOLUTION = 0.2
"""Discretisation of x and y in the observation [m] (§6.1)."""

ANGLE_RESOLUTION = math.pi / 18
"""Discretisation of θ in the observation [rad] (§6.1)."""

_N_ANGLES = 36

DEFAULT_REWARD = RewardParams()
"""The paper's reward weights (a frozen singleton, safe as a default argument)."""


def _default_max_steps(ref_len: float, straight: float, dt: float) -> int:
    return math.ceil(3.0 * max(ref_len, straight) / (ACTIONS[1][0] * dt)) + 100


class TetheredRobotEnv(gym.Env[np.ndarray, np.int64]):
    """A tethered robot driving to the goal of ``problem`` guided by ``reference_path``.

    Args:
        problem: the planning problem (map, start, goal, cable, robot).
        reference_path: the homotopy-aware reference path γ_ref (start to goal) [m].
        reward: reward weights (Eq. 2–4).
        sim: simulation parameters (Δt, link length, goal tolerance, ...).
        max_steps: truncation step limit; ``None`` derives it from the problem (above).
        use_reference: ``False`` drops the reference term g of Eq. 1 (ablation §6.3.4).

    Raises:
        InvalidPath: ``reference_path`` has fewer than two points, non-finite numbers or
            points outside the map (field ``reference_path[i]``).
        InvalidOption: ``max_steps`` is not a positive integer.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012  (Gymnasium convention)

    def __init__(
        self,
        problem: Problem,
        reference_path: Sequence[Point],
        *,
        reward: RewardParams = DEFAULT_REWARD,
        sim: SimParams = DEFAULT_SIM,
        max_steps: int | None = None,
        use_reference: bool = True,
    ) -> None:
        super().__init__()
        if not isinstance(problem, Problem):
            raise InvalidOption("must be a Problem", "problem")
        if not isinstance(reward, RewardParams):
            raise InvalidOption("must be a RewardParams", "reward")
        if not isinstance(sim, SimParams):
            raise InvalidOption("must be a SimParams", "sim")
        ref = validate_path(reference_path, problem.map, "reference_path")
        self.problem = problem
        self.reference_path = ref
        self.reward_params = reward
        self.sim_params = sim.for_cable(problem.cable)  # what is simulated: the cable's links win
        self.use_reference = bool(use_reference)
        self._sim = TetheredSim(problem, self.sim_params)
        r = problem.robot.radius
        self.waypoints: FloatArray = resample_polyline(ref, reward.waypoint_spacing)
        self.n_ref = int(self.waypoints.shape[0])
        self.r_progress = (
            reward.r_goal / self.n_ref if reward.r_progress is None else reward.r_progress
        )
        self.d_th = reward.deviation_threshold_radii * r
        self.waypoint_radius = r if reward.waypoint_radius is None else reward.waypoint_radius
        self._reached = np.zeros(self.n_ref, dtype=np.bool_)
        straight = math.dist(problem.start.xy, problem.goal.xy)
        if max_steps is None:
            max_steps = _default_max_steps(path_length(ref), straight, sim.dt)
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps <= 0:
            raise InvalidOption("must be a positive integer", "max_steps")
        self.max_steps = max_steps
        w, h = problem.map.width, problem.map.height
        self.observation_space = spaces.Box(
            low=np.array([0.0, 0.0, -math.pi], dtype=np.float32),
            high=np.array([w, h, math.pi], dtype=np.float32),
            dtype=np.float32,
        )
        self._width = float(w)
        self._height = float(h)
        self.action_space = spaces.Discrete(3)
        self._goal = problem.goal.xy
        self._steps = 0

    # -- helpers ---------------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        x, y, th = self._sim.pose.tolist()
        xd = round(x / POSITION_RESOLUTION) * POSITION_RESOLUTION
        yd = round(y / POSITION_RESOLUTION) * POSITION_RESOLUTION
        k = round(th / ANGLE_RESOLUTION) % _N_ANGLES  # th in [-π, π): k in 0 … 35
        td = (k if k < _N_ANGLES // 2 else k - _N_ANGLES) * ANGLE_RESOLUTION
        # clipped into the Box (a colliding robot may stand a little outside the map)
        xd = min(max(xd, 0.0), self._width)
        yd = min(max(yd, 0.0), self._height)
        return np.array((xd, yd, td), dtype=np.float32)

    @property
    def pose(self) -> tuple[float, float, float]:
        """The exact (not discretised) robot pose ``(x [m], y [m], θ [rad])``."""
        x, y, th = self._sim.pose
        return (float(x), float(y), float(th))

    @property
    def cable(self) -> tuple[Point, ...]:
        """The current cable nodes, base first."""
        return self._sim.cable

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new episode at the problem's start pose and initial cable.

        ``options`` accepts no keys (every parameter is a constructor argument); an
        unknown key raises :class:`InvalidOption`.
        """
        super().reset(seed=seed)
        if options:
            key = sorted(options)[0]
            raise InvalidOption("unknown reset option (none are accepted)", f"options.{key}")
        self._sim.reset()
        self._reached[:] = False
        self._steps = 0
        x, y, _ = self._sim.pose
        d, _ = _guide_step(self.waypoints, self._reached, float(x), float(y), self.waypoint_radius)
        return self._obs(), {"pose": self.pose, "d_nearest": d, "n_ref": self.n_ref}

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one action for Δt; returns ``(obs, reward, terminated, truncated, info)``."""
        a = int(action)
        if not 0 <= a < 3:
            raise InvalidOption(f"must be 0, 1 or 2, got {action!r}", "action")
        v, omega = ACTIONS[a]
        flags = self._sim.step(v, omega)
        self._steps += 1
        rp = self.reward_params
        x, y, th = self._sim.pose.tolist()
        reached_goal = math.hypot(x - self._goal[0], y - self._goal[1]) <= (
            self.sim_params.goal_tolerance
        )
        collision = bool(flags.robot_obstacle or flags.out_of_map)
        co = bool(flags.cable_obstacle)
        cr = bool(flags.cable_robot)
        terms = dict.fromkeys(REWARD_TERMS, 0.0)
        if reached_goal:
            terms["r_goal"] = rp.r_goal
        if collision:
            terms["p_robot_obstacle"] = rp.p_robot_obstacle
        if co:
            terms["p_cable_obstacle"] = rp.p_cable_obstacle
        if cr:
            terms["p_cable_robot"] = rp.p_cable_robot
        if omega != 0.0:
            terms["p_rotation"] = rp.p_rotation
        terms["p_time"] = rp.p_time
        d, new = _guide_step(self.waypoints, self._reached, x, y, self.waypoint_radius)
        if self.use_reference:
            terms["r_progress"] = self.r_progress * new
            if d > self.d_th:
                terms["p_deviation"] = -rp.deviation_weight * (d - self.d_th)
        reward = float(sum(terms.values()))
        terminated = reached_goal or collision
        truncated = not terminated and self._steps >= self.max_steps
        info: dict[str, Any] = {
            "reward_terms": terms,
            "reached_goal": reached_goal,
            "collision": collision,
            "robot_obstacle": bool(flags.robot_obstacle),
            "out_of_map": bool(flags.out_of_map),
            "cable_obstacle": co,
            "cable_robot": cr,
            "tether_limit": bool(flags.tether_limit),
            "d_nearest": d,
            "waypoints_reached": new,
            "pose": (x, y, th),
            "step": self._steps,
        }
        return self._obs(), reward, terminated, truncated, info
