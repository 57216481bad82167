"""The departure shortcut: a planned path's first metres straightened when that removes contacts.

Beyond the paper. In the Scenario 2 problems the robot starts on the deployed cable: its
last free nodes lie under the robot's disc, so every tracked path begins with cable–robot
contact steps (Eq. 9) until the robot has driven clear of them, about a robot radius. How
many steps that takes depends on the direction in which the path leaves the start, to a
few 0.1 s steps. A learned plan that follows its guide within a few centimetres can
therefore have one to three contact steps more than the guide, all within the first
second and a half.

:func:`shortcut_departure` tries, for each distance ``s`` of ``distances`` along the
planned path beyond its first vertex, the path that drives straight from the start to the
point at arc length ``s`` and then follows the plan. A variant is kept only if

* its straight segment keeps the robot radius from every obstacle,
* it has the plan's h-signature (the cable's class is unchanged),
* tracking it reaches the goal with strictly fewer contact steps (cable–obstacle plus
  cable–robot) than the plan,

and of those the one with the fewest contact steps wins (ties: the shorter tracked time,
then the shorter ``s``). The choice does not look at the guide; the plan beyond ``s`` is
the learned one.

Written here because no library straightens a path's start under a simulator's verdict;
the geometry (the point at an arc length, the rest of the line) is shapely's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from shapely.geometry import LineString
from shapely.ops import substring

from tcfpp_core._types import Point, Polyline
from tcfpp_core.geometry.clearance import clearance_field
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.learning.rollout import PlannedPath
from tcfpp_core.problem import Problem
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.metrics import Metrics
from tcfpp_core.sim.params import SimParams

__all__ = ["contact_steps", "departure_variant", "shortcut_departure"]


def contact_steps(m: Metrics) -> int:
    """Cable–obstacle plus cable–robot contact steps of a tracked run."""
    return int(m.n_co_steps) + int(m.n_cr_steps)


def departure_variant(path: Sequence[Point], s: float) -> Polyline | None:
    """``path`` with its start joined straight to the point at arc length ``s`` [m].

    ``None`` when ``s`` is not inside the path (``0 < s <`` its length).
    """
    pts: list[Point] = [(float(p[0]), float(p[1])) for p in path]
    if len(pts) < 2:
        return None
    line = LineString(pts)
    if not 0.0 < s < line.length - 1e-9:
        return None
    rest = substring(line, s, line.length)
    tail = [(float(x), float(y)) for x, y in rest.coords]
    out: list[Point] = [pts[0]]
    for q in tail:
        if math.dist(out[-1], q) > 1e-9:
            out.append(q)
    return tuple(out) if len(out) >= 2 else None


def shortcut_departure(
    problem: Problem,
    plan: PlannedPath,
    tracking: Metrics,
    sim: SimParams,
    distances: Sequence[float],
) -> tuple[PlannedPath, Metrics, float]:
    """The plan with its departure straightened where that removes contact steps.

    Args:
        problem: the problem.
        plan: the simplified greedy rollout.
        tracking: its tracked metrics.
        sim: the tracking parameters.
        distances: the arc lengths ``s`` tried [m].

    Returns:
        ``(plan, tracking, s)``: the chosen variant, its metrics and its ``s``; the plan
        itself, its metrics and ``0.0`` when no variant is better (or the plan does not
        reach the goal, or has no contacts).
    """
    if not tracking.reached_goal or contact_steps(tracking) == 0 or not distances:
        return plan, tracking, 0.0
    field = clearance_field(problem.map)
    radius = problem.robot.radius
    anchors = problem.map.anchors
    best: tuple[tuple[int, float, float], Polyline, Metrics] | None = None
    first = math.dist(plan.path[0], plan.path[1]) if len(plan.path) >= 2 else 0.0
    for s in sorted(float(d) for d in distances):
        if s <= first + 1e-9:
            continue  # a point on the first segment: the same path
        path = departure_variant(plan.path, s)
        if path is None:
            continue
        if field.segment(path[0], path[1]) < radius - 1e-9:
            continue
        if h_signature(path, anchors) != plan.h_signature:
            continue
        m = evaluate_path(problem, path, sim).metrics
        if not m.reached_goal or contact_steps(m) >= contact_steps(tracking):
            continue
        key = (contact_steps(m), float(m.time_s), s)  # fewest steps, then sooner, shorter
        if best is None or key < best[0]:
            best = (key, path, m)
    if best is None:
        return plan, tracking, 0.0
    (_, _, s), path, m = best
    return replace(plan, path=path), m, s
