"""The planned path of a trained policy: greedy rollout, then waypoint simplification.

:func:`plan_with_model` replays a policy greedily (``deterministic=True``: the action of
largest Q-value) in ``tcfpp/TetheredRobot-v0`` from the problem's start until the goal is
reached, the robot collides or the episode's step limit truncates it. The visited robot
positions (one per 0.1 s step) are then reduced to waypoints by :func:`simplify_path`.

Simplification is Ramer–Douglas–Peucker (Ramer 1972; Douglas & Peucker 1973) with two
extra acceptance tests on every shortcut segment: it keeps at least the clearance of the
robot positions it replaces (never closer to an obstacle or wall than the rollout was), and
the whole simplified path has the h-signature of the rollout. We hand-write RDP (30 lines)
because shapely's ``simplify`` takes no validity predicate; a rejected shortcut is split
at its farthest point, as RDP does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.geometry.clearance import clearance_field
from tcfpp_core.learning.train import build_env
from tcfpp_core.problem import Problem

__all__ = [
    "DEFAULT_SIMPLIFY_TOLERANCE",
    "PlannedPath",
    "greedy_rollout",
    "plan_with_model",
    "simplify_path",
]

DEFAULT_SIMPLIFY_TOLERANCE = 0.1
"""RDP tolerance [m]: half the 0.2 m state grid (§6.1)."""


@dataclass(frozen=True)
class PlannedPath:
    """A planned path.

    Attributes:
        path: simplified waypoints [m], start first.
        raw_path: the robot position after every rollout step [m], start first.
        reached_goal: the rollout ended at the goal (episode terminated by the goal).
        collision: the rollout ended with a robot–obstacle collision.
        steps: rollout steps taken.
        termination: ``"goal"``, ``"collision"`` or ``"step_limit"``.
        h_signature: h-signature of ``path`` (equal to that of ``raw_path``).
    """

    path: Polyline
    raw_path: Polyline
    reached_goal: bool
    collision: bool
    steps: int
    termination: str
    h_signature: HSignature

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``raw_path`` omitted: it has one point per step)."""
        return {
            "path": [list(p) for p in self.path],
            "reached_goal": self.reached_goal,
            "collision": self.collision,
            "steps": self.steps,
            "termination": self.termination,
            "h_signature": list(self.h_signature),
        }


def _position(env: Any) -> Point:
    x, y, _ = env.unwrapped.pose  # the exact pose, not the discretised observation
    return (float(x), float(y))


def greedy_rollout(model: Any, env: Any, *, seed: int = 0) -> tuple[Polyline, bool, bool, int]:
    """Roll ``model`` out greedily in ``env``.

    Returns:
        ``(positions, reached_goal, collision, steps)``; positions include the start.
    """
    obs, _ = env.reset(seed=seed)
    pts: list[Point] = [_position(env)]
    reached = collision = False
    steps = 0
    while True:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(int(action))
        steps += 1
        pts.append(_position(env))
        if terminated or truncated:
            reached = bool(info.get("reached_goal", False))
            collision = bool(info.get("collision", False))
            break
    return tuple(pts), reached, collision, steps


def _dedupe(points: Sequence[Point]) -> list[Point]:
    out: list[Point] = []
    for p in points:
        if not out or math.dist(out[-1], p) > 1e-9:
            out.append((float(p[0]), float(p[1])))
    return out


def simplify_path(
    problem: Problem,
    points: Sequence[Point],
    tolerance: float = DEFAULT_SIMPLIFY_TOLERANCE,
) -> Polyline:
    """RDP-simplify ``points`` keeping clearance and the h-signature (see module doc).

    Args:
        problem: gives obstacles, walls and ray anchors.
        points: the dense path [m].
        tolerance: largest distance [m] of a dropped point from its shortcut.
    """
    from tcfpp_core.homotopy.signature import h_signature

    pts = _dedupe(points)
    if len(pts) <= 2:
        return tuple(pts) if len(pts) == 2 else tuple(pts + pts)
    field = clearance_field(problem.map)
    arr = np.asarray(pts, dtype=float)
    clear = field.points(arr)
    anchors = problem.map.anchors
    keep = np.zeros(len(pts), dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = arr[i], arr[j]
        seg = b - a
        norm = float(np.hypot(seg[0], seg[1]))
        mid = arr[i + 1 : j]
        if norm < 1e-12:
            dev = np.hypot(mid[:, 0] - a[0], mid[:, 1] - a[1])
        else:
            dev = np.abs(seg[0] * (mid[:, 1] - a[1]) - seg[1] * (mid[:, 0] - a[0])) / norm
        k = int(np.argmax(dev)) + i + 1
        ok = float(dev.max()) <= tolerance
        if ok:
            ok = field.segment(tuple(a), tuple(b)) >= float(clear[i : j + 1].min()) - 1e-9
        if ok:
            sub = [pts[t] for t in range(i, j + 1)]
            ok = h_signature([pts[i], pts[j]], anchors) == h_signature(sub, anchors)
        if not ok:
            keep[k] = True
            stack.append((i, k))
            stack.append((k, j))
    out = tuple(p for p, kept in zip(pts, keep, strict=True) if kept)
    if h_signature(out, anchors) != h_signature(pts, anchors):  # pragma: no cover - guard
        return tuple(pts)
    return out


def _finish(
    problem: Problem,
    raw: Polyline,
    reached: bool,
    collision: bool,
    steps: int,
    tolerance: float,
) -> PlannedPath:
    from tcfpp_core.homotopy.signature import h_signature

    path = simplify_path(problem, raw, tolerance)
    goal = problem.goal.xy
    if reached and math.dist(path[-1], goal) > 1e-9:
        # The episode ends within the goal tolerance; finish the path on the goal itself
        # if that last short segment keeps clear of obstacles (it always should).
        field = clearance_field(problem.map)
        if field.segment(path[-1], goal) >= problem.robot.radius - 1e-9:
            path = (*path, goal)
    term = "goal" if reached else ("collision" if collision else "step_limit")
    return PlannedPath(
        path=path,
        raw_path=raw,
        reached_goal=reached,
        collision=collision,
        steps=steps,
        termination=term,
        h_signature=h_signature(path, problem.map.anchors),
    )


def plan_with_model(
    model: Any,
    problem: Problem,
    reference_path: Sequence[Point],
    *,
    reward: Any = None,
    sim: Any = None,
    max_steps: int | None = None,
    use_reference: bool = True,
    seed: int = 0,
    tolerance: float = DEFAULT_SIMPLIFY_TOLERANCE,
) -> PlannedPath:
    """Greedy rollout of ``model`` in the environment, simplified to waypoints.

    Args:
        model: a stable-baselines3 ``DQN`` (or anything with ``predict``).
        problem: the problem.
        reference_path: the path the environment's reward g follows.
        reward, sim, max_steps, use_reference: as the environment was trained with.
        seed: the environment's reset seed (the environment is deterministic).
        tolerance: RDP tolerance [m].
    """
    env = build_env(
        problem,
        reference_path,
        reward=reward,
        sim=sim,
        max_steps=max_steps,
        use_reference=use_reference,
    )
    try:
        raw, reached, collision, steps = greedy_rollout(model, env, seed=seed)
    finally:
        env.close()
    return _finish(problem, raw, reached, collision, steps, tolerance)
