"""The paper's Algorithm 1: Yen's k-shortest paths on a configuration-space grid.

Kept as a faithful comparison mode (``method="yen"``): it is slow (one networkx
``shortest_simple_paths`` run with k=120 on a 50x50 grid takes tens of seconds) and
incomplete (neighbouring grid paths differ by one cell, so the k paths mostly share one
class; see ``docs/homotopy.md``). The default enumeration is
:func:`tcfpp_core.homotopy.hsearch.enumerate_classes`.

Steps, with the line numbers of Algorithm 1:

* the grid: cell centres every ``resolution`` metres; a cell is free when the robot disc
  at its centre is clear of every obstacle and inside the map; 8-connected, an edge
  kept when the disc sweeping it stays clear; the query points are joined to the free
  cells around them whose segment is clear (or, failing that, to the nearest free cell);
* lines 4-5: Yen's algorithm start→goal and goal→start (``k`` paths each);
* lines 10-13: signatures of the goal→start paths are inverted;
* lines 15-25: the shortest path is kept per signature; a stored path is shortened by
  line of sight, and the shortened path is stored only if its class is unchanged (the
  unshortened path is stored otherwise; see ``docs/paper-notes.md``, item 3).
"""

from __future__ import annotations

import itertools
import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import networkx as nx
import numpy as np
import shapely

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import NoPath
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.defaults import DEFAULT_GRID_RESOLUTION, DEFAULT_K
from tcfpp_core.homotopy.signature import h_signature, invert
from tcfpp_core.problem import ENDPOINT_TOLERANCE, WorldMap

__all__ = [
    "DEFAULT_GRID_RESOLUTION",
    "DEFAULT_K",
    "GridSpace",
    "enum_all_h_signatures",
    "grid_space",
    "shorten_path",
]

_S, _T = "start", "goal"


@dataclass(frozen=True, eq=False)
class GridSpace:
    """The robot's configuration-space grid.

    Attributes:
        wmap: the map.
        radius: robot radius [m].
        resolution: cell size [m].
        graph: networkx graph over free cells ``(i, j)``, edge attribute ``weight`` [m].
        centres: ``centres[(i, j)]`` is the cell's centre [m].
    """

    wmap: WorldMap
    radius: float
    resolution: float
    graph: nx.Graph
    centres: dict[tuple[int, int], Point]
    obstacles: shapely.Geometry
    # Shared between threads through the cache; queries on the prepared ``obstacles`` hold
    # this (GEOS builds a prepared geometry's index lazily and is not safe concurrently).
    _geos_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def clear(self, a: Sequence[Point], b: Sequence[Point]) -> np.ndarray:
        """Whether the robot disc sweeping each segment ``a[i] -> b[i]`` stays clear."""
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack((np.asarray(a), np.asarray(b)), axis=1))
        if self.obstacles.is_empty:
            return np.ones(len(a), dtype=bool)
        with self._geos_lock:
            d = shapely.distance(self.obstacles, lines)
        return np.asarray(d >= self.radius - ENDPOINT_TOLERANCE, dtype=bool)


@lru_cache(maxsize=16)
def _build_grid(wmap: WorldMap, radius: float, resolution: float) -> GridSpace:
    nx_, ny_ = math.floor(wmap.width / resolution), math.floor(wmap.height / resolution)
    ii, jj = np.meshgrid(np.arange(nx_), np.arange(ny_), indexing="ij")
    cx = (ii + 0.5) * resolution
    cy = (jj + 0.5) * resolution
    inside = (
        (cx >= radius) & (cx <= wmap.width - radius) & (cy >= radius) & (cy <= wmap.height - radius)
    )
    obstacles = shapely.union_all(list(wmap.shapes)) if wmap.shapes else shapely.Polygon()
    free = inside.copy()
    if not obstacles.is_empty:
        shapely.prepare(obstacles)
        pts = shapely.points(cx.ravel(), cy.ravel())
        d = shapely.distance(obstacles, pts).reshape(cx.shape)
        free &= d >= radius
    centres = {
        (int(i), int(j)): (float(cx[i, j]), float(cy[i, j]))
        for i, j in zip(*np.nonzero(free), strict=False)
    }
    g = nx.Graph()
    g.add_nodes_from(centres)
    a_list: list[Point] = []
    b_list: list[Point] = []
    pairs: list[tuple[tuple[int, int], tuple[int, int]]] = []
    for (i, j), c in centres.items():
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            nb = (i + di, j + dj)
            if nb in centres:
                pairs.append(((i, j), nb))
                a_list.append(c)
                b_list.append(centres[nb])
    space = GridSpace(wmap, radius, resolution, g, centres, obstacles)
    ok = space.clear(a_list, b_list)
    for (u, v), a, b, good in zip(pairs, a_list, b_list, ok.tolist(), strict=True):
        if good:
            g.add_edge(u, v, weight=math.dist(a, b))
    return space


