"""The shortest grid path of a given homotopy class, optionally with a soft clearance cost.

One search serves the training guide (:mod:`tcfpp_core.learning.guide`) and the Homotopic
Dijkstra baseline of the paper's §6.3 (:mod:`tcfpp_core.baselines.dijkstra`; essentially
Kim et al. 2014):

1. an 8-connected grid of the inflated map: a grid vertex (cell centre) is free when its
   clearance (:mod:`tcfpp_core.geometry.clearance`) is at least ``radius + margin``;
   diagonal moves need both orthogonal neighbours free (no corner cutting);
2. edge costs: the step's length, times ``1 + preferred_weight * f**2`` averaged over its
   two ends, where ``f`` is the fraction by which a vertex's clearance falls short of
   ``radius + margin + preferred_margin`` (``preferred_margin = 0``: plain lengths). The
   path then keeps that margin where there is room and runs down the middle of narrower
   gaps (the cost rises towards either side);
3. start and goal are joined to the nearby free vertices they see with clearance
   ``radius``, and to each other when the segment keeps ``radius + margin``;
4. the H-augmented search (:func:`~tcfpp_core.homotopy.hsearch.h_augmented_shortest_path`)
   returns the cheapest walk of the class;
5. optionally, line-of-sight string pulling that keeps the class and the clearance
   removes the 8-connectivity staircase, so the result is (to within about one grid cell)
   the shortest path of the class that keeps ``radius + margin`` from the obstacles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import NoPath
from tcfpp_core.geometry.clearance import ClearanceField, clearance_field
from tcfpp_core.homotopy.hsearch import Adjacency, h_augmented_shortest_path
from tcfpp_core.homotopy.signature import (
    check_signature,
    h_signature,
    segment_word,
    segment_words,
)
from tcfpp_core.problem import WorldMap

__all__ = ["grid_path_in_class", "shorten_in_class"]

DEFAULT_MAX_STATES = 3_000_000
"""Default budget of the search, in expanded (vertex, word) states."""

_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


def _grid_edges(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Directed 8-connected edges ``(u, v)`` between free cells, flat indices ``iy*nx+ix``.

    A diagonal edge also needs both orthogonal neighbours free (no corner cutting).
    """
    ny, nx = free.shape
    idx = np.arange(nx * ny).reshape(ny, nx)
    us: list[np.ndarray] = []
    vs: list[np.ndarray] = []
    for dx, dy in _STEPS:
        ys = slice(max(0, -dy), ny - max(0, dy))
        xs = slice(max(0, -dx), nx - max(0, dx))
        yt = slice(max(0, dy), ny - max(0, -dy))
        xt = slice(max(0, dx), nx - max(0, -dx))
        ok = free[ys, xs] & free[yt, xt]
        if dx and dy:
            ok &= free[ys, xt] & free[yt, xs]
        us.append(idx[ys, xs][ok])
        vs.append(idx[yt, xt][ok])
    return np.concatenate(us), np.concatenate(vs)


def shorten_in_class(
    field: ClearanceField, points: Sequence[Point], anchors: Sequence[Point], min_clearance: float
) -> Polyline:
    """Greedy line-of-sight shortening ("string pulling") that keeps the homotopy class.

    From each kept point, the next kept point is the farthest one reachable by a straight
    segment of clearance at least ``min(min_clearance, clearance of the points it
    replaces)`` [m] whose h-signature equals that of the replaced sub-path; so the result
    is never shorter of clearance than the input where the input was already below
    ``min_clearance``, and has the same h-signature.
    """
    pts = [(float(p[0]), float(p[1])) for p in points]
    if len(pts) <= 2:
        return tuple(pts)
    clear = field.points(pts)
    out = [pts[0]]
    i = 0
    n = len(pts)
    while i < n - 1:
        j = i + 1
        k = i + 2
        while k < n:
            need = min(min_clearance, float(clear[i : k + 1].min())) - 1e-9
            if field.segment(pts[i], pts[k]) < need:
                break
            if h_signature([pts[i], pts[k]], anchors) != h_signature(pts[i : k + 1], anchors):
                break
            j = k
            k += 1
        out.append(pts[j])
        i = j
    return tuple(out)


