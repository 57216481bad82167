"""Homotopic Dijkstra baseline (paper §6.3; essentially Kim et al. 2014).

The shortest path of a given h-signature on an 8-connected grid of the inflated map: a
grid vertex is free when the robot disc (grown by ``margin``, 0 by default) clears every
obstacle and wall; diagonal moves need both orthogonal neighbours free (no corner cutting).
The search runs on the H-augmented graph (``_hsearch``). The grid path is then shortened by
line-of-sight string pulling that keeps the class and the inflated clearance, which
removes the 8-connectivity staircase, so the result is (to within about one grid cell)
the shortest path of the class that keeps ``radius + margin`` from the obstacles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.baselines._geometry import (
    clearance_field,
    clearances,
    segment_clearance,
    segment_letters,
    shorten_in_class,
)
from tcfpp_core.baselines._hsearch import Adjacency, h_augmented_shortest_path
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.homotopy.signature import segment_words
from tcfpp_core.problem import Problem

__all__ = ["DijkstraParams", "check_signature", "homotopic_dijkstra"]

_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


@dataclass(frozen=True)
class DijkstraParams:
    """Parameters of the Homotopic Dijkstra baseline (not in the paper; our choices)."""

    resolution: float = 0.1
    """Grid spacing [m]; half the 0.2 m state grid of §6.1."""

    margin: float = 0.0
    """Clearance kept beyond the robot radius [m]. 0: the map is inflated by the robot
    radius only, as in the paper's shortest-path baseline; pure pursuit then grazes the
    obstacles at corners (counted as robot–obstacle steps by the simulator)."""

    shorten: bool = True
    """Apply class-preserving line-of-sight shortening to the grid path."""

    preferred_margin: float = 0.0
    """Soft clearance [m] beyond ``radius + margin``: a grid step whose clearance falls short
    of it by a fraction ``f`` costs ``1 + preferred_weight * f**2`` times its length, so the
    path keeps this margin where there is room and runs down the middle of narrower gaps
    (the cost rises towards either side). 0: the plain shortest path. Shortening then
    keeps ``radius + margin + preferred_margin`` or the grid path's own clearance."""

    preferred_weight: float = 4.0
    """Weight of the soft-clearance cost [1] (``preferred_margin > 0`` only)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and 0.01 <= self.resolution <= 1.0):
            raise InvalidOption("must be in [0.01, 1] m", "dijkstra.resolution")
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= 1.0):
            raise InvalidOption("must be in [0, 1] m", "dijkstra.margin")
        if not (math.isfinite(self.preferred_margin) and 0.0 <= self.preferred_margin <= 2.0):
            raise InvalidOption("must be in [0, 2] m", "dijkstra.preferred_margin")
        if not (math.isfinite(self.preferred_weight) and 0.0 <= self.preferred_weight <= 1e3):
            raise InvalidOption("must be in [0, 1000]", "dijkstra.preferred_weight")


def _check_signature(h_signature: object) -> HSignature:
    if isinstance(h_signature, str | bytes) or not hasattr(h_signature, "__iter__"):
        raise InvalidOption("must be a list of signed obstacle ids", "h_signature")
    out = []
    for i, v in enumerate(h_signature):  # type: ignore[attr-defined]
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v == 0:
            raise InvalidOption("must be a non-zero integer", f"h_signature[{i}]")
        out.append(int(v))
    return tuple(out)


def check_signature(problem: Problem, h_signature: object) -> HSignature:
    """Validate a signature against the problem's obstacles (``InvalidOption`` otherwise)."""
    sig = _check_signature(h_signature)
    n = len(problem.map.obstacles)
    for i, v in enumerate(sig):
        if abs(v) > n:
            raise InvalidOption(
                f"obstacle {abs(v)} does not exist (the map has {n})", f"h_signature[{i}]"
            )
    return sig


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


def homotopic_dijkstra(
    problem: Problem,
    h_signature: HSignature | list[int],
    params: DijkstraParams = DijkstraParams(),
) -> Polyline:
    """The shortest start→goal path with h-signature ``h_signature`` (see module doc).

    Raises:
        InvalidOption: a malformed signature or one naming a missing obstacle.
        NoPath: no free path of that class on the grid.
    """
    sig = check_signature(problem, h_signature)
    r = problem.robot.radius
    need = r + params.margin
    res = params.resolution
    field = clearance_field(problem)
    anchors = problem.map.anchors
    nx = max(1, math.floor(problem.map.width / res))
    ny = max(1, math.floor(problem.map.height / res))
    gx = (np.arange(nx) + 0.5) * (problem.map.width / nx)
    gy = (np.arange(ny) + 0.5) * (problem.map.height / ny)
    px, py = np.meshgrid(gx, gy)  # [iy, ix]
    flat = np.column_stack([px.ravel(), py.ravel()])
    clear = clearances(field, [tuple(p) for p in flat])
    free = (clear >= need).reshape(ny, nx)
    n = nx * ny
    coords: list[Point] = [(float(x), float(y)) for x, y in flat]
    adj: Adjacency = [[] for _ in range(n + 2)]
    us, vs = _grid_edges(free)
    words = segment_words(flat[us], flat[vs], anchors)
    lengths = np.hypot(*(flat[vs] - flat[us]).T)
    if params.preferred_margin > 0:
        short = np.clip(1.0 - (clear - need) / params.preferred_margin, 0.0, 1.0)
        factor = 1.0 + params.preferred_weight * short**2
        lengths = lengths * 0.5 * (factor[us] + factor[vs])
    for u, v, w, word in zip(us.tolist(), vs.tolist(), lengths.tolist(), words, strict=True):
        adj[u].append((v, w, word))
    s, g = n, n + 1
    start, goal = problem.start.xy, problem.goal.xy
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
            if segment_clearance(field, end, coords[v]) < r - 1e-9:
                continue
            w = float(dv)
            if is_start:
                adj[s].append((v, w, segment_letters(end, coords[v], anchors)))
            else:
                adj[v].append((g, w, segment_letters(coords[v], end, anchors)))
            linked += 1
        if not linked:
            what = "start" if is_start else "goal"
            raise NoPath(f"the {what} does not connect to the free grid", what)
    if math.dist(start, goal) < 1e-12 and not sig:
        return (start, goal)
    # A direct start->goal edge, in case both ends lie within one cell of each other.
    if segment_clearance(field, start, goal) >= need:
        adj[s].append((g, math.dist(start, goal), segment_letters(start, goal, anchors)))
    walk = h_augmented_shortest_path(coords, adj, s, g, sig)
    path = [coords[v] for v in walk]
    if params.shorten:
        return shorten_in_class(field, path, anchors, need + params.preferred_margin)
    return tuple(path)
