"""The default enumeration: inflation, visibility graph, H-augmented search, completeness."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
import shapely

from tcfpp_core.exceptions import NoPath
from tcfpp_core.geometry.clearance import path_clearance
from tcfpp_core.homotopy.hsearch import enumerate_classes, shortest_path_in_class
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.homotopy.visibility import circumradius, inflate_obstacle, visibility_graph
from tcfpp_core.problem import Polygon, Rectangle, WorldMap

R = 0.5
ONE = WorldMap(10.0, 10.0, (Rectangle((4.0, 4.0), (6.0, 6.0)),))


# ---------------------------------------------------------------------------------------
# Inflation: an outer approximation of the disc's Minkowski sum
# ---------------------------------------------------------------------------------------

SHAPES = [
    Rectangle((4.0, 4.0), (6.0, 6.0)).shape,
    Polygon(((1.0, 1.0), (4.0, 1.5), (2.0, 4.0))).shape,
    Polygon(((0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (4, 3), (4, 4), (0, 4))).shape,  # C shape
]


@pytest.mark.parametrize("q", [1, 2, 4, 8])
@pytest.mark.parametrize("shape", SHAPES, ids=["rectangle", "triangle", "c-shape"])
def test_inflation_is_safe_and_tight(shape, q) -> None:
    grown = inflate_obstacle(shape, R, q)
    rc = circumradius(R, q)
    # Safe: the boundary keeps the disc clear, and the true (finely sampled) sum is inside.
    assert grown.exterior.distance(shape) >= R - 1e-12
    assert grown.buffer(1e-9).contains(shape.buffer(R, quad_segs=64))
    # Tight: no point is farther than the circumradius from the obstacle.
    verts = shapely.points(np.asarray(grown.exterior.coords))
    assert float(np.max(shapely.distance(shape, verts))) <= rc + 1e-12


def test_rectangle_sides_are_offset_by_exactly_the_radius() -> None:
    grown = inflate_obstacle(Rectangle((4.0, 4.0), (6.0, 6.0)).shape, R, 4)
    x0, y0, x1, y1 = grown.bounds
    assert (x0, y0, x1, y1) == pytest.approx((3.5, 3.5, 6.5, 6.5), abs=1e-12)


# ---------------------------------------------------------------------------------------
# One obstacle: the hand count and the exact length
# ---------------------------------------------------------------------------------------


def _exact_one_obstacle_length() -> tuple[float, float]:
    """Shortest path of a disc of radius R from (2,5) to (8,5) over the square [4,6]^2:
    tangent, arc around the corner circle, the top side, arc, tangent. Returns
    (length, total turning)."""
    d = math.hypot(2.0, 1.0)  # start -> corner (4, 6)
    tangent = math.sqrt(d * d - R * R)
    theta = math.atan2(1.0, 2.0) + math.asin(R / d)
    return 2 * tangent + 2.0 + 2 * R * theta, 2 * theta


def test_one_obstacle_has_exactly_two_classes_below_a_winding_free_bound() -> None:
    exact, turning = _exact_one_obstacle_length()
    # A winding costs at least the obstacle's perimeter at clearance R (> 8 m): 14 m
    # admits both simple routes and excludes every winding.
    found = list(enumerate_classes(ONE, R, (2.0, 5.0), (8.0, 5.0), bound=14.0))
    assert sorted(c.h_signature for c in found) == [(), (1,)]
    excess = (circumradius(R, 4) - R) * turning
    for c in found:
        assert exact - 1e-9 <= c.length <= exact + excess + 1e-9
        assert c.path[0] == (2.0, 5.0) and c.path[-1] == (8.0, 5.0)
        assert h_signature(c.path, ONE.anchors) == c.h_signature
        assert path_clearance(ONE, c.path) >= R - 1e-9


def test_classes_come_in_order_of_length_with_windings_after() -> None:
    found = list(enumerate_classes(ONE, R, (2.0, 5.0), (8.0, 5.0), bound=30.0))
    lengths = [c.length for c in found]
    assert lengths == sorted(lengths)
    assert [c.h_signature for c in found[2:4]] in ([(-1,), (1, 1)], [(1, 1), (-1,)])
    assert len({c.h_signature for c in found}) == len(found)


def test_shortest_path_in_class() -> None:
    path = shortest_path_in_class(ONE, R, (2.0, 5.0), (8.0, 5.0), (1, 1))
    assert h_signature(path, ONE.anchors) == (1, 1)
    assert min(y for _, y in path) < 4.0  # it winds below the obstacle once
    with pytest.raises(NoPath):
        shortest_path_in_class(ONE, R, (2.0, 5.0), (8.0, 5.0), (2,), bound=20.0)


def test_thin_cable_space_is_exact() -> None:
    found = list(enumerate_classes(ONE, 0.0, (2.0, 5.0), (8.0, 5.0), bound=9.0))
    assert sorted(c.h_signature for c in found) == [(), (1,)]
    for c in found:
        assert c.length == pytest.approx(2 * math.hypot(2.0, 1.0) + 2.0, abs=1e-12)


def test_not_connected_raises_no_path() -> None:
    wall = WorldMap(10.0, 10.0, (Rectangle((4.0, 0.0), (6.0, 10.0)),))
    with pytest.raises(NoPath):
        enumerate_classes(wall, R, (2.0, 5.0), (8.0, 5.0))
    gap = WorldMap(10.0, 10.0, (Rectangle((4.0, 0.0), (6.0, 9.2)),))  # 0.8 m < 2R gap
    with pytest.raises(NoPath):
        enumerate_classes(gap, R, (2.0, 5.0), (8.0, 5.0))
    assert next(iter(enumerate_classes(gap, 0.3, (2.0, 5.0), (8.0, 5.0)))).h_signature == (1,)


def test_graph_is_cached_per_map_and_radius() -> None:
    same = WorldMap(10.0, 10.0, (Rectangle((4.0, 4.0), (6.0, 6.0)),))
    assert visibility_graph(ONE, R) is visibility_graph(same, R)
    assert visibility_graph(ONE, R) is not visibility_graph(ONE, 0.4)


# ---------------------------------------------------------------------------------------
# Completeness against an independent brute force: A* over (grid cell, signature)
# ---------------------------------------------------------------------------------------

SMALL = WorldMap(
    6.0,
    5.0,
    (
        Rectangle((1.6, 1.4), (2.4, 3.2)),
        Polygon(((3.3, 0.9), (4.4, 1.2), (3.8, 2.2))),
        Rectangle((3.5, 3.0), (4.3, 3.9)),
    ),
)
RS = 0.3
START, GOAL = (0.55, 2.45), (5.45, 2.35)

# A non-convex (L-shaped) polygon next to a rectangle, start and goal on either side.
SMALL_L = WorldMap(
    6.0,
    5.0,
    (
        Polygon(((1.5, 1.0), (3.1, 1.0), (3.1, 1.8), (2.3, 1.8), (2.3, 3.6), (1.5, 3.6))),
        Rectangle((3.9, 2.3), (4.7, 3.3)),
    ),
)
START_L, GOAL_L = (0.55, 1.45), (5.45, 3.85)

CASES = [(SMALL, START, GOAL), (SMALL_L, START_L, GOAL_L)]


def _grid_classes(
    wmap: WorldMap,
    start: tuple[float, float],
    goal: tuple[float, float],
    clearance: float,
    bound: float,
    res: float = 0.1,
) -> dict[tuple, float]:
    """Shortest 8-connected grid path per class (own crossing code, own reduction)."""
    nx_, ny_ = round(wmap.width / res), round(wmap.height / res)
    cx = (np.arange(nx_) + 0.5) * res
    cy = (np.arange(ny_) + 0.5) * res
    gx, gy = np.meshgrid(cx, cy, indexing="ij")
    union = shapely.union_all(list(wmap.shapes))
    dist = shapely.distance(union, shapely.points(gx.ravel(), gy.ravel())).reshape(gx.shape)
    wall = np.minimum(np.minimum(gx, wmap.width - gx), np.minimum(gy, wmap.height - gy))
    free = (dist >= clearance) & (wall >= clearance)
    anchors = wmap.anchors

    def cell(p):
        return (round(p[0] / res - 0.5), round(p[1] / res - 0.5))

    def centre(c):
        return ((c[0] + 0.5) * res, (c[1] + 0.5) * res)

    def word(p, q):
        hits = []
        for k, (ax, ay) in enumerate(anchors, start=1):
            if (p[0] < ax) == (q[0] < ax):
                continue
            t = (ax - p[0]) / (q[0] - p[0])
            if p[1] + t * (q[1] - p[1]) >= ay:
                hits.append((t, k if p[0] < ax else -k))
        return [letter for _, letter in sorted(hits)]

    def join(h, w):
        out = list(h)
        for letter in w:
            if out and out[-1] == -letter:
                out.pop()
            else:
                out.append(letter)
        return tuple(out)

    s, g = cell(start), cell(goal)
    assert free[s] and free[g]
    heap = [(math.dist(centre(s), goal), 0.0, s, ())]
    closed: set = set()
    best: dict[tuple, float] = {}
    while heap:
        _, d, c, h = heapq.heappop(heap)
        if (c, h) in closed:
            continue
        closed.add((c, h))
        if c == g:
            best.setdefault(h, d)
        p = centre(c)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                n = (c[0] + di, c[1] + dj)
                if n == c or not (0 <= n[0] < nx_ and 0 <= n[1] < ny_) or not free[n]:
                    continue
                if di and dj and not (free[c[0] + di, c[1]] and free[c[0], c[1] + dj]):
                    continue
                q = centre(n)
                d2 = d + math.dist(p, q)
                if d2 + math.dist(q, centre(g)) > bound:
                    continue
                h2 = join(h, word(p, q))
                if (n, h2) not in closed:
                    heapq.heappush(heap, (d2 + math.dist(q, centre(g)), d2, n, h2))
    return best


@pytest.mark.parametrize(("wmap", "start", "goal"), CASES, ids=["three-obstacles", "l-shape"])
def test_complete_against_brute_force_grid_search(wmap, start, goal) -> None:
    bound = 9.0
    default = {
        c.h_signature: c.length for c in enumerate_classes(wmap, RS, start, goal, bound=bound)
    }
    assert len(default) >= 3
    # Every class the grid finds keeping the circumradius clearance is found, and no
    # longer (a path with that clearance lies in our free space).
    outer = _grid_classes(wmap, start, goal, circumradius(RS, 4) + 1e-3, bound)
    assert outer and set(outer) <= set(default)
    for h, length in outer.items():
        assert default[h] <= length + 1e-9
    # Every class we find is realised on the grid at clearance RS, within the 8-connected
    # metric's overhead (<= 8.3% on straight runs) plus discretisation slack.
    inner = _grid_classes(wmap, start, goal, RS, bound * 1.09 + 0.4)
    assert set(default) <= set(inner)
    for h, length in default.items():
        assert inner[h] <= length * 1.09 + 0.4
        assert inner[h] >= length - (circumradius(RS, 4) - RS) * 4 * math.pi - 1e-9


def test_start_in_the_conservative_margin_is_joined_safely() -> None:
    # Exactly R from the corner (6, 6), towards a vertex of the 16-gon (33.75 deg): valid
    # for the problem model, but r' - r inside the grown obstacle. The path leaves
    # through the nearest free point.
    a = math.radians(33.75)
    start = (6.0 + R * math.cos(a), 6.0 + R * math.sin(a))
    grown = inflate_obstacle(ONE.shapes[0], R, 4)
    assert grown.contains(shapely.Point(start))
    found = list(enumerate_classes(ONE, R, start, (2.0, 5.0), bound=12.0))
    assert {cp.h_signature for cp in found} == {(), (-1,)}
    for cp in found:
        assert cp.path[0] == start and cp.path[-1] == (2.0, 5.0)
        assert math.dist(cp.path[0], cp.path[1]) <= circumradius(R, 4) - R + 1e-9
        assert path_clearance(ONE, cp.path) >= R - 1e-6
