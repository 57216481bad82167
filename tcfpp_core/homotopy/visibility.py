"""Reduced visibility graph of a configuration space, with h-signature words on its edges.

The configuration space of a disc of radius ``r`` in a map is the box
``[r, W - r] x [r, H - r]`` minus every obstacle grown by ``r``. We grow each obstacle by
an *outer* polygonal approximation of the disc: a regular ``4q``-gon whose edges are
tangent to the circle of radius ``r`` (circumradius ``r / cos(pi / (4q))``), with edges
normal to the axes. The grown obstacle is the exact Minkowski sum of the obstacle with
that polygon (convex hull of vertex sums for a convex obstacle; for a non-convex one the
obstacle united with the sum of each edge). Hence:

* it contains the disc's Minkowski sum: every path of this space keeps the disc clear;
* every one of its points is within ``r / cos(pi / (4q))`` of the obstacle, so a path
  found here is at most ``(r / cos(pi / (4q)) - r) * Theta`` longer than the true shortest
  path of its class, ``Theta`` being the path's total turning [rad] (``dL/dr = Theta`` for
  a taut path); edges of axis-aligned rectangles are offset by exactly ``r``.

``r = 0`` gives the raw obstacles in the map box (the space of a thin cable).

A map with a free-space boundary (``map.boundary``, an imported occupancy grid's outer
wall) is eroded by the same polygon: the boundary minus the sum of each of its edges with
the ``4q``-gon, the exact Minkowski erosion, so a path of the eroded region keeps the disc
inside the boundary.

Shortest paths bend only at reflex vertices of the free space, and there tangentially,
so the graph keeps those vertices and the bitangent segments between them that stay in
the free space (Lozano-Pérez & Wesley 1979; the reduced visibility graph). Each edge
carries its h-signature word (:func:`~tcfpp_core.homotopy.signature.segment_words`), so
a search over (vertex, signature) states never recomputes crossings.

Graphs are cached per (map, radius, q): the operator console queries one map repeatedly.
The cache is bounded by an estimate of the graphs' bytes (:data:`GRAPH_CACHE_BYTES`), not by
their number: one map of hundreds of obstacles weighs as much as a hundred small ones.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import cache, cached_property

import cachetools
import numpy as np
import shapely
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import nearest_points

from tcfpp_core._types import FloatArray, HSignature, Point
from tcfpp_core.exceptions import TooComplex
from tcfpp_core.homotopy.signature import segment_words
from tcfpp_core.problem import WorldMap

__all__ = [
    "DEFAULT_QUAD_SEGS",
    "GRAPH_CACHE_BYTES",
    "MIN_RADIUS",
    "Edge",
    "Terminal",
    "VisibilityGraph",
    "circumradius",
    "clear_graph_cache",
    "erode_boundary",
    "graph_cache_nbytes",
    "graph_nbytes",
    "inflate_obstacle",
    "visibility_graph",
]

DEFAULT_QUAD_SEGS = 4
"""Disc approximation: ``q`` polygon edges per quarter circle (16-gon)."""

_EPS = 1e-9
"""Geometric tolerance [m]: the free space is grown by this much for visibility tests,
so segments lying along an obstacle edge or through collinear vertices count as free."""

MIN_RADIUS = 1e-6
"""Discs smaller than this [m] are treated as points (``r = 0``): growing obstacles by a
radius far below the geometric tolerance ``_EPS`` only adds near-coincident vertices
whose turns drown in rounding, and a radius of 1e-12 m must plan like one of 1e-9 m."""

GRAPH_CACHE_BYTES = 256 * 1024 * 1024
"""Most bytes [B] of graphs kept in the per-process cache (estimated: arrays, edges with
their words, free-space coordinates); the least recently used graph goes first, and a
graph larger than the whole cache is built but not kept."""


_EDGE_BYTES = 232
"""Estimated bytes [B] of one adjacency entry beyond its word (tuple, floats, int)."""

_TERMINAL_CACHE_SIZE = 256
"""Query points whose terminals a graph keeps (then it starts afresh)."""

Edge = tuple[int, float, HSignature, float, float]
"""An adjacency entry: neighbour, length [m], h-signature word, unit direction (dx, dy)."""


def circumradius(radius: float, quad_segs: int) -> float:
    """Circumradius [m] of the ``4q``-gon whose edges are tangent to a circle of ``radius``."""
    return radius / math.cos(math.pi / (4 * quad_segs)) if radius > 0 else 0.0


def _disc_polygon(radius: float, quad_segs: int) -> FloatArray:
    n = 4 * quad_segs
    rc = circumradius(radius, quad_segs)
    # Vertices at half-steps, so edge normals are at multiples of 2*pi/n: the axis-aligned
    # edges offset axis-aligned obstacle sides by exactly `radius`.
    ang = (np.arange(n) + 0.5) * (2.0 * math.pi / n)
    return np.column_stack((rc * np.cos(ang), rc * np.sin(ang)))


def inflate_obstacle(shape: BaseGeometry, radius: float, quad_segs: int) -> BaseGeometry:
    """Minkowski sum of a polygon with the outer ``4q``-gon of a disc of ``radius`` [m]."""
    if radius <= 0:
        return shape
    disc = _disc_polygon(radius, quad_segs)
    verts = np.asarray(shape.exterior.coords)[:-1]
    if shape.convex_hull.area - shape.area <= 1e-12 * max(1.0, shape.area):
        sums = (verts[:, None, :] + disc[None, :, :]).reshape(-1, 2)
        return shapely.convex_hull(shapely.multipoints(sums))
    # Non-convex: A + P = A  U  (boundary of A) + P, each edge + P being convex.
    nxt = np.roll(verts, -1, axis=0)
    pieces = [shape]
    for a, b in zip(verts, nxt, strict=True):
        pts = np.concatenate((a + disc, b + disc))
        pieces.append(shapely.convex_hull(shapely.multipoints(pts)))
    return shapely.union_all(pieces)


@dataclass(frozen=True)
class Terminal:
    """A query point joined to the graph.

    Attributes:
        point: the requested point [m].
        entry: the point of the free space the search starts from; equals ``point`` unless
            ``point`` lies in the conservative margin of the grown obstacles (then the
            nearest free point, at most ``circumradius - radius`` away).
        nbrs: indices of graph vertices visible from ``entry`` (and tangent there).
        lengths: segment lengths [m] to those vertices.
        words: h-signature words of the segments ``entry -> vertex``.
        lead_word: word of the leg ``point -> entry`` (empty when they coincide).
        component: index of the free-space component containing ``entry``.
    """

    point: Point
    entry: Point
    nbrs: tuple[int, ...]
    lengths: tuple[float, ...]
    words: tuple[HSignature, ...]
    lead_word: HSignature
    component: int


@dataclass(frozen=True, eq=False)
class VisibilityGraph:
    """The reduced visibility graph of one configuration space.

    Attributes:
        radius: disc radius [m] (0: raw obstacles).
        quad_segs: disc approximation (``q`` edges per quarter circle).
        free: the free space (shapely polygon or multipolygon), closed.
        vertices: reflex vertices of the free space, shape ``(n, 2)`` [m].
        component: free-space component of each vertex, shape ``(n,)``.
        adjacency: per vertex, ``(neighbour, length [m], word, dx, dy)`` with ``(dx, dy)``
            the unit direction of the edge.
        wedge: per vertex, a direction into the obstacle corner (the sum of the unit
            vectors along its two ring edges), for the search's tautness test.
        anchors: ray anchors used for the words.
    """

    radius: float
    quad_segs: int
    free: BaseGeometry
    vertices: FloatArray
    prev_pts: FloatArray
    next_pts: FloatArray
    component: np.ndarray
    adjacency: tuple[tuple[Edge, ...], ...]
    wedge: tuple[tuple[float, float], ...]
    anchors: tuple[Point, ...]
    _test_region: BaseGeometry
    _parts: tuple[BaseGeometry, ...]
    # The graph is cached and shared between threads (the API's thread pool). GEOS builds a
    # prepared geometry's index lazily on its first queries, and concurrent queries on one
    # prepared geometry crash the process, so every query on ``_test_region`` holds this.
    _geos_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    # Terminals are pure functions of (graph, point) and immutable: re-planning from the
    # same start, base or goal on a cached graph reuses them (bounded, cleared when full).
    _terminals: dict[Point, Terminal | None] = field(default_factory=dict, repr=False)

    @property
    def n_vertices(self) -> int:
        """Number of graph vertices."""
        return int(self.vertices.shape[0])

    @cached_property
    def edge_arrays(self) -> tuple[np.ndarray, np.ndarray, FloatArray]:
        """The directed edges as arrays ``(from, to, length [m])`` (for scipy's graphs)."""
        rows = [u for u, adj in enumerate(self.adjacency) for _ in adj]
        cols = [e[0] for adj in self.adjacency for e in adj]
        vals = [e[1] for adj in self.adjacency for e in adj]
        return (
            np.asarray(rows, dtype=np.int64),
            np.asarray(cols, dtype=np.int64),
            np.asarray(vals, dtype=np.float64),
        )

    @property
    def n_edges(self) -> int:
        """Number of undirected edges."""
        return sum(len(a) for a in self.adjacency) // 2

    def visible(self, a: FloatArray, b: FloatArray) -> np.ndarray:
        """Whether each segment ``a[i] -> b[i]`` lies in the (closed) free space."""
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        if a.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack((a, b), axis=1))
        with self._geos_lock:
            return np.asarray(shapely.covers(self._test_region, lines), dtype=bool)

    def locate(self, p: Point) -> tuple[Point, int] | None:
        """The free point nearest ``p`` (``p`` itself when free) and its component.

        Returns ``None`` when ``p`` is farther than the conservative margin from the free
        space (it is then genuinely blocked).
        """
        pt = ShapelyPoint(p)
        margin = circumradius(self.radius, self.quad_segs) - self.radius + 1e-5
        best: tuple[float, Point, int] | None = None
        for i, part in enumerate(self._parts):
            d = part.distance(pt)
            if d <= _EPS:
                return p, i
            if d <= margin and (best is None or d < best[0]):
                q = nearest_points(part, pt)[0]
                best = (d, (float(q.x), float(q.y)), i)
        if best is None:
            return None
        return best[1], best[2]

    def terminal(self, p: Point) -> Terminal | None:
        """Join ``p`` to the graph, or ``None`` if ``p`` is not in the free space (cached
        per point, up to :data:`_TERMINAL_CACHE_SIZE` points per graph)."""
        key = (float(p[0]), float(p[1]))
        try:
            return self._terminals[key]
        except KeyError:
            pass
        term = self._terminal(key)
        if len(self._terminals) >= _TERMINAL_CACHE_SIZE:
            self._terminals.clear()
        self._terminals[key] = term
        return term

    def _terminal(self, p: Point) -> Terminal | None:
        loc = self.locate(p)
        if loc is None:
            return None
        entry, comp = loc
        lead: HSignature = ()
        if entry != p:
            lead = segment_words(np.array([p]), np.array([entry]), self.anchors)[0]
        n = self.n_vertices
        if n == 0:
            return Terminal(p, entry, (), (), (), lead, comp)
        e = np.asarray(entry, dtype=np.float64)
        cand = np.flatnonzero(
            (self.component == comp)
            & _tangent_at(self.vertices, self.prev_pts, self.next_pts, np.broadcast_to(e, (n, 2)))
        )
        vis = self.visible(np.broadcast_to(e, (cand.size, 2)), self.vertices[cand])
        idx = cand[vis]
        lengths = np.hypot(*(self.vertices[idx] - e).T)
        words = segment_words(np.broadcast_to(e, (idx.size, 2)), self.vertices[idx], self.anchors)
        return Terminal(
            p,
            entry,
            tuple(int(i) for i in idx),
            tuple(float(x) for x in lengths),
            tuple(words),
            lead,
            comp,
        )


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.asarray(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])


