"""Contact tests (paper §5.3): cable–obstacle (Eq. 8), cable–robot (Eq. 9), robot–obstacle.

Obstacles are closed sets: a cable segment touching a corner or lying along an edge is in
contact (Eq. 8 with ``α_min = α_max``). The robot is an open disc for collisions: it may
touch an obstacle (distance exactly r, as the problem validation allows at the start) but
not overlap it.

* Rectangles: Liang–Barsky clipping (Liang & Barsky 1984), Eq. 8:
  contact iff ``0 ≤ α_min ≤ α_max ≤ 1``.
* Polygons: the equivalent exact test: the closed segment meets the closed polygon iff an
  end point lies inside it or the segment meets one of its edges (orientation tests).
* Cable–robot, Eq. 9: ``|x_rbt − x_i| ≤ r`` for some ``i = 0 … N-2``; node N-1 (the
  attachment point) is excluded.

The kernels are numba ``@njit(cache=True)`` functions on plain arrays; :class:`ObstacleArrays`
packs a :class:`~tcfpp_core.problem.WorldMap` into those arrays once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numba import njit

from tcfpp_core._types import FloatArray
from tcfpp_core.geometry.distance import closest_on_segment
from tcfpp_core.problem import Rectangle, WorldMap

__all__ = [
    "COLLISION_TOLERANCE",
    "ObstacleArrays",
    "cable_obstacle_contact",
    "cable_obstacle_hits",
    "cable_robot_contact",
    "liang_barsky",
    "point_in_polygon",
    "robot_collision",
    "segment_polygon",
    "segments_intersect",
]

COLLISION_TOLERANCE = 1e-9
"""The robot collides when it overlaps an obstacle by more than this [m]."""

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class ObstacleArrays:
    """A map's obstacles as arrays for the kernels.

    Attributes:
        rects: ``(R, 4)`` rectangles ``[xmin, ymin, xmax, ymax]`` [m].
        rect_ids: ``(R,)`` 1-based obstacle id of each rectangle.
        poly_verts: ``(M, 2)`` vertices of all polygons, concatenated [m].
        poly_offsets: ``(P + 1,)``: polygon ``k`` is ``poly_verts[off[k]:off[k+1]]``.
        poly_ids: ``(P,)`` 1-based obstacle id of each polygon; the pieces of the wall
            beyond ``map.boundary`` follow with ids ``n + 1, ...``.
        width, height: the map [m]; its edges are walls.
    """

    rects: FloatArray
    rect_ids: IntArray
    poly_verts: FloatArray
    poly_offsets: IntArray
    poly_ids: IntArray
    width: float
    height: float

    @classmethod
    def from_map(cls, wmap: WorldMap) -> ObstacleArrays:
        """Pack ``wmap``'s obstacles."""
        rects: list[list[float]] = []
        rect_ids: list[int] = []
        verts: list[tuple[float, float]] = []
        offsets = [0]
        poly_ids: list[int] = []
        for k, ob in enumerate(wmap.obstacles, start=1):
            if isinstance(ob, Rectangle):
                rects.append([ob.min[0], ob.min[1], ob.max[0], ob.max[1]])
                rect_ids.append(k)
            else:
                verts.extend(ob.vertices)
                offsets.append(len(verts))
                poly_ids.append(k)
        # The wall beyond the free-space boundary, as simple polygons with ids after the
        # obstacles' (they carry no h-signature letter; contacts with them are contacts).
        for k, piece in enumerate(wmap.wall_pieces, start=len(wmap.obstacles) + 1):
            verts.extend((float(x), float(y)) for x, y in piece.exterior.coords[:-1])
            offsets.append(len(verts))
            poly_ids.append(k)
        return cls(
            rects=np.asarray(rects, dtype=np.float64).reshape(-1, 4),
            rect_ids=np.asarray(rect_ids, dtype=np.int64),
            poly_verts=np.asarray(verts, dtype=np.float64).reshape(-1, 2),
            poly_offsets=np.asarray(offsets, dtype=np.int64),
            poly_ids=np.asarray(poly_ids, dtype=np.int64),
            width=float(wmap.width),
            height=float(wmap.height),
        )


