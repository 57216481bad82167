"""H-augmented graph search: shortest paths of every homotopy class, in order of length.

Bhattacharya, Kumar & Likhachev (2012) search a graph whose states are pairs
``(vertex, h-signature of the path so far)``. Over the reduced visibility graph of the
configuration space (:mod:`tcfpp_core.homotopy.visibility`), with the edges' words
precomputed, an A* search on these states with the admissible, consistent heuristic
``|vertex - goal|`` pops goal states in non-decreasing path length, and the first pop of
``(goal, h)`` is the shortest path of class ``h`` in the graph, which is the shortest
path of that class in the (polygonal) configuration space, since a taut path bends only
at reflex free-space vertices.

Completeness within a bound ``B``: every class whose shortest path is ``<= B`` is
yielded, because states are pruned only when ``g + |v - goal| > B`` (a lower bound on
any completion). Transitions that are not taut (the path does not wrap the obstacle
corner it turns at) are skipped: the tightened path is shorter, in the same class and
in the graph, so no class's shortest path is lost (Lozano-Pérez & Wesley 1979).

One class on any graph. :func:`h_augmented_shortest_path` runs the same search for a
single target class on a graph given as an adjacency list with precomputed edge words
(the grid of :mod:`tcfpp_core.homotopy.hgrid`, the Voronoi roadmap of the baselines), in
the manner of Kim et al. (2014): Dijkstra's algorithm with the straight-line distance to
the goal as A* heuristic, consistent with Euclidean (or longer) edge weights, so the path
returned is the shortest one Dijkstra returns, after fewer expansions. It has no bound
and no tautness test; instead, to keep the lift finite, words longer than the target
plus ``max_extra`` letters are not expanded (a shortest path of the target class seldom
winds that far from its final word), so it is bounded, not complete.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import NoPath, TooComplex
from tcfpp_core.homotopy.signature import concat_words, invert, segment_words
from tcfpp_core.homotopy.visibility import (
    DEFAULT_QUAD_SEGS,
    Edge,
    Terminal,
    VisibilityGraph,
    visibility_graph,
)
from tcfpp_core.problem import WorldMap

__all__ = [
    "DEFAULT_MAX_EXPANSIONS",
    "DEFAULT_MAX_EXTRA",
    "STATE_BYTES",
    "Adjacency",
    "ClassEnumerator",
    "ClassPath",
    "TargetSearch",
    "enumerate_classes",
    "h_augmented_shortest_path",
    "shortest_path_in_class",
]

DEFAULT_MAX_EXPANSIONS = 100_000
"""Search budget: most (vertex, signature) states expanded by one enumeration (about
20 000 expansions per second on one core, so a worst case of a few seconds)."""

DEFAULT_MAX_EXTRA = 8
"""Letters a partial word may exceed the target by in :func:`h_augmented_shortest_path`."""

STATE_BYTES = 360
"""Estimated bytes [B] held by one pushed search state beyond its word (a heap entry of
seven fields, its floats, direction and back-pointer tuples, its closed-set key); each
letter of the state's word adds 8 more. The memory budget counts pushes at this price:
CPython frees popped entries only when no child points back at them, so the count is a
close upper bound of what the search holds."""

_DEADLINE_EVERY = 256
"""Expansions between two looks at the clock (a look costs about as much as one)."""

_TAUT_TOL = 1e-9

GRAPH_HEURISTIC_MIN_VERTICES = 256
"""On graphs with more vertices than this, the A* heuristic is the shortest distance to the
goal in the visibility graph itself, whatever the class (one Dijkstra run, scipy): a lower
bound on every completion, hence admissible, and consistent, and far tighter than the
straight line in a cluttered map, where thousands of (vertex, word) states are within a
few centimetres of the optimum by the straight-line bound. On small maps the straight
line is cheaper than the Dijkstra run it would save."""

Adjacency: TypeAlias = list[list[tuple[int, float, HSignature]]]
"""``adj[u]`` lists ``(v, length [m], letters crossed going u -> v)``."""


@dataclass(frozen=True)
class ClassPath:
    """The shortest path found for one homotopy class.

    Attributes:
        h_signature: the reduced h-signature of ``path``.
        path: the path, start first, goal last [m].
        length: its length [m].
    """

    h_signature: HSignature
    path: Polyline
    length: float


_Record: TypeAlias = tuple[int, "_Record | None"]
"""A search node's back-pointer chain: ``(vertex, record of its parent or None)``."""


