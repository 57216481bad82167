"""Clearance of a robot path: the disc must stay clear of every obstacle and in the map."""

from __future__ import annotations

import math
from collections.abc import Sequence

import shapely
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint

from tcfpp_core._types import Point
from tcfpp_core.problem import WorldMap

__all__ = ["path_clearance"]


def path_clearance(wmap: WorldMap, path: Sequence[Point]) -> float:
    """Least distance [m] from the path to an obstacle or a wall.

    A disc of radius ``r`` following ``path`` stays clear of every obstacle and inside the
    map exactly when the result is ``>= r``. The walls count as obstacles; the distance to
    a wall is measured from the path's extreme coordinates (the map is a box).
    """
    if len(path) == 0:
        return math.inf
    xs = [p[0] for p in path]
    ys = [p[1] for p in path]
    wall = min(min(xs), min(ys), wmap.width - max(xs), wmap.height - max(ys))
    if not wmap.shapes:
        return wall
    geom = ShapelyPoint(path[0]) if len(path) == 1 else LineString(path)
    obst = float(min(shapely.distance(list(wmap.shapes), geom)))
    return min(wall, obst)
