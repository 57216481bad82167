"""Unwinding advice: why a goal is out of the cable's reach, and the nearest fix.

When Algorithm 2 finds no feasible class, the paper's advice is "redefine the goal"
(§4.2). Knowing the classes, we can say more:

* **Why.** Each examined start→goal class, the class the cable would have at the goal
  (``h(cable) ◇ h(path)``) and the cable that class needs, against the cable's length
  (the candidates of :class:`~tcfpp_core.homotopy.reference.ReferencePathResult`); and
  the shortest cable any class needs, the thin shortest base→goal path (``min_required``):
  a cable of class ``g`` is no shorter than it, and every class is some robot path's
  cable class (``g = h(cable) ◇ h`` for ``h = h(cable)⁻¹ ◇ g``), so the goal is beyond
  the cable's reach whatever the winding exactly when ``min_required >= length``.
* **A via-point that unwinds** (when ``min_required < length``: the cable would fit once
  unwound, but the planner found no route). The cable's word is ``w = a1 … an``; a return
  leg whose class is ``(an … a(n−k+1))⁻¹`` leaves the cable ``a1 … a(n−k)``: the last ``k``
  letters undone. The via-point is a free robot position next to the taut current cable
  where its prefix has that class (the robot goes back along its cable, the other way
  round the obstacles it wound). For ``k = 1, 2, …`` (least unwinding first), the advice is
  the first via-point whose return leg exists and from which Algorithm 2 finds the goal
  feasible with the unwound cable. Following it is two legs: the return leg (request it
  with the advice's ``h_signature``), then the goal.
* **The nearest reachable point**, otherwise: along the thin shortest base→goal path, back
  from ``min(min_required, length) − 0.5 m`` in steps of 0.5 m, the first free robot
  position near it that Algorithm 2 finds feasible from the current state. The cable's
  shortest way to the goal is the direction in which the goal's distance falls fastest
  with the cable's length.

Each check is a full, budgeted Algorithm 2 run; at most :data:`MAX_CHECKS` of them are
made, so the advice can come back ``"none"`` on a budget (it says so).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import InvalidProblem, NoPath
from tcfpp_core.geometry.clearance import clearance_field
from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.homotopy.hsearch import ClassEnumerator, shortest_path_in_class
from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path
from tcfpp_core.homotopy.signature import concat, concat_words, h_signature, invert, segment_words
from tcfpp_core.homotopy.visibility import visibility_graph
from tcfpp_core.mission.state import CableState, first_crossing, state_problem
from tcfpp_core.problem import Frame, Pose, Robot, WorldMap

__all__ = ["ADVICE_KINDS", "MAX_CHECKS", "Advice", "advise"]

ADVICE_KINDS = ("via_point", "nearest_reachable", "none")

MAX_CHECKS = 12
"""Most Algorithm 2 runs one advice makes."""

_SAMPLE = 0.1  # spacing of the points tried along a cable [m]
_STEP_BACK = 0.5  # nearest reachable point: spacing of the tries along the cable's way [m]
_SPARE = 0.05  # clearance kept beyond the robot radius by a proposed point [m]
_RINGS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5)  # distances [m] searched for a free point
_DIRECTIONS = 16
_TRIES_PER_K = 3  # via-points tried per number of unwound letters


@dataclass(frozen=True)
class Advice:
    """What to do about an infeasible goal (see the module docstring).

    Attributes:
        kind: ``"via_point"``, ``"nearest_reachable"`` or ``"none"``.
        message: the advice in words.
        cable_length: the cable's length L [m].
        min_required_length: the shortest cable any class needs to reach the goal (the
            thin shortest base→goal path) [m], or ``None`` if the base and the goal are not
            connected.
        via_point: the via-point [m] (``via_point``).
        h_signature: class of the return leg, robot→via-point (``via_point``).
        unwound: the letters of the cable's word the return leg undoes, in the cable's
            order (``via_point``).
        via_cable_h_signature: the cable's class at the via-point (``via_point``).
        via_required_length: the taut cable there [m] (``via_point``).
        via_path: the return leg's shortest path [m] (``via_point``).
        then_h_signature: class of Algorithm 2's path via-point→goal (``via_point``).
        then_required_length: the cable it needs at the goal [m] (``via_point``).
        point: the nearest reachable point [m] (``nearest_reachable``).
        distance_to_goal: its distance from the goal [m] (``nearest_reachable``).
        checks: Algorithm 2 runs made.
    """

    kind: str
    message: str
    cable_length: float
    min_required_length: float | None
    via_point: Point | None = None
    h_signature: HSignature | None = None
    unwound: HSignature = ()
    via_cable_h_signature: HSignature | None = None
    via_required_length: float | None = None
    via_path: Polyline = ()
    then_h_signature: HSignature | None = None
    then_required_length: float | None = None
    point: Point | None = None
    distance_to_goal: float | None = None
    checks: int = 0

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """The advice as JSON, its points in ``frame``'s map frame (``None``: grid frame)."""
        fr = frame or Frame()

        def hs(h: HSignature | None) -> list[int] | None:
            return None if h is None else list(h)

        def pt(p: Point | None) -> list[float] | None:
            return None if p is None else list(fr.to_map(p))

        return {
            "kind": self.kind,
            "message": self.message,
            "cable_length": self.cable_length,
            "min_required_length": self.min_required_length,
            "via_point": pt(self.via_point),
            "h_signature": hs(self.h_signature),
            "unwound": list(self.unwound),
            "via_cable_h_signature": hs(self.via_cable_h_signature),
            "via_required_length": self.via_required_length,
            "via_path": fr.path_to_map(self.via_path),
            "then_h_signature": hs(self.then_h_signature),
            "then_required_length": self.then_required_length,
            "point": pt(self.point),
            "distance_to_goal": self.distance_to_goal,
            "checks": self.checks,
        }


