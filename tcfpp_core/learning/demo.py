"""Demonstrations from the guide: a heading controller on the paper's three actions.

The controller turns in place while the heading error to a point ``lookahead`` [m] ahead
on the guide exceeds ``tolerance`` [rad], and drives straight otherwise
(:func:`heading_action`). On the 20 experiment problems it reaches the goal along the
guide on all 20 (``benchmarks/guide_tracking.py``), so its transitions are a teacher for
the fast preset (:mod:`tcfpp_core.learning.fast`), in the manner of DQN from
demonstrations (Hester et al. 2018, "Deep Q-learning from Demonstrations", AAAI).

:func:`collect_demonstrations` drives the training environment itself (same reward, same
observation), so the transitions can go straight into the DQN's replay buffer. The first
episode is the controller alone; the others execute a random action with probability
``noise`` at each step and label every visited state with the controller's action, the
relabelling of DAgger (Ross, Gordon & Bagnell 2011), so the teacher also says how to come
back to the guide from states it never visits itself.

Pure NumPy; no torch here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcfpp_core._types import FloatArray, Point
from tcfpp_core.geometry.polyline import resample_polyline

__all__ = [
    "DEFAULT_LOOKAHEAD",
    "DEFAULT_TOLERANCE",
    "Demonstrations",
    "HeadingController",
    "collect_demonstrations",
    "heading_action",
]

DEFAULT_LOOKAHEAD = 0.6
"""Distance [m] of the heading target ahead on the path."""

DEFAULT_TOLERANCE = 0.15
"""Heading error [rad] above which the controller turns in place."""

_SPACING = 0.1
"""Resampling of the path for the controller [m]."""

_SEARCH = 20
"""How many resampled points ahead of the last nearest one the controller looks for the
new nearest one (it never jumps back along the path, nor across a loop of it)."""


def heading_action(error: float, tolerance: float = DEFAULT_TOLERANCE) -> int:
    """The paper's action for a heading error [rad]: 1 straight, 2 left, 0 right."""
    if abs(error) < tolerance:
        return 1
    return 2 if error > 0 else 0