def grid_space(
    wmap: WorldMap, radius: float, resolution: float = DEFAULT_GRID_RESOLUTION
) -> GridSpace:
    """The (cached) configuration-space grid of a robot of ``radius`` [m]."""
    return _build_grid(wmap, float(radius), float(resolution))


def _with_terminals(space: GridSpace, start: Point, goal: Point) -> nx.Graph:
    g = space.graph.copy()
    res = space.resolution
    for name, p in ((_S, start), (_T, goal)):
        g.add_node(name)
        near = [c for c, xy in space.centres.items() if math.dist(xy, p) <= 1.5 * res]
        ok = space.clear([p] * len(near), [space.centres[c] for c in near])
        joined = False
        for c, good in zip(near, ok.tolist(), strict=True):
            if good:
                g.add_edge(name, c, weight=math.dist(space.centres[c], p))
                joined = True
        if not joined and space.centres:
            # A point in the clearance margin (e.g. a cable base at a wall): join it to the
            # nearest free cell; that first leg is not clearance-checked.
            c = min(space.centres, key=lambda k: math.dist(space.centres[k], p))
            g.add_edge(name, c, weight=math.dist(space.centres[c], p))
    return g


def shorten_path(space: GridSpace, path: Sequence[Point]) -> Polyline:
    """Line-of-sight shortening (string pulling): from each kept point, jump to the last
    point before the first one whose straight segment is blocked for the disc."""
    pts = list(path)
    if len(pts) <= 2:
        return tuple(pts)
    out = [pts[0]]
    i = 0
    while i < len(pts) - 1:
        rest = pts[i + 1 :]
        ok = space.clear([pts[i]] * len(rest), rest)
        blocked = np.flatnonzero(~ok)
        j = i + 1 + (int(blocked[0]) - 1 if blocked.size else len(rest) - 1)
        j = max(j, i + 1)
        out.append(pts[j])
        i = j
    return tuple(out)


def enum_all_h_signatures(
    wmap: WorldMap,
    radius: float,
    start: Point,
    goal: Point,
    *,
    k: int = DEFAULT_K,
    resolution: float = DEFAULT_GRID_RESOLUTION,
) -> dict[HSignature, Polyline]:
    """Algorithm 1 (ENUMALLHSIGNATURES): one path per h-signature found by Yen's runs.

    Args:
        wmap: the map.
        radius: robot radius [m].
        start: first point [m].
        goal: last point [m].
        k: paths per Yen run (paper: 120).
        resolution: grid cell size [m].

    Returns:
        signature -> its shortest found path (start first), line-of-sight shortened when
        that keeps the class.

    Raises:
        NoPath: the grid does not connect start and goal.
    """
    space = grid_space(wmap, radius, resolution)
    g = _with_terminals(space, start, goal)
    if not nx.has_path(g, _S, _T):
        raise NoPath("start and goal are not connected on the grid", "goal")

    def to_points(nodes: list[object], first: Point, last: Point) -> Polyline:
        inner = [space.centres[n] for n in nodes[1:-1]]  # type: ignore[index]
        return (first, *inner, last)

    runs_a = [
        to_points(p, start, goal)
        for p in itertools.islice(nx.shortest_simple_paths(g, _S, _T, weight="weight"), k)
    ]
    runs_b = [
        to_points(p, goal, start)
        for p in itertools.islice(nx.shortest_simple_paths(g, _T, _S, weight="weight"), k)
    ]
    anchors = wmap.anchors
    d: dict[HSignature, Polyline] = {}
    for i, gamma in enumerate([*runs_a, *runs_b]):
        h = h_signature(gamma, anchors)
        if i >= len(runs_a):
            # Lines 11-13: a goal→start path; store it the right way round.
            h = invert(h)
            gamma = tuple(reversed(gamma))
        if h in d and not path_length(gamma) < path_length(d[h]):
            continue
        short = shorten_path(space, gamma)
        d[h] = short if h_signature(short, anchors) == h else gamma
    return d
