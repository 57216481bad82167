"""Settling a cable out of the obstacles' interiors.

The position-based cable model (paper §5.2) has no collision response: a dragged cable
cuts the corners of the obstacles it wraps. A problem's cable must not cross an obstacle's
interior (:func:`~tcfpp_core.problem.problem_from_dict` rejects it), so a simulated cable
that is to become the next leg's deployed cable is *settled* first:

1. nodes inside an obstacle move to the nearest point 1 mm outside it;
2. a segment still crossing an obstacle is rerouted along the obstacle's boundary offset by
   1 mm, the shorter way round (repeated, at most 10 rounds).

The end nodes (base and attachment point) are kept.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.ops import substring

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.problem import WorldMap

__all__ = ["SETTLE_MARGIN", "settle_cable"]

SETTLE_MARGIN = 1e-3
"""Distance [m] outside an obstacle at which a settled cable lies."""

_ROUNDS = 10


def _crossed(wmap: WorldMap, a: Point, b: Point) -> int | None:
    """Index of an obstacle whose interior the segment a–b crosses, or ``None``."""
    if a == b:
        return None
    seg = LineString([a, b])
    for k, shape in enumerate(wmap.shapes):
        if seg.intersects(shape) and seg.intersection(shape).length > 1e-9:
            return k
    return None


def _ring_walk(ring: LineString, da: float, db: float) -> list[Point]:
    """Points of the closed ``ring`` from arc position ``da`` forward to ``db``."""
    if da <= db:
        coords = list(substring(ring, da, db).coords)
    else:
        coords = list(substring(ring, da, ring.length).coords) + list(
            substring(ring, 0.0, db).coords
        )
    return [(float(x), float(y)) for x, y in coords]


def settle_cable(wmap: WorldMap, nodes: Sequence[Point]) -> Polyline:
    """The cable moved out of obstacle interiors (see the module docstring).

    Raises:
        InvalidProblem: the cable could not be settled in 10 rounds (field ``cable.nodes``).
    """
    pts = [(float(x), float(y)) for x, y in nodes]
    rings = [s.buffer(SETTLE_MARGIN, join_style="mitre").exterior for s in wmap.shapes]
    for i in range(1, len(pts) - 1):
        p = ShapelyPoint(pts[i])
        for shape, ring in zip(wmap.shapes, rings, strict=True):
            if shape.contains(p):
                q = ring.interpolate(ring.project(p))
                pts[i] = (float(q.x), float(q.y))
                p = ShapelyPoint(pts[i])
    for _ in range(_ROUNDS):
        out: list[Point] = [pts[0]]
        changed = False
        for a, b in itertools.pairwise(pts):
            k = _crossed(wmap, a, b)
            if k is not None:
                ring = rings[k]
                da, db = ring.project(ShapelyPoint(a)), ring.project(ShapelyPoint(b))
                if (db - da) % ring.length <= ring.length / 2:
                    inner = _ring_walk(ring, da, db)
                else:  # the other way round is shorter
                    inner = _ring_walk(ring, db, da)[::-1]
                out.extend(inner)
                changed = True
            out.append(b)
        pts = [p for i, p in enumerate(out) if i == 0 or p != out[i - 1]]
        if not changed:
            return tuple(pts)
    raise InvalidProblem("the cable could not be settled out of the obstacles", "cable.nodes")