class _Budget:
    def __init__(self) -> None:
        self.used = 0

    @property
    def left(self) -> bool:
        return self.used < MAX_CHECKS


def _free_spot(
    wmap: WorldMap,
    radius: float,
    near: Point,
    accept: Any,
) -> Point | None:
    """The free robot position nearest ``near`` on a few rings around it that ``accept``
    takes, or ``None``."""
    field = clearance_field(wmap)
    for d in _RINGS:
        angles = [0.0] if d == 0.0 else [2 * math.pi * j / _DIRECTIONS for j in range(_DIRECTIONS)]
        pts = [(near[0] + d * math.cos(a), near[1] + d * math.sin(a)) for a in angles]
        clear = field.points(pts)
        for p, c in zip(pts, clear.tolist(), strict=True):
            if c >= radius + _SPARE and first_crossing(wmap, [near, p]) is None and accept(p):
                return p
    return None


def _prefix_words(path: Polyline, anchors: Sequence[Point]) -> tuple[np.ndarray, list[HSignature]]:
    """Points every :data:`_SAMPLE` m along ``path`` and the reduced word of ``path`` from
    its start to each of them."""
    pts = resample_polyline(path, _SAMPLE)
    words = segment_words(pts[:-1], pts[1:], anchors)
    prefix: list[HSignature] = [()]
    for w in words:
        prefix.append(concat_words(prefix[-1], w))
    return pts, prefix