def _tangent_at(
    u: FloatArray, prev_pts: FloatArray, next_pts: FloatArray, other: FloatArray
) -> np.ndarray:
    """Whether the line through vertex ``u`` and ``other`` leaves both ring neighbours of
    ``u`` on one side (closed): only then can a shortest path bend at ``u`` along it."""
    d = other - u
    s1 = _cross(d, prev_pts - u)
    s2 = _cross(d, next_pts - u)
    scale = np.hypot(d[..., 0], d[..., 1]) + 1.0
    tol = 1e-12 * scale
    return np.asarray((s1 >= -tol) & (s2 >= -tol) | (s1 <= tol) & (s2 <= tol))


def _reflex_vertices(
    parts: tuple[BaseGeometry, ...],
) -> tuple[FloatArray, FloatArray, FloatArray, np.ndarray]:
    verts: list[FloatArray] = []
    prevs: list[FloatArray] = []
    nexts: list[FloatArray] = []
    comps: list[np.ndarray] = []
    for ci, part in enumerate(parts):
        poly = shapely.orient_polygons(part, exterior_cw=False)
        for ring in (poly.exterior, *poly.interiors):
            c = np.asarray(ring.coords)[:-1]
            if c.shape[0] < 3:
                continue
            pv = np.roll(c, 1, axis=0)
            nx = np.roll(c, -1, axis=0)
            # Free space on the left of every oriented ring: a right turn is reflex.
            turn = _cross(c - pv, nx - c)
            keep = turn < -1e-12
            verts.append(c[keep])
            prevs.append(pv[keep])
            nexts.append(nx[keep])
            comps.append(np.full(int(keep.sum()), ci, dtype=np.int64))
    if not verts:
        empty = np.zeros((0, 2))
        return empty, empty, empty, np.zeros(0, dtype=np.int64)
    return (
        np.concatenate(verts),
        np.concatenate(prevs),
        np.concatenate(nexts),
        np.concatenate(comps),
    )