class HeadingController:
    """Follows a path with the paper's three actions (see the module doc).

    Args:
        path: waypoints, start to goal [m].
        lookahead: distance of the heading target ahead on the path [m].
        tolerance: heading error above which it turns in place [rad].
    """

    def __init__(
        self,
        path: Sequence[Point],
        lookahead: float = DEFAULT_LOOKAHEAD,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> None:
        self._wp: FloatArray = resample_polyline(np.asarray(path, dtype=float), _SPACING)
        self.lookahead = lookahead
        self.tolerance = tolerance
        self._idx = 0

    def reset(self) -> None:
        """Start again from the path's beginning."""
        self._idx = 0

    def action(self, pose: tuple[float, float, float]) -> int:
        """The action at the exact pose ``(x [m], y [m], θ [rad])``."""
        x, y, th = pose
        wp = self._wp
        window = wp[self._idx : self._idx + _SEARCH]
        self._idx += int(np.argmin(np.hypot(window[:, 0] - x, window[:, 1] - y)))
        j = self._idx
        while j < len(wp) - 1 and math.hypot(wp[j, 0] - x, wp[j, 1] - y) < self.lookahead:
            j += 1
        error = (math.atan2(wp[j, 1] - y, wp[j, 0] - x) - th + math.pi) % (2 * math.pi) - math.pi
        return heading_action(error, self.tolerance)


@dataclass(frozen=True)
class Demonstrations:
    """Transitions of the training environment driven by the controller.

    Attributes:
        obs: observations ``(N, 3)``.
        actions: executed actions ``(N,)``.
        expert_actions: the controller's action at each observation ``(N,)`` (equal to
            ``actions`` in the noiseless episode).
        rewards: rewards ``(N,)``.
        next_obs: next observations ``(N, 3)``.
        dones: the episode terminated (goal or collision; not a truncation) ``(N,)``.
        episodes: episodes driven.
        teacher_reached_goal: the noiseless episode reached the goal.
        teacher_return: its return.
    """

    obs: FloatArray
    actions: np.ndarray
    expert_actions: np.ndarray
    rewards: FloatArray
    next_obs: FloatArray
    dones: np.ndarray
    episodes: int
    teacher_reached_goal: bool
    teacher_return: float

    def __len__(self) -> int:
        return int(self.actions.shape[0])

    def __add__(self, other: Demonstrations) -> Demonstrations:
        """Both sets of transitions (the teacher's flags are this one's)."""
        return Demonstrations(
            obs=np.concatenate([self.obs, other.obs]),
            actions=np.concatenate([self.actions, other.actions]),
            expert_actions=np.concatenate([self.expert_actions, other.expert_actions]),
            rewards=np.concatenate([self.rewards, other.rewards]),
            next_obs=np.concatenate([self.next_obs, other.next_obs]),
            dones=np.concatenate([self.dones, other.dones]),
            episodes=self.episodes + other.episodes,
            teacher_reached_goal=self.teacher_reached_goal,
            teacher_return=self.teacher_return,
        )


def collect_demonstrations(
    env: Any,
    path: Sequence[Point],
    *,
    episodes: int = 1,
    noise: float = 0.0,
    seed: int = 0,
    lookahead: float = DEFAULT_LOOKAHEAD,
    tolerance: float = DEFAULT_TOLERANCE,
    driver: Callable[[np.ndarray], int] | None = None,
) -> Demonstrations:
    """Drive ``env`` (a ``TetheredRobotEnv``) with the controller along ``path``.

    With ``driver`` (a learner's greedy action for an observation), the learner drives
    every episode (with the same ``noise``) and the controller only labels the states it
    visits: one round of DAgger. Without it, the first episode is the noiseless teacher.

    Args:
        env: the training environment (its ``pose`` property gives the exact pose).
        path: the path to follow (the training path) [m].
        episodes: episodes in all; the first is noiseless.
        noise: probability of a random executed action in the other episodes [1].
        seed: seeds the noise.
        lookahead, tolerance: the controller's parameters.
    """
    rng = np.random.default_rng(seed)
    ctrl = HeadingController(path, lookahead, tolerance)
    obs_l: list[np.ndarray] = []
    next_l: list[np.ndarray] = []
    act_l: list[int] = []
    exp_l: list[int] = []
    rew_l: list[float] = []
    done_l: list[bool] = []
    teacher_reached, teacher_return = False, 0.0
    base = env.unwrapped
    for ep in range(max(1, episodes)):
        obs, _ = env.reset(seed=seed)
        ctrl.reset()
        total = 0.0
        while True:
            expert = ctrl.action(base.pose)
            act = expert if driver is None else int(driver(obs))
            noisy = driver is not None or ep > 0
            if noisy and noise > 0 and rng.random() < noise:
                act = int(rng.integers(3))
            nxt, reward, terminated, truncated, info = env.step(act)
            obs_l.append(obs)
            next_l.append(nxt)
            act_l.append(act)
            exp_l.append(expert)
            rew_l.append(float(reward))
            done_l.append(bool(terminated))
            total += float(reward)
            obs = nxt
            if terminated or truncated:
                break
        if ep == 0:
            teacher_reached = bool(info.get("reached_goal", False))
            teacher_return = total
    return Demonstrations(
        obs=np.asarray(obs_l, dtype=np.float32),
        actions=np.asarray(act_l, dtype=np.int64),
        expert_actions=np.asarray(exp_l, dtype=np.int64),
        rewards=np.asarray(rew_l, dtype=np.float32),
        next_obs=np.asarray(next_l, dtype=np.float32),
        dones=np.asarray(done_l, dtype=np.bool_),
        episodes=max(1, episodes),
        teacher_reached_goal=teacher_reached,
        teacher_return=teacher_return,
    )
