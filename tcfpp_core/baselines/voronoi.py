"""Homotopic Voronoi roadmap baseline (paper §6.3; Lozano-Pérez & Wesley 1979 roadmaps).

The roadmap is the Voronoi diagram (``scipy.spatial.Voronoi``, Qhull) of points sampled
every ``spacing`` metres along the obstacle boundaries and the four walls: its ridges run
midway between neighbouring obstacles, approximating the generalised Voronoi diagram
(maximum clearance). A ridge is kept when both its ends lie in the map and the whole ridge
clears obstacles and walls by the robot radius plus ``margin``. The start and the goal are
joined to the ``connect_k`` nearest roadmap vertices they see with that clearance. The
H-augmented search (:func:`~tcfpp_core.homotopy.hsearch.h_augmented_shortest_path`) then
returns the shortest roadmap path of the requested h-signature. The path is not
shortened: keeping away from obstacles is the point of this baseline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.geometry.clearance import clearance_field
from tcfpp_core.homotopy.hsearch import Adjacency, h_augmented_shortest_path
from tcfpp_core.homotopy.signature import check_signature, segment_word
from tcfpp_core.problem import Problem

__all__ = ["VoronoiParams", "homotopic_voronoi", "voronoi_roadmap"]


@dataclass(frozen=True)
class VoronoiParams:
    """Parameters of the Homotopic Voronoi baseline (not in the paper; our choices)."""

    spacing: float = 0.1
    """Spacing of the boundary samples [m]."""

    margin: float = 0.0
    """Clearance kept beyond the robot radius [m] by every roadmap edge (0: a corridor
    just wide enough for the robot stays on the roadmap)."""

    connect_k: int = 8
    """Roadmap vertices the start and the goal are joined to (nearest visible ones)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.spacing) and 0.01 <= self.spacing <= 1.0):
            raise InvalidOption("must be in [0.01, 1] m", "voronoi.spacing")
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= 1.0):
            raise InvalidOption("must be in [0, 1] m", "voronoi.margin")
        if not 1 <= self.connect_k <= 100:
            raise InvalidOption("must be in [1, 100]", "voronoi.connect_k")


def _boundary_samples(problem: Problem, spacing: float) -> np.ndarray:
    w, h = problem.map.width, problem.map.height
    rings = [shapely.box(0.0, 0.0, w, h).exterior]
    rings += [s.exterior for s in problem.map.shapes]
    pts: list[np.ndarray] = []
    for ring in rings:
        n = max(4, math.ceil(ring.length / spacing))
        d = np.linspace(0.0, ring.length, n, endpoint=False)
        pts.append(shapely.get_coordinates(shapely.line_interpolate_point(ring, d)))
    out = np.unique(np.round(np.vstack(pts), 9), axis=0)
    return out


def voronoi_roadmap(
    problem: Problem,
    params: VoronoiParams = VoronoiParams(),
) -> tuple[list[Point], list[tuple[int, int]]]:
    """The pruned roadmap: vertex coordinates [m] and undirected edges (vertex pairs)."""
    from scipy.spatial import Voronoi

    field = clearance_field(problem.map)
    need = problem.robot.radius + params.margin
    vor = Voronoi(_boundary_samples(problem, params.spacing))
    verts = vor.vertices
    w, h = problem.map.width, problem.map.height
    inside = (verts[:, 0] > 0) & (verts[:, 0] < w) & (verts[:, 1] > 0) & (verts[:, 1] < h)
    vclear = field.points(verts)
    ok_vertex = inside & (vclear >= need)
    remap: dict[int, int] = {}
    coords: list[Point] = []
    edges: set[tuple[int, int]] = set()
    for a, b in vor.ridge_vertices:
        if a < 0 or b < 0 or not (ok_vertex[a] and ok_vertex[b]):
            continue
        pa, pb = (float(verts[a, 0]), float(verts[a, 1])), (float(verts[b, 0]), float(verts[b, 1]))
        if field.segment(pa, pb) < need:
            continue
        for v, p in ((a, pa), (b, pb)):
            if v not in remap:
                remap[v] = len(coords)
                coords.append(p)
        ia, ib = remap[a], remap[b]
        if ia != ib:
            edges.add((min(ia, ib), max(ia, ib)))
    return coords, sorted(edges)


def homotopic_voronoi(
    problem: Problem,
    h_signature: HSignature | list[int],
    params: VoronoiParams = VoronoiParams(),
) -> Polyline:
    """The shortest Voronoi-roadmap path from start to goal with ``h_signature``.

    Raises:
        InvalidOption: a malformed signature or one naming a missing obstacle.
        NoPath: the roadmap holds no path of that class.
    """
    sig = check_signature(h_signature, len(problem.map.obstacles))
    field = clearance_field(problem.map)
    anchors = problem.map.anchors
    coords, edges = voronoi_roadmap(problem, params)
    if not coords:
        raise NoPath("the Voronoi roadmap is empty: no corridor is wide enough", "map")
    n = len(coords)
    adj: Adjacency = [[] for _ in range(n + 2)]
    for a, b in edges:
        pa, pb = coords[a], coords[b]
        w = math.dist(pa, pb)
        la = segment_word(pa, pb, anchors)
        adj[a].append((b, w, la))
        adj[b].append((a, w, segment_word(pb, pa, anchors)))
    s, g = n, n + 1
    start, goal = problem.start.xy, problem.goal.xy
    arr = np.asarray(coords)
    r = problem.robot.radius
    for end, is_start in ((start, True), (goal, False)):
        d = np.hypot(arr[:, 0] - end[0], arr[:, 1] - end[1])
        linked = 0
        for v in np.argsort(d):
            v = int(v)
            if field.segment(end, coords[v]) < r - 1e-9:
                continue
            if is_start:
                adj[s].append((v, float(d[v]), segment_word(end, coords[v], anchors)))
            else:
                adj[v].append((g, float(d[v]), segment_word(coords[v], end, anchors)))
            linked += 1
            if linked >= params.connect_k:
                break
        if not linked:
            what = "start" if is_start else "goal"
            raise NoPath(f"the {what} sees no vertex of the Voronoi roadmap", what)
    walk = h_augmented_shortest_path([*coords, start, goal], adj, s, g, sig)
    allc = [*coords, start, goal]
    return _drop_collinear([allc[v] for v in walk])


def _drop_collinear(pts: list[Point], tol: float = 1e-6) -> Polyline:
    """Drop vertices lying on the segment joining their neighbours (within ``tol`` [m])."""
    out: list[Point] = [pts[0]]
    for i in range(1, len(pts) - 1):
        a, b, c = out[-1], pts[i], pts[i + 1]
        ab = math.dist(a, c)
        cross = abs((c[0] - a[0]) * (b[1] - a[1]) - (c[1] - a[1]) * (b[0] - a[0]))
        between = min(a[0], c[0]) - tol <= b[0] <= max(a[0], c[0]) + tol
        if ab > 0 and cross / ab <= tol and between:
            continue
        out.append(b)
    out.append(pts[-1])
    return tuple(out)
