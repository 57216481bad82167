"""An occupancy grid turned into a map: free-space boundary, obstacles, frame.

The grid is classified into free and blocked cells (occupied, and unknown unless
``unknown_is_free``). The planning map is built from the *largest 4-connected free region*
(other free pockets are unreachable from it and count as wall):

* its outer contour is the free-space boundary (``map.boundary``): the outer wall may
  have any shape, and everything outside it is wall;
* each blocked blob inside it (8-connected, its own holes filled) is one obstacle with its
  own h-signature anchor. Ids are 1-based in the order of each blob's first cell, row by
  row from the origin (the lower-left cell), so the same grid always gives the same ids.

Conservative polygons. Contours are traced by marching squares
(``skimage.measure.find_contours``) at the cell boundaries, which cut a cell's corner by at
most ``0.354`` cell; they are simplified within ``simplify_tolerance`` (Douglas–Peucker,
shapely) and then the obstacles are grown, and the boundary shrunk, by the tolerance plus
that ``0.354`` cell (mitred). Every blocked cell therefore lies inside an obstacle or outside
the boundary, and a path that keeps ``d`` from the polygons keeps ``d`` from every blocked
cell. A blob that fills its bounding box exactly is a rectangle of its cells (no growth).
Blobs of fewer than ``min_obstacle_area`` square metres are dropped (treated as free) only
when that parameter is set: by default a pillar of a single cell is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from scipy import ndimage
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.problem import MAX_OBSTACLES, MAX_POLYGON_VERTICES, Frame, Polygon, Rectangle

__all__ = [
    "CORNER_CUT",
    "MAX_CELLS",
    "GridImportParams",
    "ImportedMap",
    "OccupancyGrid",
    "grid_to_map",
]

MAX_CELLS = 16_000_000
"""Largest grid accepted [cells] (e.g. 4000 x 4000); beyond it the image is rejected."""

CORNER_CUT = math.sqrt(2.0) / 4.0
"""How far [cells] marching squares cuts into a corner cell (half a cell's half-diagonal)."""

Int8Array = npt.NDArray[np.int8]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class GridImportParams:
    """How a grid becomes polygons (our choices; see the module doc).

    Attributes:
        unknown_is_free: count unknown cells (-1) as free instead of blocked (default:
            blocked, as a planner must not drive into space nobody has seen).
        occupied_threshold: a cell of occupancy ``>= occupied_threshold`` [0–100] is
            blocked, below it free (a trinary map has only 0 and 100).
        simplify_tolerance: Douglas–Peucker tolerance [m]; ``None``: one cell.
        min_obstacle_area: blobs smaller than this [m²] are dropped (default 0: none is).
        max_obstacles: most obstacles kept (the problem's limit); more is an error.
    """

    unknown_is_free: bool = False
    occupied_threshold: int = 50
    simplify_tolerance: float | None = None
    min_obstacle_area: float = 0.0
    max_obstacles: int = MAX_OBSTACLES

    def __post_init__(self) -> None:
        t = self.occupied_threshold
        if isinstance(t, bool) or not isinstance(t, int) or not 1 <= t <= 100:
            raise InvalidProblem("must be an integer in [1, 100]", "occupied_threshold")
        tol = self.simplify_tolerance
        if tol is not None and (not math.isfinite(tol) or tol < 0):
            raise InvalidProblem("must be a non-negative number [m]", "simplify_tolerance")
        a = self.min_obstacle_area
        if not math.isfinite(a) or a < 0:
            raise InvalidProblem("must be a non-negative number [m²]", "min_obstacle_area")


@dataclass(frozen=True)
class OccupancyGrid:
    """A grid as nav_msgs/OccupancyGrid carries it.

    Attributes:
        data: ``(height, width)`` int8 occupancy, row 0 at the origin (the bottom row):
            -1 unknown, 0–100 occupancy [%].
        resolution: cell size [m].
        frame: the grid's origin (lower-left corner of cell (0, 0)) in the map frame.
    """

    data: Int8Array
    resolution: float
    frame: Frame = field(default_factory=Frame)

    @property
    def width(self) -> int:
        """Cells per row."""
        return int(self.data.shape[1])

    @property
    def height(self) -> int:
        """Rows."""
        return int(self.data.shape[0])


@dataclass(frozen=True)
class ImportedMap:
    """The result of an import.

    Attributes:
        map: the ``problem.map`` JSON object (grid frame geometry plus ``frame``).
        obstacles: per obstacle: ``id``, ``anchor`` (map frame) [m], ``area`` [m²].
        source: what was read (format, resolution, cell counts).
    """

    map: dict[str, Any]
    obstacles: list[dict[str, Any]]
    source: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form written by ``tcfpp import-map`` and stored by ``POST /v1/maps``."""
        return {"map": self.map, "obstacles": self.obstacles, "source": self.source}


def _contour_polygon(mask: BoolArray, res: float, i0: int, j0: int) -> ShapelyPolygon:
    """The outer contour of a (hole-free) blob ``mask`` whose cell (0, 0) is grid cell
    ``(i0, j0)``, as a polygon in grid-frame metres."""
    from skimage.measure import find_contours  # heavy import, only when importing a grid

    padded = np.pad(mask, 1).astype(np.float64)
    contours = find_contours(padded, 0.5)
    c = max(contours, key=len)
    # padded index p is cell p - 1, whose centre is at (p - 1 + 0.5) * res
    x = (c[:, 1] - 0.5 + j0) * res
    y = (c[:, 0] - 0.5 + i0) * res
    poly = ShapelyPolygon(np.column_stack((x, y)))
    if not poly.is_valid:
        poly = max(
            (g for g in shapely.get_parts(shapely.make_valid(poly)) if g.area > 0),
            key=lambda g: g.area,
        )
    return poly


def _largest(geom: BaseGeometry) -> ShapelyPolygon | None:
    parts = [g for g in shapely.get_parts(geom) if isinstance(g, ShapelyPolygon) and g.area > 0]
    return max(parts, key=lambda g: g.area) if parts else None


def _simplified(poly: ShapelyPolygon, tol: float, grow: float) -> ShapelyPolygon | None:
    """Simplify within ``tol``, then offset by ``grow`` [m] (negative: shrink), keeping at
    most :data:`MAX_POLYGON_VERTICES` vertices (a coarser tolerance, grown as much, if
    needed)."""
    t = tol
    for _ in range(8):
        s = poly.simplify(t, preserve_topology=True)
        out = _largest(s.buffer(grow + math.copysign(t - tol, grow), join_style="mitre"))
        if out is None:
            return None
        out = ShapelyPolygon(out.exterior)
        if len(out.exterior.coords) - 1 <= MAX_POLYGON_VERTICES:
            return out
        t *= 2.0
    return out  # pragma: no cover - 8 doublings always suffice for a blob in the limit


def _blocked_mask(grid: OccupancyGrid, params: GridImportParams) -> BoolArray:
    d = grid.data
    blocked = d >= params.occupied_threshold
    if not params.unknown_is_free:
        blocked |= d < 0
    return np.asarray(blocked, dtype=bool)


def grid_to_map(
    grid: OccupancyGrid,
    params: GridImportParams | None = None,
    source: dict[str, Any] | None = None,
) -> ImportedMap:
    """Build the planning map of an occupancy grid (see the module doc).

    Raises:
        InvalidProblem: no free cell (``data``), or more obstacles than allowed.
    """
    params = params or GridImportParams()
    res = grid.resolution
    tol = res if params.simplify_tolerance is None else params.simplify_tolerance
    blocked = _blocked_mask(grid, params)
    free = ~blocked
    labels, n = ndimage.label(free)  # 4-connected: a robot never squeezes between diagonals
    if n == 0:
        raise InvalidProblem("the grid has no free cell", "data")
    sizes = np.bincount(labels.ravel())[1:]
    region = labels == (int(np.argmax(sizes)) + 1)
    filled = ndimage.binary_fill_holes(region)
    h, w = grid.height, grid.width
    width_m, height_m = w * res, h * res
    grow = tol + CORNER_CUT * res
    box = shapely.box(0.0, 0.0, width_m, height_m)
    rows = np.flatnonzero(filled.any(axis=1))
    cols = np.flatnonzero(filled.any(axis=0))
    i0, i1, j0, j1 = int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1
    boundary: list[list[float]] | None
    if filled[i0:i1, j0:j1].all():
        # a rectangle of cells: exact, and no boundary at all when it is the whole grid
        if (i0, j0, i1, j1) == (0, 0, h, w):
            boundary = None
        else:
            b = shapely.box(j0 * res, i0 * res, j1 * res, i1 * res)
            boundary = [list(p) for p in shapely.orient_polygons(b).exterior.coords[:-1]]
    else:
        outer = _contour_polygon(filled[i0:i1, j0:j1], res, i0, j0)
        shrunk = _simplified(outer, tol, -grow)
        if shrunk is None:
            raise InvalidProblem("the free space is narrower than the import tolerance", "data")
        shrunk = shapely.orient_polygons(shrunk.intersection(box).normalize())
        shrunk = _largest(shrunk) or shrunk
        boundary = [list(p) for p in ShapelyPolygon(shrunk.exterior).exterior.coords[:-1]]
    holes = filled & ~region
    blob_labels, _nb = ndimage.label(holes, structure=np.ones((3, 3), dtype=bool))
    obstacles: list[dict[str, Any]] = []
    info: list[dict[str, Any]] = []
    dropped = 0
    cell_area = res * res
    for k, sl in enumerate(ndimage.find_objects(blob_labels), start=1):
        if sl is None:  # pragma: no cover - labels are consecutive
            continue
        sub = ndimage.binary_fill_holes(blob_labels[sl] == k)
        area = float(sub.sum()) * cell_area
        if area < params.min_obstacle_area:
            dropped += 1
            continue
        bi0, bj0 = sl[0].start, sl[1].start
        bi1, bj1 = sl[0].stop, sl[1].stop
        if sub.all():
            ob: dict[str, Any] = {
                "type": "rectangle",
                "min": [bj0 * res, bi0 * res],
                "max": [bj1 * res, bi1 * res],
            }
        else:
            poly = _simplified(_contour_polygon(sub, res, bi0, bj0), tol, grow)
            if poly is None:  # pragma: no cover - growing never empties a blob
                continue
            clipped = _largest(poly.intersection(box))
            if clipped is None:  # pragma: no cover
                continue
            shape = shapely.orient_polygons(ShapelyPolygon(clipped.exterior).normalize())
            ob = {"type": "polygon", "vertices": [list(p) for p in shape.exterior.coords[:-1]]}
        obstacles.append(ob)
        info.append({"id": len(obstacles), "area": area})
    if len(obstacles) > params.max_obstacles:
        raise InvalidProblem(
            f"the grid has {len(obstacles)} obstacles, more than the {params.max_obstacles} "
            "accepted; set min_obstacle_area to drop small blobs",
            "data",
        )
    for ob, row in zip(obstacles, info, strict=True):  # the anchor convention, in one place
        core = (
            Rectangle(tuple(ob["min"]), tuple(ob["max"]))  # type: ignore[arg-type]
            if ob["type"] == "rectangle"
            else Polygon(tuple(map(tuple, ob["vertices"])))  # type: ignore[arg-type]
        )
        row["anchor"] = list(grid.frame.to_map(core.anchor))
    out_map: dict[str, Any] = {"width": width_m, "height": height_m, "obstacles": obstacles}
    if boundary is not None:
        out_map["boundary"] = boundary
    out_map["frame"] = grid.frame.to_dict()
    src = dict(source or {})
    src.update(
        {
            "resolution": res,
            "cells": [w, h],
            "blocked_cells": int(blocked.sum()),
            "unknown_cells": int((grid.data < 0).sum()),
            "free_region_cells": int(region.sum()),
            "dropped_obstacles": dropped,
            "simplify_tolerance": tol,
            "unknown_is_free": params.unknown_is_free,
        }
    )
    return ImportedMap(out_map, info, src)
