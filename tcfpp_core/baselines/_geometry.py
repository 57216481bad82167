"""Geometry shared by the baselines: the clearance field and class-preserving shortening."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from shapely.geometry import LineString

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.problem import Problem

__all__ = [
    "clearance_field",
    "clearances",
    "segment_clearance",
    "segment_letters",
    "shorten_in_class",
]


def clearance_field(problem: Problem) -> Any:
    """Obstacles and the walls as one shapely geometry.

    The distance of a point to it is the point's clearance [m]: a robot disc of radius r
    centred there is free iff the clearance is at least r.
    """
    w, h = problem.map.width, problem.map.height
    walls = shapely.box(-1.0, -1.0, w + 1.0, h + 1.0).difference(shapely.box(0.0, 0.0, w, h))
    field = shapely.union_all([walls, *problem.map.shapes])
    shapely.prepare(field)
    return field


def clearances(field: Any, points: Sequence[Point]) -> np.ndarray:
    """Clearance [m] of each point."""
    return np.asarray(shapely.distance(field, shapely.points(np.asarray(points, float))))


def segment_clearance(field: Any, a: Point, b: Point) -> float:
    """Smallest clearance [m] along the segment ``a b``."""
    if a == b:
        return float(field.distance(shapely.Point(a)))
    return float(field.distance(LineString([a, b])))


def segment_letters(p: Point, q: Point, anchors: Sequence[Point]) -> HSignature:
    """The letters of the rays crossed by the segment ``p q`` (``segment_words``)."""
    from tcfpp_core.homotopy.signature import segment_words

    return segment_words(np.asarray([p]), np.asarray([q]), anchors)[0]


def shorten_in_class(
    field: Any, points: Sequence[Point], anchors: Sequence[Point], min_clearance: float
) -> Polyline:
    """Greedy line-of-sight shortening ("string pulling") that keeps the homotopy class.

    From each kept point, the next kept point is the farthest one reachable by a straight
    segment of clearance at least ``min(min_clearance, clearance of the points it
    replaces)`` whose h-signature equals that of the replaced sub-path; so the result is
    never shorter of clearance than the input where the input was already below
    ``min_clearance``, and has the same h-signature.
    """
    from tcfpp_core.homotopy.signature import h_signature

    pts = [(float(p[0]), float(p[1])) for p in points]
    if len(pts) <= 2:
        return tuple(pts)
    clear = clearances(field, pts)
    out = [pts[0]]
    i = 0
    n = len(pts)
    while i < n - 1:
        j = i + 1
        k = i + 2
        while k < n:
            need = min(min_clearance, float(clear[i : k + 1].min())) - 1e-9
            if segment_clearance(field, pts[i], pts[k]) < need:
                break
            if h_signature([pts[i], pts[k]], anchors) != h_signature(pts[i : k + 1], anchors):
                break
            j = k
            k += 1
        out.append(pts[j])
        i = j
    return tuple(out)