def _spread(idx: list[int], n: int) -> list[int]:
    """Up to ``n`` entries of ``idx``: its middle first, then its quartiles."""
    if not idx:
        return []
    picks = [idx[len(idx) // 2], idx[len(idx) // 4], idx[(3 * len(idx)) // 4]]
    out: list[int] = []
    for i in picks:
        if i not in out:
            out.append(i)
    return out[:n]


def _via_point(
    state: CableState,
    goal: Pose,
    wmap: WorldMap,
    robot: Robot,
    params: HomotopyParams,
    budget: _Budget,
    min_required: float,
) -> Advice | None:
    base, start = state.base, state.pose.xy
    w = state.h_signature
    try:
        taut = shortest_path_in_class(
            wmap, 0.0, base, start, w, max_expansions=params.max_expansions
        )
    except NoPath:
        return None
    pts, prefix = _prefix_words(taut, wmap.anchors)
    for k in range(1, len(w) + 1):
        g1 = w[: len(w) - k]
        h1 = concat(invert(w), g1)
        stretch = [i for i, p in enumerate(prefix) if p == g1]
        for i in _spread(stretch, _TRIES_PER_K):
            if not budget.left:
                return None
            laid: Polyline = tuple((float(x), float(y)) for x, y in pts[: i + 1])

            def keeps_class(v: Point, laid: Polyline = laid, g1: HSignature = g1) -> bool:
                return h_signature((*laid, v), wmap.anchors) == g1

            via = _free_spot(wmap, robot.radius, laid[-1], keeps_class)
            if via is None:
                continue
            try:
                back = shortest_path_in_class(
                    wmap, robot.radius, start, via, h1, max_expansions=params.max_expansions
                )
                req1 = path_length(
                    shortest_path_in_class(
                        wmap, 0.0, base, via, g1, max_expansions=params.max_expansions
                    )
                )
            except NoPath:
                continue
            if req1 >= state.length:
                continue
            unwound = CableState(
                pose=Pose(via[0], via[1], state.pose.theta),
                base=base,
                length=state.length,
                nodes=(*laid, via),
                h_signature=g1,
                taut_length=req1,
            )
            budget.used += 1
            try:
                then = compute_reference_path(state_problem(unwound, goal, wmap, robot), params)
            except (InvalidProblem, NoPath):
                continue
            if not then.feasible:
                continue
            letters = w[len(w) - k :]
            vx, vy = wmap.frame.to_map(via)  # the message speaks in the map frame
            return Advice(
                kind="via_point",
                message=(
                    f"The cable (class {list(w)}) is wound too far to reach the goal: first "
                    f"drive back to ({vx:.2f}, {vy:.2f}) in class {list(h1)}, which "
                    f"undoes {list(letters)} and leaves the cable {list(g1)} "
                    f"({req1:.2f} m taut); from there the goal needs "
                    f"{then.required_cable_length:.2f} m of the {state.length:g} m."
                ),
                cable_length=state.length,
                min_required_length=min_required,
                via_point=via,
                h_signature=h1,
                unwound=letters,
                via_cable_h_signature=g1,
                via_required_length=req1,
                via_path=back,
                then_h_signature=then.h_signature,
                then_required_length=then.required_cable_length,
                checks=budget.used,
            )
    return None


def _nearest_reachable(
    state: CableState,
    goal: Pose,
    wmap: WorldMap,
    robot: Robot,
    params: HomotopyParams,
    budget: _Budget,
    way: Polyline,
    min_required: float,
) -> Advice | None:
    line = resample_polyline(way, _SAMPLE)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))))
    s = min(min_required, state.length) - _STEP_BACK
    tried: set[Point] = set()
    while s > 0.0 and budget.left:
        j = int(np.searchsorted(arc, s))
        near = (float(line[j, 0]), float(line[j, 1]))
        s -= _STEP_BACK
        spot = _free_spot(wmap, robot.radius, near, lambda p: True)
        if spot is None or spot in tried:
            continue
        tried.add(spot)
        budget.used += 1
        try:
            result = compute_reference_path(
                state_problem(state, Pose(spot[0], spot[1]), wmap, robot), params
            )
        except (InvalidProblem, NoPath):
            continue
        if result.feasible:
            dist = math.dist(spot, goal.xy)
            sx, sy = wmap.frame.to_map(spot)  # the message speaks in the map frame
            if min_required >= state.length:
                why = (
                    f"The goal needs at least {min_required:.2f} m of cable whatever the "
                    f"route (the shortest way from the base), more than the "
                    f"{state.length:g} m"
                )
            else:
                why = (
                    f"No drivable route to the goal found within the planner's budget keeps "
                    f"the cable within its {state.length:g} m"
                )
            return Advice(
                kind="nearest_reachable",
                message=(
                    f"{why}; the nearest reachable point on the cable's way to it is "
                    f"({sx:.2f}, {sy:.2f}), {dist:.2f} m from the goal (its cable "
                    f"needs {result.required_cable_length:.2f} m)."
                ),
                cable_length=state.length,
                min_required_length=min_required,
                point=spot,
                distance_to_goal=dist,
                checks=budget.used,
            )
    return None


def advise(
    state: CableState,
    goal: Pose,
    wmap: WorldMap,
    robot: Robot,
    params: HomotopyParams | None = None,
) -> Advice:
    """The advice for a goal Algorithm 2 found infeasible from ``state``.

    Args:
        state: the current state.
        goal: the goal [m].
        wmap: the map.
        robot: the robot.
        params: Algorithm 2's method and budgets (every check uses them).
    """
    params = params or HomotopyParams()
    budget = _Budget()
    graph = visibility_graph(wmap, 0.0, params.quad_segs)
    try:
        first = next(
            ClassEnumerator(graph, state.base, goal.xy, max_expansions=params.max_expansions),
            None,
        )
    except NoPath:
        first = None
    if first is None:
        return Advice(
            kind="none",
            message="The cable's base and the goal are not connected: no cable reaches it.",
            cable_length=state.length,
            min_required_length=None,
        )
    min_required = first.length
    if min_required < state.length:
        via = _via_point(state, goal, wmap, robot, params, budget, min_required)
        if via is not None:
            return via
    near = _nearest_reachable(state, goal, wmap, robot, params, budget, first.path, min_required)
    if near is not None:
        return near
    return Advice(
        kind="none",
        message=(
            f"No fix found within {MAX_CHECKS} planner runs; the goal needs at least "
            f"{min_required:.2f} m of the {state.length:g} m cable. Please redefine the goal."
        ),
        cable_length=state.length,
        min_required_length=min_required,
        checks=budget.used,
    )