def _unwind(record: _Record | None) -> list[int]:
    """The vertices of the walk ending at ``record``, first to last."""
    out: list[int] = []
    while record is not None:
        out.append(record[0])
        record = record[1]
    out.reverse()
    return out


class ClassEnumerator(Iterator[ClassPath]):
    """Lazy iterator over the classes of start→goal paths, shortest first.

    Args:
        graph: the configuration space's visibility graph.
        start: first point [m].
        goal: last point [m].
        bound: longest path of interest [m].
        max_expansions: search budget.
        with_paths: build each class's path (``False``: lengths only, ``path == ()``).
        max_bytes: memory budget [B] of the search's states (:data:`STATE_BYTES` per
            pushed state plus 8 per letter of its word); ``None``: unbounded.
        deadline: ``time.monotonic()`` value past which the search stops; ``None``: none.

    Raises:
        TooComplex: from ``next()``, when the memory budget or the deadline is hit
            (``limit`` is ``"max_search_bytes"`` or ``"deadline_s"``). Unlike the
            expansion budget, which ends the enumeration (``budget_exhausted``), these
            abort the whole computation: an answer past them would come too late or not
            at all.

    Attributes:
        expansions: states expanded so far.
        budget_exhausted: the search stopped on ``max_expansions`` (classes within the
            bound may then be missing); ``False`` when it ended because every state within
            the bound was expanded.
    """

    def __init__(
        self,
        graph: VisibilityGraph,
        start: Point,
        goal: Point,
        *,
        bound: float = math.inf,
        max_expansions: int = DEFAULT_MAX_EXPANSIONS,
        with_paths: bool = True,
        max_bytes: int | None = None,
        deadline: float | None = None,
    ) -> None:
        ts = graph.terminal(start)
        if ts is None:
            raise NoPath("the start is not in the free space", "start")
        tg = graph.terminal(goal)
        if tg is None:
            raise NoPath("the goal is not in the free space", "goal")
        if ts.component != tg.component:
            raise NoPath(
                "start and goal are not connected: no collision-free path joins them", "goal"
            )
        self.graph = graph
        self.bound = float(bound)
        self.max_expansions = int(max_expansions)
        self.expansions = 0
        self.budget_exhausted = False
        self.with_paths = with_paths
        self.max_bytes = math.inf if max_bytes is None else int(max_bytes)
        self.deadline = math.inf if deadline is None else float(deadline)
        self.state_bytes = 0
        self._legs = math.dist(ts.point, ts.entry) + math.dist(tg.entry, tg.point)
        self._start = ts
        self._goal = tg
        self._tail = invert(tg.lead_word)  # word of entry_goal -> goal
        n = graph.n_vertices
        self._s, self._t = n, n + 1
        pts = (
            np.vstack((graph.vertices, [ts.entry], [tg.entry]))
            if n
            else np.array([ts.entry, tg.entry], dtype=np.float64)
        )
        self._pts = pts
        gx, gy = tg.entry
        euclid = np.hypot(pts[:, 0] - gx, pts[:, 1] - gy)
        if n > GRAPH_HEURISTIC_MIN_VERTICES and tg.nbrs:
            euclid = np.maximum(euclid, _graph_distances(graph, tg, n))
        self._h = euclid.tolist()
        self._wedge = graph.wedge
        self._extra: dict[int, list[Edge]] = {}
        self._term_adj: dict[int, list[Edge]] = {self._s: [], self._t: []}
        self._attach(ts, self._s)
        self._attach(tg, self._t)
        if graph.visible(np.array([ts.entry]), np.array([tg.entry]))[0]:
            w = segment_words(np.array([ts.entry]), np.array([tg.entry]), graph.anchors)[0]
            ln = math.dist(ts.entry, tg.entry)
            ux, uy = self._unit(ts.entry, tg.entry)
            self._term_adj[self._s].append((self._t, ln, w, ux, uy))
            self._term_adj[self._t].append((self._s, ln, invert(w), -ux, -uy))
        self._adj = graph.adjacency
        self._closed: set[tuple[int, HSignature]] = set()
        self._counter = 0
        # heap entries: (f, g, counter, node, h, incoming unit dir, parent record)
        self._heap: list[
            tuple[
                float,
                float,
                int,
                int,
                HSignature,
                tuple[float, float] | None,
                _Record | None,
            ]
        ] = []
        h0 = ts.lead_word
        heapq.heappush(self._heap, (self._h[self._s], 0.0, 0, self._s, h0, None, None))

    @staticmethod
    def _unit(a: Point, b: Point) -> tuple[float, float]:
        d = math.dist(a, b)
        if d == 0.0:
            return (0.0, 0.0)
        return ((b[0] - a[0]) / d, (b[1] - a[1]) / d)

    def _attach(self, term: Terminal, node: int) -> None:
        for v, ln, w in zip(term.nbrs, term.lengths, term.words, strict=True):
            ux, uy = self._unit(term.entry, tuple(self.graph.vertices[v]))
            self._term_adj[node].append((v, ln, w, ux, uy))
            self._extra.setdefault(v, []).append((node, ln, invert(w), -ux, -uy))

    def _edges(self, node: int) -> Sequence[Edge]:
        if node >= self.graph.n_vertices:
            return self._term_adj[node]
        extra = self._extra.get(node)
        return [*self._adj[node], *extra] if extra else self._adj[node]

    def _path(self, record: _Record) -> list[Point]:
        pts = self._pts
        return [(float(pts[v][0]), float(pts[v][1])) for v in _unwind(record)]

    def __iter__(self) -> ClassEnumerator:
        return self

    def __next__(self) -> ClassPath:
        heap = self._heap
        closed = self._closed
        hh = self._h
        bound = self.bound
        n = self.graph.n_vertices
        wedge = self._wedge
        t_node = self._t
        push, pop = heapq.heappush, heapq.heappop
        tol = _TAUT_TOL
        max_bytes = self.max_bytes
        deadline = self.deadline
        mem = self.state_bytes
        while heap:
            if self.expansions >= self.max_expansions:
                self.budget_exhausted = True
                heap.clear()
                break
            if mem > max_bytes or (
                self.expansions % _DEADLINE_EVERY == 0 and time.monotonic() > deadline
            ):
                self._over_limit(mem)
            _f, g, _, node, h, din, parent = pop(heap)
            key = (node, h)
            if key in closed:
                continue
            closed.add(key)
            self.expansions += 1
            record = (node, parent)
            check = node < n and din is not None
            ix = iy = wx = wy = c_in = 0.0
            if check:
                assert din is not None
                ix, iy = din
                wx, wy = wedge[node]
                c_in = ix * wy - iy * wx
            for v, ln, w, dx, dy in self._edges(node):
                if check:
                    turn = ix * dy - iy * dx
                    # Taut only if the corner's wedge is inside the turn, on the same side
                    # of the incoming and the outgoing segment.
                    if (turn > tol or turn < -tol) and (
                        turn * c_in < -tol or turn * (dx * wy - dy * wx) < -tol
                    ):
                        continue
                g2 = g + ln
                f2 = g2 + hh[v]
                if f2 > bound:
                    continue
                h2 = concat_words(h, w)
                if (v, h2) in closed:
                    continue
                self._counter += 1
                mem += STATE_BYTES + 8 * len(h2)
                push(heap, (f2, g2, self._counter, v, h2, (dx, dy), record))
            self.state_bytes = mem
            if node == t_node:
                length = g + self._legs
                if not self.with_paths:
                    return ClassPath(concat_words(h, self._tail), (), length)
                pts = self._path(record)
                if self._start.entry != self._start.point:
                    pts.insert(0, self._start.point)
                if self._goal.entry != self._goal.point:
                    pts.append(self._goal.point)
                return ClassPath(concat_words(h, self._tail), tuple(pts), length)
        raise StopIteration

    def _over_limit(self, mem: float) -> None:
        """Raise the :class:`TooComplex` of the limit hit (memory first), states freed."""
        self._abort()
        if mem > self.max_bytes:
            raise TooComplex(
                f"the search would hold more than {self.max_bytes} bytes of states "
                f"(after {self.expansions} expansions; limit max_search_bytes)",
                limit="max_search_bytes",
            )
        raise TooComplex(
            f"the planning deadline passed (after {self.expansions} expansions "
            "of this enumeration; limit deadline_s)",
            limit="deadline_s",
        )

    def _abort(self) -> None:
        """Free the states at once (the caller may hold the enumerator a while longer)."""
        self._heap.clear()
        self._closed.clear()