@njit(cache=True)
def liang_barsky(
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    xmin: float,
    ymin: float,
    xmax: float,
    ymax: float,
) -> bool:
    """Eq. 8: whether the segment ``x(α) = x0 + α (x1 − x0)`` meets the closed rectangle.

    The four clipping parameters give ``α_min`` (largest entering) and ``α_max`` (smallest
    leaving), starting from ``[0, 1]``; contact iff ``0 ≤ α_min ≤ α_max ≤ 1``. A segment
    parallel to an edge and outside its slab is rejected at once.
    """
    dx = x1 - x0
    dy = y1 - y0
    a_min = 0.0
    a_max = 1.0
    for k in range(4):
        if k == 0:
            p, q = -dx, x0 - xmin
        elif k == 1:
            p, q = dx, xmax - x0
        elif k == 2:
            p, q = -dy, y0 - ymin
        else:
            p, q = dy, ymax - y0
        if p == 0.0:
            if q < 0.0:
                return False
        else:
            r = q / p
            if p < 0.0:
                if r > a_min:
                    a_min = r
            elif r < a_max:
                a_max = r
    return 0.0 <= a_min <= a_max <= 1.0


@njit(cache=True)
def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True)
def _on_segment(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> bool:
    # c is collinear with a-b; is it within the bounding box of a-b?
    return min(ax, bx) <= cx <= max(ax, bx) and min(ay, by) <= cy <= max(ay, by)


@njit(cache=True)
def segments_intersect(
    ax: float,
    ay: float,
    bx: float,
    by: float,
    cx: float,
    cy: float,
    dx: float,
    dy: float,
) -> bool:
    """Whether the closed segments a–b and c–d share a point (touching included)."""
    o1 = _orient(ax, ay, bx, by, cx, cy)
    o2 = _orient(ax, ay, bx, by, dx, dy)
    o3 = _orient(cx, cy, dx, dy, ax, ay)
    o4 = _orient(cx, cy, dx, dy, bx, by)
    if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
        (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)
    ):
        return True
    if o1 == 0.0 and _on_segment(ax, ay, bx, by, cx, cy):
        return True
    if o2 == 0.0 and _on_segment(ax, ay, bx, by, dx, dy):
        return True
    if o3 == 0.0 and _on_segment(cx, cy, dx, dy, ax, ay):
        return True
    return o4 == 0.0 and _on_segment(cx, cy, dx, dy, bx, by)


@njit(cache=True)
def point_in_polygon(px: float, py: float, verts: FloatArray, s: int, e: int) -> bool:
    """Even–odd test: whether ``(px, py)`` is inside the polygon ``verts[s:e]``."""
    inside = False
    j = e - 1
    for i in range(s, e):
        xi, yi = verts[i, 0], verts[i, 1]
        xj, yj = verts[j, 0], verts[j, 1]
        if (yi > py) != (yj > py):
            xc = xj + (py - yj) * (xi - xj) / (yi - yj)
            if px < xc:
                inside = not inside
        j = i
    return inside


@njit(cache=True)
def segment_polygon(
    x0: float, y0: float, x1: float, y1: float, verts: FloatArray, s: int, e: int
) -> bool:
    """Whether the closed segment meets the closed polygon ``verts[s:e]`` (exact test)."""
    if point_in_polygon(x0, y0, verts, s, e):
        return True
    j = e - 1
    for i in range(s, e):
        if segments_intersect(x0, y0, x1, y1, verts[j, 0], verts[j, 1], verts[i, 0], verts[i, 1]):
            return True
        j = i
    return False


@njit(cache=True)
def _segment_hits_any(
    x0: float,
    y0: float,
    x1: float,
    y1: float,
    rects: FloatArray,
    poly_verts: FloatArray,
    poly_offsets: IntArray,
) -> bool:
    sxmin, sxmax = min(x0, x1), max(x0, x1)
    symin, symax = min(y0, y1), max(y0, y1)
    for k in range(rects.shape[0]):
        # Bounding-box rejection first: most segments are far from most obstacles.
        if (
            sxmax < rects[k, 0]
            or sxmin > rects[k, 2]
            or symax < rects[k, 1]
            or (symin > rects[k, 3])
        ):
            continue
        if liang_barsky(x0, y0, x1, y1, rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3]):
            return True
    for k in range(poly_offsets.shape[0] - 1):
        if segment_polygon(x0, y0, x1, y1, poly_verts, poly_offsets[k], poly_offsets[k + 1]):
            return True
    return False


