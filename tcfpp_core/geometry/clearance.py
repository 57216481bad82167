"""The clearance field of a map: how far a point, a segment or a path is from the nearest
obstacle or wall [m].

A robot disc of radius ``r`` centred at a point (or swept along a path) is free exactly
when the clearance is at least ``r``. The field is the one place that says what is not
free space: every obstacle, and the outside of the map as a frame around it. A change of
the free-space model (a boundary polygon, holes) changes :func:`clearance_field` only.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import cachetools
import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry.base import BaseGeometry

from tcfpp_core._types import FloatArray, Point

__all__ = ["FIELD_CACHE_BYTES", "ClearanceField", "MapLike", "clearance_field", "path_clearance"]


class MapLike(Protocol):
    """What the field needs of a map (``tcfpp_core.problem.WorldMap`` is one): the box
    ``[0, width] x [0, height]`` [m] and the obstacles as shapely polygons. Hashable, so
    that fields are cached per map. The geometry layer sits below the problem model and
    does not import it."""

    @property
    def width(self) -> float: ...

    @property
    def height(self) -> float: ...

    @property
    def shapes(self) -> tuple[BaseGeometry, ...]: ...

    def __hash__(self) -> int: ...


FIELD_CACHE_BYTES = 64 * 1024 * 1024
"""Most bytes [B] of clearance fields kept per process (estimated from their coordinates);
least recently used first out."""


@dataclass(frozen=True, eq=False)
class ClearanceField:
    """Obstacles and walls of one map as a single shapely geometry.

    The distance to ``geometry`` is the clearance [m]. Points outside the map but within
    ``width + height`` of it have clearance 0 (they lie in the wall frame).

    Fields are cached per map and shared between threads. The geometry is deliberately not
    prepared: shapely's ``distance`` does not use a prepared geometry (same values, same
    time), and an unprepared one holds no lazily built GEOS index for concurrent queries
    to race on.
    """

    geometry: BaseGeometry

    def points(self, points: Sequence[Point] | FloatArray) -> FloatArray:
        """Clearance [m] of each point of an ``(n, 2)`` array or a list of points."""
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return np.asarray(shapely.distance(self.geometry, shapely.points(pts)))

    def segment(self, a: Point, b: Point) -> float:
        """Least clearance [m] along the segment ``a b``."""
        if a == b:
            return float(self.geometry.distance(ShapelyPoint(a)))
        return float(self.geometry.distance(LineString([a, b])))

    def path(self, path: Sequence[Point]) -> float:
        """Least clearance [m] along a polyline (``inf`` for an empty one)."""
        if len(path) == 0:
            return math.inf
        geom = ShapelyPoint(path[0]) if len(path) == 1 else LineString(path)
        return float(self.geometry.distance(geom))


def _field_nbytes(f: ClearanceField) -> int:
    # 16 B a coordinate pair, about 4x that with GEOS's own structures
    return 64 * int(shapely.get_num_coordinates(f.geometry)) + 1024


@cachetools.cached(
    cachetools.LRUCache(maxsize=FIELD_CACHE_BYTES, getsizeof=_field_nbytes),
    lock=threading.Lock(),
)
def clearance_field(wmap: MapLike) -> ClearanceField:
    """The (cached) clearance field of ``wmap``: its obstacles united with the walls.

    The walls are the frame ``[-m, W + m] x [-m, H + m]`` minus the map box, ``m = W + H``,
    and the part of the box outside the free-space boundary (``map.boundary``) if any;
    inside the map the distance to the frame is the distance to the nearest map edge.
    """
    w, h = wmap.width, wmap.height
    m = w + h
    walls = shapely.box(-m, -m, w + m, h + m).difference(shapely.box(0.0, 0.0, w, h))
    outside = getattr(wmap, "outside", None)  # beyond the free-space boundary, if any
    extra = [outside] if outside is not None and not outside.is_empty else []
    return ClearanceField(shapely.union_all([walls, *extra, *wmap.shapes]))


def path_clearance(wmap: MapLike, path: Sequence[Point]) -> float:
    """Least distance [m] from ``path`` to an obstacle or a wall of ``wmap``.

    A disc of radius ``r`` following ``path`` stays clear of every obstacle and inside the
    map exactly when the result is ``>= r``.
    """
    return clearance_field(wmap).path(path)