class TargetSearch(ClassEnumerator):
    """The shortest start→goal path of one class ``target``, in few expansions.

    The shortest path of a class is taut, and the letters a taut path crosses, read along
    it, are already reduced: two adjacent crossings of one ray in opposite directions
    would bound, with the ray between them, a region that no other ray enters (rays are
    parallel and the crossings are adjacent), hence one without an obstacle, and
    tightening the path across it would shorten it. So every prefix of that path carries
    a *prefix* of the target word, and the search keeps only such states: a vertex and a
    prefix length, ``O(V |target|)`` states instead of one per class. It yields at most one
    path, of the target class; iterating it again ends. ``bound`` and ``max_expansions``
    keep their meaning; nothing found (``StopIteration`` at once) means no path of that
    class within the bound, unless ``budget_exhausted``.
    """

    def __init__(
        self,
        graph: VisibilityGraph,
        start: Point,
        goal: Point,
        target: HSignature,
        *,
        bound: float = math.inf,
        max_expansions: int = DEFAULT_MAX_EXPANSIONS,
        with_paths: bool = True,
        max_bytes: int | None = None,
        deadline: float | None = None,
    ) -> None:
        super().__init__(
            graph,
            start,
            goal,
            bound=bound,
            max_expansions=max_expansions,
            with_paths=with_paths,
            max_bytes=max_bytes,
            deadline=deadline,
        )
        self.target = tuple(target)
        # the word the walk entry_start -> entry_goal must carry
        self._body = concat_words(self.target, invert(self._tail))
        self._done = False

    def __next__(self) -> ClassPath:
        if self._done:
            raise StopIteration
        self._done = True
        body = self._body
        nb = len(body)
        hh = self._h
        n = self.graph.n_vertices
        wedge = self._wedge
        t_node = self._t
        bound = self.bound
        tol = _TAUT_TOL
        push, pop = heapq.heappush, heapq.heappop
        h0 = self._start.lead_word
        if body[: len(h0)] != h0:
            raise StopIteration
        closed: set[tuple[int, int]] = set()
        heap: list[tuple[float, float, int, int, int, tuple[float, float] | None, _Record | None]]
        heap = [(hh[self._s], 0.0, 0, self._s, len(h0), None, None)]
        counter = 0
        max_bytes, deadline = self.max_bytes, self.deadline
        mem = 0
        while heap:
            if self.expansions >= self.max_expansions:
                self.budget_exhausted = True
                break
            if mem > max_bytes or (
                self.expansions % _DEADLINE_EVERY == 0 and time.monotonic() > deadline
            ):
                heap.clear()
                closed.clear()
                self._over_limit(mem)
            _f, g, _, node, k, din, parent = pop(heap)
            if (node, k) in closed:
                continue
            closed.add((node, k))
            self.expansions += 1
            record = (node, parent)
            if node == t_node and k == nb:
                length = g + self._legs
                if not self.with_paths:
                    return ClassPath(self.target, (), length)
                pts = self._path(record)
                if self._start.entry != self._start.point:
                    pts.insert(0, self._start.point)
                if self._goal.entry != self._goal.point:
                    pts.append(self._goal.point)
                return ClassPath(self.target, tuple(pts), length)
            check = node < n and din is not None
            ix = iy = wx = wy = c_in = 0.0
            if check:
                assert din is not None
                ix, iy = din
                wx, wy = wedge[node]
                c_in = ix * wy - iy * wx
            for v, ln, w, dx, dy in self._edges(node):
                k2 = k + len(w)
                if k2 > nb or (w and body[k:k2] != w):
                    continue
                if check:
                    turn = ix * dy - iy * dx
                    if (turn > tol or turn < -tol) and (
                        turn * c_in < -tol or turn * (dx * wy - dy * wx) < -tol
                    ):
                        continue
                g2 = g + ln
                f2 = g2 + hh[v]
                if f2 > bound or (v, k2) in closed:
                    continue
                counter += 1
                mem += STATE_BYTES
                push(heap, (f2, g2, counter, v, k2, (dx, dy), record))
        raise StopIteration