@njit(cache=True)
def cable_obstacle_contact(
    nodes: FloatArray,
    n: int,
    rects: FloatArray,
    poly_verts: FloatArray,
    poly_offsets: IntArray,
) -> bool:
    """Whether any cable segment ``nodes[i]–nodes[i+1]`` meets any obstacle (Eq. 8)."""
    for i in range(n - 1):
        if _segment_hits_any(
            nodes[i, 0],
            nodes[i, 1],
            nodes[i + 1, 0],
            nodes[i + 1, 1],
            rects,
            poly_verts,
            poly_offsets,
        ):
            return True
    return False


@njit(cache=True)
def cable_obstacle_hits(
    nodes: FloatArray,
    n: int,
    rects: FloatArray,
    poly_verts: FloatArray,
    poly_offsets: IntArray,
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Per rectangle and per polygon: whether some cable segment meets it (Eq. 8)."""
    rh = np.zeros(rects.shape[0], dtype=np.bool_)
    ph = np.zeros(poly_offsets.shape[0] - 1, dtype=np.bool_)
    for i in range(n - 1):
        x0, y0, x1, y1 = nodes[i, 0], nodes[i, 1], nodes[i + 1, 0], nodes[i + 1, 1]
        for k in range(rects.shape[0]):
            if not rh[k] and liang_barsky(
                x0, y0, x1, y1, rects[k, 0], rects[k, 1], rects[k, 2], rects[k, 3]
            ):
                rh[k] = True
        for k in range(ph.shape[0]):
            if not ph[k] and segment_polygon(
                x0, y0, x1, y1, poly_verts, poly_offsets[k], poly_offsets[k + 1]
            ):
                ph[k] = True
    return rh, ph


@njit(cache=True)
def cable_robot_contact(
    nodes: FloatArray, n: int, x: float, y: float, r: float, excluded: int = 1
) -> bool:
    """Eq. 9: whether a node ``i = 0 … N-1-excluded`` lies within ``r`` of the robot centre.

    ``excluded`` nodes at the robot end are skipped; the paper's Eq. 9 skips one, node
    ``N-1`` (the attachment point).
    """
    r2 = r * r
    for i in range(n - excluded):  # node N-1 is the attachment point, excluded
        dx = nodes[i, 0] - x
        dy = nodes[i, 1] - y
        if dx * dx + dy * dy <= r2:
            return True
    return False


@njit(cache=True)
def robot_collision(
    x: float,
    y: float,
    r: float,
    rects: FloatArray,
    poly_verts: FloatArray,
    poly_offsets: IntArray,
    width: float,
    height: float,
) -> tuple[bool, bool]:
    """``(hits_obstacle, out_of_map)`` for the robot disc of radius ``r`` at ``(x, y)``.

    The disc overlaps an obstacle when its centre is closer than ``r − tol`` to it
    (or inside it); it leaves the map when it crosses an edge by more than ``tol``.
    """
    tol = COLLISION_TOLERANCE
    out = x < r - tol or y < r - tol or x > width - r + tol or y > height - r + tol
    lim = (r - tol) * (r - tol)
    for k in range(rects.shape[0]):
        cx = min(max(x, rects[k, 0]), rects[k, 2])
        cy = min(max(y, rects[k, 1]), rects[k, 3])
        dx = cx - x
        dy = cy - y
        if dx * dx + dy * dy < lim:
            return True, out
    for k in range(poly_offsets.shape[0] - 1):
        s, e = poly_offsets[k], poly_offsets[k + 1]
        if point_in_polygon(x, y, poly_verts, s, e):
            return True, out
        j = e - 1
        for i in range(s, e):
            _, d2 = closest_on_segment(
                x, y, poly_verts[j, 0], poly_verts[j, 1], poly_verts[i, 0], poly_verts[i, 1]
            )
            if d2 < lim:
                return True, out
            j = i
    return False, out