def erode_boundary(shape: BaseGeometry, radius: float, quad_segs: int) -> BaseGeometry:
    """The points of polygon ``shape`` whose ``4q``-gon of a disc of ``radius`` [m] lies in it.

    For a convex, centrally symmetric ``P``: ``x + P`` lies in the polygon iff ``x`` does
    and ``x + P`` meets no edge, i.e. ``x`` is outside every ``edge + P``.
    """
    if radius <= 0:
        return shape
    disc = _disc_polygon(radius, quad_segs)
    verts = np.asarray(shape.exterior.coords)[:-1]
    nxt = np.roll(verts, -1, axis=0)
    pts = np.concatenate((verts[:, None, :] + disc[None], nxt[:, None, :] + disc[None]), axis=1)
    hulls = shapely.convex_hull(shapely.multipoints(pts))
    return shape.difference(shapely.union_all(hulls))


def graph_nbytes(g: VisibilityGraph) -> int:
    """Estimated memory [B] held by a graph (what the cache counts it at)."""
    arrays = g.vertices.nbytes + g.prev_pts.nbytes + g.next_pts.nbytes + g.component.nbytes
    edges = sum(_EDGE_BYTES + 8 * len(e[2]) for adj in g.adjacency for e in adj)
    # free space and its grown copy for the visibility tests: 16 B a coordinate pair plus
    # GEOS overhead and the prepared index, about 4x that
    coords = 2 * 64 * int(shapely.get_num_coordinates(g.free))
    return int(arrays + edges + coords + 160 * g.n_vertices + 4096)


