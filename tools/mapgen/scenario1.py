"""Generator of the bundled Scenario 1 maps (``tcfpp_core/maps/data/*.json``).

Run ``python -m tools.mapgen.scenario1`` from the repository root to rewrite the JSON
files; the output is deterministic (hand-placed shapes, and seeded
``numpy.random.default_rng`` for the jittered and scattered Dots maps), so the committed
files can be checked with ``python -m tools.mapgen.scenario1 --check``.

Three families after the paper's §6.2 (inspired by Bhardwaj et al. 2017), five maps each,
all ``15 m x 15 m`` with the paper's robot radius 0.5 m. The layouts are drawn in a frame
of 10 x 10 layout units and scaled by :data:`_SCALE` (1.5 m per unit) on output, robot
radius excepted, so that each gap leaves the 1 m robot room to spare at the paper's 0.2 m /
10° state grid (see ``docs/maps.md``). Numbers in the layout code below are layout units;
the sizes in this list and in the map descriptions are those of the output, in metres:

* ``dots-*``: cluttered small square obstacles (0.75-1.35 m) in lattices, offset lattices,
  jittered lattices and scattered layouts; many homotopy classes;
* ``two-bars-*``: two rooms joined by one narrow passage (1.95-2.4 m wide) formed by two
  wall bars 0.6 m thick; one homotopy class between the rooms, many geometric choices;
* ``complex-*``: unstructured layouts of rectangles, triangles, pentagons and non-convex
  L/U polygons of various sizes.

Every map is checked here (and again by ``tests/test_maps_bundled.py``):

* it passes :func:`tcfpp_core.problem.problem_from_dict` (so the straight cable
  base→start crosses nothing and start and goal are clear of every obstacle);
* two obstacles are either touching or at least :data:`_MIN_GAP` apart, and an obstacle is
  either against a wall or at least :data:`_MIN_WALL_GAP` from it, so every opening is
  either closed or passable by the 1 m wide robot with margin;
* the goal is reachable by the robot, and the cable length is at least
  :data:`_CABLE_MARGIN` times the length of the base→start→goal route along a shortest
  robot path (on a 0.1 m grid), so at least one homotopy class is feasible.

This module writes files but prints nothing unless run as a script. It is a tool, not part
of the installed package: it imports the core, never the reverse.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from tcfpp_core._types import Point
from tcfpp_core.problem import Problem, problem_from_dict
from tools.mapgen._writer import BUNDLED_DATA, write_or_check

__all__ = ["build_all", "check_map", "main", "markdown_table"]

_LAYOUT = 10.0
"""Width and height of the frame the layouts below are drawn in [layout units]."""

_SCALE = 1.5
"""Metres per layout unit. Drawn at 1 m per unit, the maps left gaps of 1.3-1.4 m: a band
of +-0.15-0.2 m for the centre of the 1 m robot, narrower than the paper's 0.2 m / 10° state
grid can steer through, and DQN agents trained there crashed in the first gaps (see
``docs/results.md``). At 1.5 the narrowest gap is 1.95 m."""

_SIZE = _LAYOUT * _SCALE
"""Width and height of every bundled map [m]."""

_RADIUS = 0.5
"""Robot radius [m], paper §5.3."""

_MIN_GAP = 1.3 * _SCALE
"""Smallest gap [m] between two non-touching obstacles (robot diameter 1 m + margin)."""

_MIN_WALL_GAP = 1.1 * _SCALE
"""Smallest gap [m] between an obstacle and a wall it does not touch."""

_CABLE_MARGIN = 1.15
"""Cable length / (|base - start| + shortest start→goal robot path), at least."""

_GRID = 0.1
"""Resolution [m] of the grid used to check reachability."""

_DATA = BUNDLED_DATA

Obs = dict[str, Any]


# ---------------------------------------------------------------------------------------
# Shape helpers
# ---------------------------------------------------------------------------------------


def _r(v: float) -> float:
    return round(float(v), 3)


def _rect(x0: float, y0: float, x1: float, y1: float) -> Obs:
    return {"type": "rectangle", "min": [_r(x0), _r(y0)], "max": [_r(x1), _r(y1)]}


def _square(cx: float, cy: float, side: float) -> Obs:
    h = side / 2.0
    return _rect(cx - h, cy - h, cx + h, cy + h)


def _poly(vertices: Sequence[Point]) -> Obs:
    return {"type": "polygon", "vertices": [[_r(x), _r(y)] for x, y in vertices]}


def _regular(cx: float, cy: float, radius: float, n: int, phase_deg: float = 90.0) -> Obs:
    """Regular n-gon of circumradius ``radius`` [layout units], first vertex at ``phase_deg``."""
    ph = math.radians(phase_deg)
    return _poly(
        [
            (
                cx + radius * math.cos(ph + 2 * math.pi * i / n),
                cy + radius * math.sin(ph + 2 * math.pi * i / n),
            )
            for i in range(n)
        ]
    )


def _scaled_obstacle(ob: Obs) -> Obs:
    if ob["type"] == "rectangle":
        return {
            "type": "rectangle",
            "min": [_r(v * _SCALE) for v in ob["min"]],
            "max": [_r(v * _SCALE) for v in ob["max"]],
        }
    return {
        "type": ob["type"],
        "vertices": [[_r(x * _SCALE), _r(y * _SCALE)] for x, y in ob["vertices"]],
    }


_HEADING_MARGIN = 0.05
"""How far [rad] inside the limit of :func:`_start_heading` a clamped heading is put."""


def _start_heading(
    start: tuple[float, float],
    goal: tuple[float, float],
    base: tuple[float, float],
    radius: float,
) -> float:
    """The start heading θ [rad]: towards the goal, turned if needed to keep the cable clear.

    The initial cable of a Scenario 1 problem is the straight segment from the base to the
    attachment point on the robot's rear, ``c − r (cos θ, sin θ)``. That segment stays
    outside the robot disc iff it leaves the rim outwards, ``(c − base)·(cos θ, sin θ) ≥ r``,
    i.e. iff θ lies within ``arccos(r / |c − base|)`` of the direction away from the base.
    Facing the goal can break that when the base lies ahead of the robot (``dots-3``,
    ``complex-1``): the cable then starts under the robot, and Eq. 9 counts a cable–robot
    contact for every method before any planning. Such a heading is turned to the nearest
    admissible one, :data:`_HEADING_MARGIN` inside the limit. All in one frame (layout
    units here; the test is scale-free).
    """
    theta = math.atan2(goal[1] - start[1], goal[0] - start[0])
    dx, dy = start[0] - base[0], start[1] - base[1]
    dist = math.hypot(dx, dy)
    if dist <= radius:
        return theta
    away = math.atan2(dy, dx)
    limit = math.acos(radius / dist)
    off = math.remainder(theta - away, math.tau)
    if abs(off) <= limit:
        return theta
    return math.remainder(away + math.copysign(limit - _HEADING_MARGIN, off), math.tau)


def _problem(
    name: str,
    description: str,
    obstacles: list[Obs],
    start: tuple[float, float],
    goal: tuple[float, float],
    base: tuple[float, float],
    cable_length: float,
) -> dict[str, Any]:
    """A problem dict from a layout in layout units (scaled by :data:`_SCALE` here).

    The start heading is :func:`_start_heading`: towards the goal, unless that would lay
    the initial cable under the robot.
    """
    theta = _start_heading(start, goal, base, _RADIUS / _SCALE)
    sx, sy = (_r(v * _SCALE) for v in start)
    gx, gy = (_r(v * _SCALE) for v in goal)
    return {
        "name": name,
        "description": description,
        "map": {
            "width": _SIZE,
            "height": _SIZE,
            "obstacles": [_scaled_obstacle(ob) for ob in obstacles],
        },
        "robot": {"radius": _RADIUS},
        "start": {"x": sx, "y": sy, "theta": round(theta, 4)},
        "goal": {"x": gx, "y": gy},
        "cable": {"base": [_r(v * _SCALE) for v in base], "length": _r(cable_length * _SCALE)},
    }


# ---------------------------------------------------------------------------------------
# Dots
# ---------------------------------------------------------------------------------------


def _gaps_ok(shape: shapely.Polygon, others: Sequence[shapely.Polygon]) -> bool:
    """The gap rules for a square in layout units (the rules are in metres)."""
    x0, y0, x1, y1 = shape.bounds
    if min(x0, y0, _LAYOUT - x1, _LAYOUT - y1) * _SCALE < _MIN_WALL_GAP:
        return False
    return all(shape.distance(o) * _SCALE >= _MIN_GAP for o in others)


def _scatter(
    rng: np.random.Generator,
    centres: Sequence[Point],
    jitter: float,
    sizes: tuple[float, float],
    keep_clear: Sequence[Point],
) -> list[Obs]:
    """Squares near ``centres`` (uniform jitter, uniform side), redrawn until gaps hold.

    Everything is in layout units (``jitter``, ``sizes``, the points). A centre whose 200
    draws all fail is dropped; ``keep_clear`` points (start, goal, base) stay at least 1.0
    layout unit (1.5 m) from every square.
    """
    out: list[Obs] = []
    shapes: list[shapely.Polygon] = []
    for cx, cy in centres:
        for _ in range(200):
            side = float(rng.uniform(*sizes))
            x = cx + float(rng.uniform(-jitter, jitter))
            y = cy + float(rng.uniform(-jitter, jitter))
            ob = _square(x, y, round(side, 2))
            sh = shapely.box(*ob["min"], *ob["max"])
            if _gaps_ok(sh, shapes) and all(
                sh.distance(shapely.Point(p)) >= 1.0 for p in keep_clear
            ):
                out.append(ob)
                shapes.append(sh)
                break
    return out


def _dots() -> list[dict[str, Any]]:
    maps = []
    # Layouts in layout units; the output is 1.5 times larger (robot radius excepted).
    # dots-1: regular 3 x 3 lattice of 0.8-unit squares, pitch 2.5 units (1.2 m, 3.75 m).
    obs = [_square(x, y, 0.8) for y in (2.5, 5.0, 7.5) for x in (2.5, 5.0, 7.5)]
    maps.append(
        _problem(
            "dots-1",
            "Dots: regular 3x3 lattice of 1.2 m squares (pitch 3.75 m); start and goal on "
            "opposite sides of the middle row.",
            obs,
            (1.0, 5.0),
            (9.0, 5.0),
            (0.5, 3.5),
            15.0,
        )
    )
    # dots-2: regular 4 x 4 lattice of 0.6-unit squares, pitch 2 units, gaps 1.4 units
    # (0.9 m, 3 m, 2.1 m).
    obs = [_square(x, y, 0.6) for y in (2.0, 4.0, 6.0, 8.0) for x in (2.0, 4.0, 6.0, 8.0)]
    maps.append(
        _problem(
            "dots-2",
            "Dots: regular 4x4 lattice of 0.9 m squares (pitch 3 m, gaps 2.1 m); diagonal "
            "crossing.",
            obs,
            (1.0, 3.0),
            (9.0, 7.0),
            (0.5, 1.5),
            15.0,
        )
    )
    # dots-3: offset (brick) lattice, rows of 3 and 2 squares of 0.7 units (1.05 m).
    obs = []
    for j, y in enumerate((2.0, 4.0, 6.0, 8.0)):
        xs = (2.5, 5.0, 7.5) if j % 2 == 0 else (3.75, 6.25)
        obs += [_square(x, y, 0.7) for x in xs]
    maps.append(
        _problem(
            "dots-3",
            "Dots: offset lattice, alternate rows of three and two 1.05 m squares.",
            obs,
            (1.0, 1.0),
            (8.5, 9.0),
            (2.5, 0.5),
            16.0,
        )
    )
    # dots-4: jittered 4 x 3 lattice (jitter +-0.3 units), squares of 0.5-0.9 units
    # (+-0.45 m, 0.75-1.35 m).
    rng = np.random.default_rng(20264)
    start, goal, base = (1.0, 8.5), (9.0, 1.5), (0.5, 9.5)
    centres = [(x, y) for y in (2.5, 5.0, 7.5) for x in (2.0, 4.0, 6.0, 8.0)]
    obs = _scatter(rng, centres, 0.3, (0.5, 0.9), (start, goal, base))
    maps.append(
        _problem(
            "dots-4",
            "Dots: jittered 4x3 lattice (jitter +-0.45 m) of 0.75-1.35 m squares (seed 20264).",
            obs,
            start,
            goal,
            base,
            15.0,
        )
    )
    # dots-5: scattered squares (dart throwing on a fine candidate list) of 0.5-0.6 units
    # (0.75-0.9 m).
    rng = np.random.default_rng(20263)
    start, goal, base = (1.0, 1.0), (9.0, 9.0), (0.5, 0.0)
    # the first square sits on the diagonal, so that no straight route crosses the map
    cand = [(5.0, 5.0)] + [(float(x), float(y)) for x, y in rng.uniform(1.3, 8.7, size=(600, 2))]
    obs = _scatter(rng, cand, 0.0, (0.5, 0.6), (start, goal, base))[:20]
    maps.append(
        _problem(
            "dots-5",
            "Dots: scattered 0.75-0.9 m squares (dart throwing, seed 20263, the first one on "
            "the diagonal); corner to corner.",
            obs,
            start,
            goal,
            base,
            18.0,
        )
    )
    return maps


# ---------------------------------------------------------------------------------------
# Two bars
# ---------------------------------------------------------------------------------------


def _two_bars() -> list[dict[str, Any]]:
    t = 0.4  # bar thickness [layout units] (0.6 m)
    maps = [
        _problem(
            "two-bars-1",
            "Two bars: vertical wall at x=7.5 with a 2.4 m passage in the middle.",
            [_rect(5.0 - t / 2, 0.0, 5.0 + t / 2, 4.2), _rect(5.0 - t / 2, 5.8, 5.0 + t / 2, 10.0)],
            (1.5, 8.0),
            (8.5, 8.0),
            (0.5, 9.5),
            15.0,
        ),
        _problem(
            "two-bars-2",
            "Two bars: vertical wall at x=9 with a 2.25 m passage near the top.",
            [_rect(6.0 - t / 2, 0.0, 6.0 + t / 2, 7.0), _rect(6.0 - t / 2, 8.5, 6.0 + t / 2, 10.0)],
            (2.0, 2.5),
            (8.5, 2.0),
            (0.5, 1.5),
            18.0,
        ),
        _problem(
            "two-bars-3",
            "Two bars: horizontal wall at y=7.5 with a 2.4 m passage on the left.",
            [_rect(0.0, 5.0 - t / 2, 2.2, 5.0 + t / 2), _rect(3.8, 5.0 - t / 2, 10.0, 5.0 + t / 2)],
            (7.5, 2.0),
            (7.5, 8.0),
            (9.0, 0.5),
            16.0,
        ),
        _problem(
            "two-bars-4",
            "Two bars: overlapping bars from opposite walls; the rooms meet through a 2.1 m "
            "corridor between them (S-shaped route).",
            [_rect(0.0, 3.8, 6.0, 3.8 + t), _rect(4.0, 5.6, 10.0, 5.6 + t)],
            (3.0, 2.0),
            (4.0, 8.0),
            (1.5, 1.0),
            18.0,
        ),
        _problem(
            "two-bars-5",
            "Two bars: vertical wall at x=5.25 with a narrow 1.95 m passage near the bottom.",
            [_rect(3.5 - t / 2, 0.0, 3.5 + t / 2, 2.0), _rect(3.5 - t / 2, 3.3, 3.5 + t / 2, 10.0)],
            (1.5, 8.0),
            (8.0, 7.0),
            (0.5, 9.5),
            18.0,
        ),
    ]
    return maps


# ---------------------------------------------------------------------------------------
# Complex
# ---------------------------------------------------------------------------------------


def _complex() -> list[dict[str, Any]]:
    maps = []
    obs = [
        _rect(1.3, 6.5, 3.3, 7.3),
        _poly([(5.3, 7.3), (7.5, 7.3), (6.4, 8.8)]),
        _poly([(1.5, 1.5), (3.2, 1.5), (3.2, 2.1), (2.1, 2.1), (2.1, 4.2), (1.5, 4.2)]),
        _regular(5.0, 5.0, 0.9, 5),
        _rect(7.6, 1.6, 8.4, 5.2),
        _poly(
            [
                (4.5, 1.2),
                (6.3, 1.2),
                (6.3, 2.9),
                (5.8, 2.9),
                (5.8, 1.7),
                (5.0, 1.7),
                (5.0, 2.9),
                (4.5, 2.9),
            ]
        ),
    ]
    maps.append(
        _problem(
            "complex-1",
            "Complex: rectangles, a triangle, a pentagon, an L and a U polygon.",
            obs,
            (1.0, 5.3),
            (9.0, 8.5),
            (0.5, 6.5),
            15.0,
        )
    )
    obs = [
        _poly([(2.0, 2.0), (4.5, 2.0), (4.5, 2.6), (2.6, 2.6), (2.6, 4.5), (2.0, 4.5)]),
        _regular(7.0, 7.0, 1.1, 5, 18.0),
        _rect(6.5, 1.5, 8.5, 3.2),
        _poly([(1.3, 7.5), (3.6, 6.4), (3.4, 8.6)]),
        _square(4.7, 4.8, 0.8),
    ]
    maps.append(
        _problem(
            "complex-2",
            "Complex: an L, a large pentagon, a block, a triangle and a small square.",
            obs,
            (1.0, 1.0),
            (8.8, 8.8),
            (0.0, 1.5),
            17.0,
        )
    )
    obs = [
        _rect(0.0, 4.4, 3.0, 5.0),
        _poly(
            [
                (4.4, 3.2),
                (6.6, 3.2),
                (6.6, 6.6),
                (4.4, 6.6),
                (4.4, 6.0),
                (6.0, 6.0),
                (6.0, 3.8),
                (4.4, 3.8),
            ]
        ),
        _regular(8.0, 2.2, 0.8, 3, 90.0),
        _regular(2.5, 8.0, 0.7, 5),
        _rect(8.0, 6.0, 8.8, 8.6),
        _square(2.4, 2.0, 0.9),
        _poly([(4.6, 8.0), (5.4, 8.0), (5.0, 8.8)]),
    ]
    maps.append(
        _problem(
            "complex-3",
            "Complex: a wall stub, a large U open to the left, triangles, a pentagon, blocks.",
            obs,
            (1.2, 6.5),
            (9.0, 4.5),
            (0.5, 8.0),
            16.0,
        )
    )
    obs = [
        _poly([(1.2, 5.8), (3.0, 5.8), (3.0, 8.0), (2.4, 8.0), (2.4, 6.4), (1.2, 6.4)]),
        _poly([(7.0, 1.5), (8.8, 1.5), (8.8, 2.1), (7.6, 2.1), (7.6, 4.0), (7.0, 4.0)]),
        _regular(5.0, 5.0, 0.7, 6, 0.0),
        _regular(2.5, 2.5, 0.9, 3, -90.0),
        _regular(7.8, 7.5, 0.8, 5),
        _rect(4.4, 8.4, 5.6, 10.0),
        _rect(4.6, 0.0, 5.2, 2.0),
    ]
    maps.append(
        _problem(
            "complex-4",
            "Complex: two L polygons, a hexagon, a triangle, a pentagon and two wall stubs.",
            obs,
            (1.0, 9.0),
            (9.2, 0.8),
            (0.0, 9.5),
            17.0,
        )
    )
    obs = [
        _poly([(2.0, 3.0), (3.0, 2.0), (4.0, 3.0), (3.6, 4.2), (2.4, 4.2)]),
        _rect(5.5, 0.0, 6.1, 3.5),
        _poly(
            [
                (6.2, 5.0),
                (8.8, 5.0),
                (8.8, 7.4),
                (8.2, 7.4),
                (8.2, 5.6),
                (6.8, 5.6),
                (6.8, 7.4),
                (6.2, 7.4),
            ]
        ),
        _poly([(1.3, 7.0), (2.7, 6.0), (3.0, 7.8)]),
        _rect(4.3, 5.6, 4.9, 8.7),
        _square(8.3, 2.5, 0.7),
    ]
    maps.append(
        _problem(
            "complex-5",
            "Complex: a pentagon, a wall stub, a U open upwards with the goal inside, a triangle, "
            "a bar and a square.",
            obs,
            (1.0, 1.0),
            (7.5, 6.8),
            (0.5, 0.0),
            17.0,
        )
    )
    return maps


# ---------------------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------------------


def _cell(p: Point, n: int) -> int:
    """Index of the grid node nearest to ``p`` on the ``n x n`` grid of :data:`_GRID`."""
    return round(p[0] / _GRID) * n + round(p[1] / _GRID)


def _grid_distances(problem: Problem, source: Point) -> tuple[np.ndarray, int]:
    """Robot-clearance shortest-path distances [m] from ``source`` on an 8-connected grid."""
    n = round(_SIZE / _GRID) + 1
    xs = np.arange(n) * _GRID
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    pts = shapely.points(gx.ravel(), gy.ravel())
    free = (
        (gx.ravel() >= _RADIUS - 1e-9)
        & (gx.ravel() <= _SIZE - _RADIUS + 1e-9)
        & (gy.ravel() >= _RADIUS - 1e-9)
        & (gy.ravel() <= _SIZE - _RADIUS + 1e-9)
    )
    for sh in problem.map.shapes:
        free &= shapely.distance(sh, pts) >= _RADIUS
    free2 = free.reshape(n, n)
    rows, cols, w = [], [], []
    idx = np.arange(n * n).reshape(n, n)
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        # cell (i, j) paired with (i + di, j + dj), both inside the grid
        a = idx[max(0, -di) : n - max(0, di), max(0, -dj) : n - max(0, dj)]
        b = idx[max(0, di) : n + min(0, di), max(0, dj) : n + min(0, dj)]
        ok = free2.ravel()[a.ravel()] & free2.ravel()[b.ravel()]
        rows.append(a.ravel()[ok])
        cols.append(b.ravel()[ok])
        w.append(np.full(int(ok.sum()), _GRID * math.hypot(di, dj)))
    r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    graph = coo_matrix((ww, (r, c)), shape=(n * n, n * n)).tocsr()
    dist = dijkstra(graph, directed=False, indices=_cell(source, n))
    return dist, n


def check_map(data: dict[str, Any]) -> dict[str, float]:
    """Check one generated map (see the module docstring); returns its key lengths [m].

    Raises:
        ValueError: naming the violated rule.
    """
    problem = problem_from_dict(data)
    shapes = problem.map.shapes
    for i, a in enumerate(shapes):
        x0, y0, x1, y1 = a.bounds
        for wall_gap in (x0, y0, _SIZE - x1, _SIZE - y1):
            if 1e-9 < wall_gap < _MIN_WALL_GAP - 1e-6:
                raise ValueError(
                    f"{data['name']}: obstacle {i + 1} is {wall_gap:.2f} m from a wall"
                )
        for j in range(i + 1, len(shapes)):
            d = a.distance(shapes[j])
            if 1e-9 < d < _MIN_GAP - 1e-6:
                raise ValueError(f"{data['name']}: obstacles {i + 1}, {j + 1} are {d:.2f} m apart")
    dist, n = _grid_distances(problem, problem.start.xy)
    route = float(dist[_cell(problem.goal.xy, n)])
    if not math.isfinite(route):
        raise ValueError(f"{data['name']}: the goal is not reachable by the robot")
    needed = math.dist(problem.cable.base, problem.start.xy) + route
    if problem.cable.length < _CABLE_MARGIN * needed:
        raise ValueError(
            f"{data['name']}: cable {problem.cable.length} m < {_CABLE_MARGIN} x {needed:.2f} m"
        )
    return {"start_goal_grid": route, "base_start_goal": needed}


def build_all() -> list[dict[str, Any]]:
    """All fifteen Scenario 1 maps as problem dicts, each checked with :func:`check_map`."""
    maps = _dots() + _two_bars() + _complex()
    for m in maps:
        check_map(m)
    return maps


def _fmt(p: Point) -> str:
    return f"({p[0]:g}, {p[1]:g})"


def markdown_table() -> str:
    """The table of ``docs/maps.md``: one row per generated map."""
    rows = [
        "| map | obstacles | rect / poly | start (x, y, θ) | goal | base | cable [m] |"
        " base→start→goal, grid [m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in build_all():
        p = problem_from_dict(m)
        n_rect = sum(1 for o in p.map.obstacles if type(o).__name__ == "Rectangle")
        n = len(p.map.obstacles)
        lengths = check_map(m)
        rows.append(
            f"| {p.name} | {n} | {n_rect} / {n - n_rect} | "
            f"({p.start.x:g}, {p.start.y:g}, {p.start.theta:.2f}) | {_fmt(p.goal.xy)} | "
            f"{_fmt(p.cable.base)} | {p.cable.length:g} | {lengths['base_start_goal']:.2f} |"
        )
    return "\n".join(rows) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or with ``--check`` compare) ``data/<name>.json`` for every map."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--check", action="store_true", help="compare, do not write")
    ap.add_argument("--table", action="store_true", help="print the docs/maps.md table")
    args = ap.parse_args(argv)
    if args.table:
        sys.stdout.write(markdown_table())
        return 0
    stale = write_or_check(build_all(), _DATA, check=args.check)
    if stale:
        sys.stderr.write(f"stale map files: {', '.join(stale)}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