def _graph_distances(graph: VisibilityGraph, goal: Terminal, n: int) -> np.ndarray:
    """Shortest distance [m] from every vertex (and the two terminals) to the goal's entry
    in ``graph`` plus the goal's edges, ignoring classes; ``inf`` where unreachable. The
    start terminal's entry gets 0 (the Euclidean bound is kept for it by the caller)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    rows, cols, vals = graph.edge_arrays
    t = n + 1
    k = len(goal.nbrs)
    rows2 = np.concatenate((rows, np.full(k, t), np.asarray(goal.nbrs)))
    cols2 = np.concatenate((cols, np.asarray(goal.nbrs), np.full(k, t)))
    vals2 = np.concatenate((vals, np.asarray(goal.lengths), np.asarray(goal.lengths)))
    mat = csr_matrix((vals2, (rows2, cols2)), shape=(n + 2, n + 2))
    dist = np.asarray(dijkstra(mat, directed=False, indices=t), dtype=np.float64)
    dist[n] = 0.0
    return dist


def enumerate_classes(
    wmap: WorldMap,
    radius: float,
    start: Point,
    goal: Point,
    *,
    bound: float = math.inf,
    quad_segs: int = DEFAULT_QUAD_SEGS,
    max_expansions: int = DEFAULT_MAX_EXPANSIONS,
    max_bytes: int | None = None,
    deadline: float | None = None,
) -> ClassEnumerator:
    """Homotopy classes of start→goal paths of a disc, each with its shortest path.

    The default enumeration of Algorithm 1: complete up to ``bound`` (every class whose
    shortest path in the polygonal configuration space is ``<= bound`` is yielded),
    lazily, in non-decreasing length. Lengths exceed the exact disc's by at most
    ``(circumradius - radius) * total turning`` (see
    :mod:`tcfpp_core.homotopy.visibility`).

    Args:
        wmap: the map.
        radius: disc radius [m] (robot radius; 0 for the cable).
        start: first point [m].
        goal: last point [m].
        bound: longest path of interest [m].
        quad_segs: disc approximation (``q`` edges per quarter circle).
        max_expansions: search budget; see :attr:`ClassEnumerator.budget_exhausted`.
        max_bytes: memory budget [B]; see :class:`ClassEnumerator`.
        deadline: ``time.monotonic()`` deadline; see :class:`ClassEnumerator`.

    Raises:
        NoPath: start or goal is blocked, or they are not connected.
    """
    graph = visibility_graph(wmap, radius, quad_segs)
    return ClassEnumerator(
        graph,
        start,
        goal,
        bound=bound,
        max_expansions=max_expansions,
        max_bytes=max_bytes,
        deadline=deadline,
    )


def shortest_path_in_class(
    wmap: WorldMap,
    radius: float,
    start: Point,
    goal: Point,
    h_signature: HSignature,
    *,
    bound: float = math.inf,
    quad_segs: int = DEFAULT_QUAD_SEGS,
    max_expansions: int = DEFAULT_MAX_EXPANSIONS,
    max_bytes: int | None = None,
    deadline: float | None = None,
) -> Polyline:
    """The shortest start→goal path of a disc of ``radius`` [m] in class ``h_signature``.

    Raises:
        NoPath: no path of that class within ``bound`` and the search budget (a class
            that is not realisable, e.g. through a gap too narrow for the disc, is never
            found), or start and goal are not connected.
    """
    target = tuple(int(x) for x in h_signature)
    graph = visibility_graph(wmap, radius, quad_segs)
    it: ClassEnumerator = TargetSearch(
        graph,
        start,
        goal,
        target,
        bound=bound,
        max_expansions=max_expansions,
        max_bytes=max_bytes,
        deadline=deadline,
    )
    for cp in it:
        return cp.path
    # Not found by the targeted search: enumerate the classes (a safety net; by the
    # argument of TargetSearch it finds nothing more unless the budget ran out).
    it = ClassEnumerator(
        graph,
        start,
        goal,
        bound=bound,
        max_expansions=max_expansions,
        max_bytes=max_bytes,
        deadline=deadline,
    )
    for cp in it:
        if cp.h_signature == target:
            return cp.path
    why = "the search budget ran out" if it.budget_exhausted else f"within {bound:g} m"
    raise NoPath(f"no path of class {list(target)} found ({why})", "h_signature")


def h_augmented_shortest_path(
    coords: Sequence[Point],
    adj: Adjacency,
    source: int,
    target: int,
    signature: HSignature,
    *,
    max_extra: int = DEFAULT_MAX_EXTRA,
    max_states: int = 3_000_000,
) -> list[int]:
    """Vertices of the shortest ``source -> target`` walk whose h-signature is ``signature``.

    Args:
        coords: vertex coordinates [m] (for the heuristic).
        adj: the graph; edge weights at least the Euclidean length.
        source: first vertex.
        target: last vertex.
        signature: the reduced target word.
        max_extra: letters a partial word may exceed the target by (see the module doc).
        max_states: search budget, in expanded states.

    Raises:
        NoPath: no walk of that class exists in the (bounded) lift.
    """
    goal = coords[target]
    want = tuple(signature)
    cap = len(want) + max_extra

    def h(v: int) -> float:
        p = coords[v]
        return math.hypot(p[0] - goal[0], p[1] - goal[1])

    best: dict[tuple[int, HSignature], float] = {(source, ()): 0.0}
    # The counter breaks ties so that the heap never compares states; equal keys pop in
    # push order (first found first).
    tie = itertools.count()
    # heap entries: (f, tie, g, vertex, word, parent record)
    heap: list[tuple[float, int, float, int, HSignature, _Record | None]] = [
        (h(source), next(tie), 0.0, source, (), None)
    ]
    done: set[tuple[int, HSignature]] = set()
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, g, u, word, parent = pop(heap)
        state = (u, word)
        if state in done:
            continue
        done.add(state)
        record = (u, parent)
        if u == target and word == want:
            return _unwind(record)
        if len(done) > max_states:
            break
        for v, w, letters in adj[u]:
            nword = concat_words(word, letters)
            if len(nword) > cap:
                continue
            nstate = (v, nword)
            ng = g + w
            if ng < best.get(nstate, math.inf) - 1e-12:
                best[nstate] = ng
                push(heap, (ng + h(v), next(tie), ng, v, nword, record))
    raise NoPath(f"no path with h-signature {list(want)} on the search graph", "h_signature")
