"""Shortest path of a given homotopy class on a geometric graph (H-augmented search).

The search runs on the graph's lift to the universal cover in the manner of Bhattacharya
et al. (2012) and Kim et al. (2014): a state is ``(vertex, reduced h-signature of the path so
far)``, an edge appends the letters of the rays it crosses (``tcfpp_core.homotopy``), and
the goal state is ``(goal vertex, target signature)``. It is Dijkstra's algorithm with the
straight-line distance to the goal as an A* heuristic: with Euclidean edge weights the
heuristic is consistent, so the path returned is the same shortest path Dijkstra returns,
found after fewer expansions.

To keep the lift finite, words longer than ``len(target) + max_extra`` letters are not
expanded; a shortest path of the target class seldom winds that far from its final word.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence

from tcfpp_core._types import HSignature, Point
from tcfpp_core.exceptions import NoPath

__all__ = ["Adjacency", "h_augmented_shortest_path"]

Adjacency = list[list[tuple[int, float, HSignature]]]
"""``adj[u]`` lists ``(v, length [m], letters crossed going u -> v)``."""

DEFAULT_MAX_EXTRA = 8
"""Letters a partial word may exceed the target by."""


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

    Raises:
        NoPath: no walk of that class exists in the (bounded) lift.
    """
    from tcfpp_core.homotopy.signature import concat

    goal = coords[target]
    want = tuple(signature)
    cap = len(want) + max_extra

    def h(v: int) -> float:
        p = coords[v]
        return math.hypot(p[0] - goal[0], p[1] - goal[1])

    start = (source, ())
    best: dict[tuple[int, HSignature], float] = {start: 0.0}
    parent: dict[tuple[int, HSignature], tuple[int, HSignature] | None] = {start: None}
    # The counter breaks ties so that the heap never compares states.
    tie = itertools.count()
    heap: list[tuple[float, int, float, tuple[int, HSignature]]] = [(h(source), 0, 0.0, start)]
    done: set[tuple[int, HSignature]] = set()
    while heap:
        _, _, g, state = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        u, word = state
        if u == target and word == want:
            out = []
            cur: tuple[int, HSignature] | None = state
            while cur is not None:
                out.append(cur[0])
                cur = parent[cur]
            return out[::-1]
        if len(done) > max_states:
            break
        for v, w, letters in adj[u]:
            nword = concat(word, letters) if letters else word
            if len(nword) > cap:
                continue
            nstate = (v, nword)
            ng = g + w
            if ng < best.get(nstate, math.inf) - 1e-12:
                best[nstate] = ng
                parent[nstate] = state
                heapq.heappush(heap, (ng + h(v), next(tie), ng, nstate))
    raise NoPath(f"no path with h-signature {list(want)} on the search graph", "h_signature")