_graph_cache: cachetools.LRUCache[tuple[object, ...], VisibilityGraph] = cachetools.LRUCache(
    maxsize=GRAPH_CACHE_BYTES, getsizeof=graph_nbytes
)
_graph_cache_lock = threading.Lock()


def _tangent_pairs(
    verts: FloatArray, prevs: FloatArray, nexts: FloatArray, comps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every pair ``(i, j)``, ``i < j``, of vertices of one component whose segment is
    tangent at both ends (only those can carry a shortest path; the test of
    :func:`_tangent_at`), in one compiled pass: no ``n^2`` pair array is built, the output
    grows with the pairs kept (typically a few per cent)."""
    n = verts.shape[0]
    cap = max(16, 8 * n)
    out_i = np.empty(cap, dtype=np.int64)
    out_j = np.empty(cap, dtype=np.int64)
    m = 0
    for i in range(n - 1):
        ux, uy = verts[i, 0], verts[i, 1]
        pax, pay = prevs[i, 0] - ux, prevs[i, 1] - uy
        nax, nay = nexts[i, 0] - ux, nexts[i, 1] - uy
        for j in range(i + 1, n):
            if comps[j] != comps[i]:
                continue
            dx, dy = verts[j, 0] - ux, verts[j, 1] - uy
            tol = 1e-12 * (math.sqrt(dx * dx + dy * dy) + 1.0)
            s1 = dx * pay - dy * pax
            s2 = dx * nay - dy * nax
            if not ((s1 >= -tol and s2 >= -tol) or (s1 <= tol and s2 <= tol)):
                continue
            vx, vy = verts[j, 0], verts[j, 1]
            ex, ey = -dx, -dy
            qax, qay = prevs[j, 0] - vx, prevs[j, 1] - vy
            qnx, qny = nexts[j, 0] - vx, nexts[j, 1] - vy
            t1 = ex * qay - ey * qax
            t2 = ex * qny - ey * qnx
            if not ((t1 >= -tol and t2 >= -tol) or (t1 <= tol and t2 <= tol)):
                continue
            if m == cap:
                cap *= 2
                grown_i = np.empty(cap, dtype=np.int64)
                grown_j = np.empty(cap, dtype=np.int64)
                grown_i[:m] = out_i[:m]
                grown_j[:m] = out_j[:m]
                out_i, out_j = grown_i, grown_j
            out_i[m] = i
            out_j[m] = j
            m += 1
    return out_i[:m], out_j[:m]


_PROBES = (0.5, 0.25, 0.75, 0.125, 0.375, 0.625, 0.875)
"""Fractions along a candidate segment tested as points before the segment itself."""

_PAIR_BATCH = 65_536
"""Segments tested for visibility per shapely call."""

_COMPILED_PAIRS_MIN_VERTICES = 400
"""From this many vertices on, the pair scan runs compiled (numba, cached on disk); below,
numpy in blocks is as fast and spares the process numba's import."""


@cache
def _compiled_tangent_pairs() -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    from numba import njit  # only for large maps: the bundled ones never load numba here

    compiled: Callable[..., tuple[np.ndarray, np.ndarray]] = njit(cache=True)(_tangent_pairs)
    return compiled


def _numpy_tangent_pairs(
    verts: FloatArray, prevs: FloatArray, nexts: FloatArray, comps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    n = verts.shape[0]
    out_i: list[np.ndarray] = []
    out_j: list[np.ndarray] = []
    i = 0
    while i < n - 1:
        rows = max(1, min(n - 1 - i, 262_144 // n))
        a = np.arange(i, i + rows)[:, None]
        j = np.arange(n)[None, :]
        ii, jj = np.nonzero((j > a) & (comps[j] == comps[a]))
        ii = ii + i
        i += rows
        ok = _tangent_at(verts[ii], prevs[ii], nexts[ii], verts[jj]) & _tangent_at(
            verts[jj], prevs[jj], nexts[jj], verts[ii]
        )
        out_i.append(ii[ok])
        out_j.append(jj[ok])
    if not out_i:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(out_i), np.concatenate(out_j)


def _candidate_pairs(
    verts: FloatArray, prevs: FloatArray, nexts: FloatArray, comps: np.ndarray
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """The tangent pairs, in batches for the visibility test; memory ``O(n + pairs)``."""
    args = (
        np.ascontiguousarray(verts, dtype=np.float64),
        np.ascontiguousarray(prevs, dtype=np.float64),
        np.ascontiguousarray(nexts, dtype=np.float64),
        np.ascontiguousarray(comps, dtype=np.int64),
    )
    if verts.shape[0] >= _COMPILED_PAIRS_MIN_VERTICES:
        ii, jj = _compiled_tangent_pairs()(*args)
    else:
        ii, jj = _numpy_tangent_pairs(*args)
    for k in range(0, ii.size, _PAIR_BATCH):
        yield ii[k : k + _PAIR_BATCH], jj[k : k + _PAIR_BATCH]


def _check_deadline(deadline: float | None, stage: str) -> None:
    """Raise :class:`TooComplex` (limit ``deadline_s``) once ``time.monotonic()`` is past
    ``deadline`` (``None``: no deadline)."""
    if deadline is not None and time.monotonic() > deadline:
        raise TooComplex(
            f"the planning deadline passed while building the visibility graph ({stage}; "
            "limit deadline_s)",
            limit="deadline_s",
        )


def _build(
    wmap: WorldMap, radius: float, quad_segs: int, deadline: float | None = None
) -> VisibilityGraph:
    r = radius
    box: BaseGeometry = shapely.box(r, r, wmap.width - r, wmap.height - r)
    if wmap.boundary_shape is not None:
        box = box.intersection(erode_boundary(wmap.boundary_shape, r, quad_segs))
    grown = [inflate_obstacle(s, r, quad_segs) for s in wmap.shapes]
    blocked = shapely.union_all(grown) if grown else shapely.Polygon()
    free = box.difference(blocked) if not blocked.is_empty else box
    # a Polygon, a MultiPolygon or (after the boundary's intersection) a collection
    parts = tuple(
        p for p in shapely.get_parts(free) if isinstance(p, ShapelyPolygon) and p.area > 0
    )
    _check_deadline(deadline, "free space")
    verts, prevs, nexts, comps = _reflex_vertices(parts)
    test_region = free.buffer(_EPS, join_style="mitre") if parts else free
    shapely.prepare(test_region)
    n = verts.shape[0]
    adjacency: list[list[Edge]] = [[] for _ in range(n)]
    if n > 1:
        for ii, jj in _candidate_pairs(verts, prevs, nexts, comps):
            _check_deadline(deadline, "visibility tests")
            # A cheap necessary condition first: a few points along the segment lie in
            # the region (point queries on the prepared region are far cheaper than a
            # segment's cover test, and most long candidate segments fail them).
            # Each probe only looks at the survivors of the previous ones.
            for t in _PROBES:
                a, b = verts[ii], verts[jj]
                p = a + t * (b - a)
                ok = np.asarray(shapely.intersects_xy(test_region, p[:, 0], p[:, 1]), dtype=bool)
                ii, jj = ii[ok], jj[ok]
            lines = shapely.linestrings(np.stack((verts[ii], verts[jj]), axis=1))
            vis = np.asarray(shapely.covers(test_region, lines), dtype=bool)
            ii, jj = ii[vis], jj[vis]
            lengths = np.hypot(*(verts[jj] - verts[ii]).T)
            words = segment_words(verts[ii], verts[jj], wmap.anchors)
            unit = (verts[jj] - verts[ii]) / np.maximum(lengths, 1e-300)[:, None]
            for i, j, ln, w, (dx, dy) in zip(
                ii.tolist(), jj.tolist(), lengths.tolist(), words, unit.tolist(), strict=True
            ):
                adjacency[i].append((j, ln, w, dx, dy))
                adjacency[j].append((i, ln, tuple(-x for x in reversed(w)), -dx, -dy))
    da = prevs - verts
    dc = nexts - verts
    wedge_arr = (
        da / np.maximum(np.hypot(da[:, 0], da[:, 1]), 1e-300)[:, None]
        + dc / (np.maximum(np.hypot(dc[:, 0], dc[:, 1]), 1e-300)[:, None])
    )
    return VisibilityGraph(
        radius=r,
        quad_segs=quad_segs,
        free=free,
        vertices=verts,
        prev_pts=prevs,
        next_pts=nexts,
        component=comps,
        adjacency=tuple(tuple(a) for a in adjacency),
        wedge=tuple((float(x), float(y)) for x, y in wedge_arr),
        anchors=tuple(wmap.anchors),
        _test_region=test_region,
        _parts=parts,
    )


def visibility_graph(
    wmap: WorldMap,
    radius: float,
    quad_segs: int = DEFAULT_QUAD_SEGS,
    *,
    deadline: float | None = None,
) -> VisibilityGraph:
    """The (cached) reduced visibility graph of a disc of ``radius`` [m] in ``wmap``.

    Args:
        wmap: the map.
        radius: disc radius [m]; 0 for the raw obstacles (a thin cable).
        quad_segs: disc approximation, ``q`` edges per quarter circle (``q >= 1``).
        deadline: ``time.monotonic()`` value past which a build stops (checked between
            its stages and its batches of visibility tests); ``None``: none. A cached
            graph is returned whatever the deadline.

    Raises:
        TooComplex: the deadline passed during the build (``limit="deadline_s"``);
            nothing is cached then.
    """
    r = float(radius)
    key = (wmap, 0.0 if r < MIN_RADIUS else r, int(quad_segs))
    with _graph_cache_lock:
        g = _graph_cache.get(key)
    if g is not None:
        return g
    # Built outside the lock: two threads asking for one new graph may both build it
    # (same result), but a slow build never blocks the look-ups of other maps.
    g = _build(*key, deadline)  # type: ignore[arg-type]
    with _graph_cache_lock, contextlib.suppress(ValueError):  # ValueError: larger than all
        _graph_cache[key] = g
    return g


def graph_cache_nbytes() -> int:
    """Estimated bytes [B] held by the graph cache now."""
    with _graph_cache_lock:
        return int(_graph_cache.currsize)


def clear_graph_cache() -> None:
    """Drop every cached graph (for cold-start benchmarks)."""
    with _graph_cache_lock:
        _graph_cache.clear()