def grid_path_in_class(
    wmap: WorldMap,
    radius: float,
    start: Point,
    goal: Point,
    h_signature: HSignature | Sequence[int],
    *,
    resolution: float = 0.1,
    margin: float = 0.0,
    preferred_margin: float = 0.0,
    preferred_weight: float = 4.0,
    shorten: bool = True,
    max_states: int = DEFAULT_MAX_STATES,
) -> Polyline:
    """The cheapest start→goal grid path of class ``h_signature`` (see the module doc).

    Args:
        wmap: the map.
        radius: robot radius [m].
        start: first point [m] (at least ``radius`` from obstacles and walls).
        goal: last point [m] (likewise).
        h_signature: the class (signed 1-based obstacle ids).
        resolution: grid spacing [m], in [0.01, 1].
        margin: clearance kept beyond ``radius`` [m] by every grid vertex.
        preferred_margin: soft clearance beyond ``radius + margin`` [m] (0: plain lengths).
        preferred_weight: weight of the soft-clearance cost [1].
        shorten: apply class-preserving string pulling, keeping
            ``radius + margin + preferred_margin`` or the grid path's own clearance.
        max_states: search budget, in expanded (vertex, word) states.

    Raises:
        InvalidOption: a malformed signature or one naming a missing obstacle.
        NoPath: no free path of that class on the grid (within the budget).
    """
    sig = check_signature(h_signature, len(wmap.obstacles))
    r = radius
    need = r + margin
    res = resolution
    field = clearance_field(wmap)
    anchors = wmap.anchors
    nx = max(1, math.floor(wmap.width / res))
    ny = max(1, math.floor(wmap.height / res))
    gx = (np.arange(nx) + 0.5) * (wmap.width / nx)
    gy = (np.arange(ny) + 0.5) * (wmap.height / ny)
    px, py = np.meshgrid(gx, gy)  # [iy, ix]
    flat = np.column_stack([px.ravel(), py.ravel()])
    clear = field.points(flat)
    free = (clear >= need).reshape(ny, nx)
    n = nx * ny
    coords: list[Point] = [(float(x), float(y)) for x, y in flat]
    adj: Adjacency = [[] for _ in range(n + 2)]
    us, vs = _grid_edges(free)
    words = segment_words(flat[us], flat[vs], anchors)
    lengths = np.hypot(*(flat[vs] - flat[us]).T)
    if preferred_margin > 0:
        short = np.clip(1.0 - (clear - need) / preferred_margin, 0.0, 1.0)
        factor = 1.0 + preferred_weight * short**2
        lengths = lengths * 0.5 * (factor[us] + factor[vs])
    for u, v, w, word in zip(us.tolist(), vs.tolist(), lengths.tolist(), words, strict=True):
        adj[u].append((v, w, word))
    s, g = n, n + 1
    coords += [start, goal]
    free_idx = np.flatnonzero(free.ravel())
    if free_idx.size == 0:
        raise NoPath("no free grid cell: the map is too tight for the robot", "map")
    for end, is_start in ((start, True), (goal, False)):
        d = np.hypot(flat[free_idx, 0] - end[0], flat[free_idx, 1] - end[1])
        order = free_idx[np.argsort(d)]
        dsorted = np.sort(d)
        linked = 0
        for v, dv in zip(order, dsorted, strict=True):
            if dv > 2.5 * res and linked:
                break
            if dv > 1.0:
                break
            v = int(v)
            # The end point itself is only guaranteed r of clearance (problem validation).
            if field.segment(end, coords[v]) < r - 1e-9:
                continue
            w = float(dv)
            if is_start:
                adj[s].append((v, w, segment_word(end, coords[v], anchors)))
            else:
                adj[v].append((g, w, segment_word(coords[v], end, anchors)))
            linked += 1
        if not linked:
            what = "start" if is_start else "goal"
            raise NoPath(f"the {what} does not connect to the free grid", what)
    if math.dist(start, goal) < 1e-12 and not sig:
        return (start, goal)
    # A direct start->goal edge, in case both ends lie within one cell of each other.
    if field.segment(start, goal) >= need:
        adj[s].append((g, math.dist(start, goal), segment_word(start, goal, anchors)))
    walk = h_augmented_shortest_path(coords, adj, s, g, sig, max_states=max_states)
    path = [coords[v] for v in walk]
    if shorten:
        return shorten_in_class(field, path, anchors, need + preferred_margin)
    return tuple(path)
