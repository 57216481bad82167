"""Homotopic Voronoi baseline: the roadmap runs midway between obstacle and walls."""

from __future__ import annotations

import itertools
import math

import pytest
import shapely
from shapely.geometry import LineString

from tcfpp_core.baselines.dijkstra import homotopic_dijkstra
from tcfpp_core.baselines.voronoi import VoronoiParams, homotopic_voronoi, voronoi_roadmap
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.problem import Problem, problem_from_dict


def _one_box() -> Problem:
    return problem_from_dict(
        {
            "map": {
                "width": 10,
                "height": 10,
                "obstacles": [{"type": "rectangle", "min": [4, 4], "max": [6, 6]}],
            },
            "start": {"x": 1, "y": 5},
            "goal": {"x": 9, "y": 5},
            "cable": {"base": [0.5, 5], "length": 30},
        }
    )


def _length(path: tuple) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


@pytest.mark.parametrize(("sig", "mid_y"), [((1,), 8.0), ((), 2.0)])
def test_path_follows_the_medial_axis(sig: tuple[int, ...], mid_y: float) -> None:
    # Over the box (x in [4, 6]) the points equidistant from its top face (y = 6) and the
    # top wall (y = 10) lie on y = 8; below it, y = 2.
    problem = _one_box()
    path = homotopic_voronoi(problem, sig)
    assert path[0] == (1.0, 5.0)
    assert path[-1] == (9.0, 5.0)
    assert h_signature(path, problem.map.anchors) == sig
    cut = LineString(path).intersection(LineString([(5, 0), (5, 10)]))
    assert cut.y == pytest.approx(mid_y, abs=0.1)


def test_longer_than_dijkstra_and_keeps_more_clearance() -> None:
    problem = _one_box()
    box = shapely.box(4, 4, 6, 6)
    vor = homotopic_voronoi(problem, (1,))
    dij = homotopic_dijkstra(problem, (1,))
    assert _length(vor) > _length(dij)
    inner = LineString(vor[1:-1])  # the roadmap part, without the links to start and goal
    assert box.distance(inner) >= 1.5


def test_roadmap_edges_clear_the_inflated_obstacles() -> None:
    problem = _one_box()
    coords, edges = voronoi_roadmap(problem)
    assert edges
    box = shapely.box(4, 4, 6, 6)
    walls = shapely.box(0, 0, 10, 10).exterior
    for a, b in edges:
        seg = LineString([coords[a], coords[b]])
        assert box.distance(seg) >= 0.5 - 1e-9
        assert walls.distance(seg) >= 0.5 - 1e-9


def test_blocking_wall_gives_no_path() -> None:
    problem = problem_from_dict(
        {
            "map": {
                "width": 10,
                "height": 10,
                "obstacles": [{"type": "rectangle", "min": [4, 0], "max": [6, 10]}],
            },
            "start": {"x": 1, "y": 5},
            "goal": {"x": 9, "y": 5},
            "cable": {"base": [0.5, 5], "length": 30},
        }
    )
    with pytest.raises(NoPath):
        homotopic_voronoi(problem, ())


def test_bad_input_names_the_field() -> None:
    with pytest.raises(InvalidOption) as exc:
        homotopic_voronoi(_one_box(), [3])
    assert exc.value.field == "h_signature[0]"
    with pytest.raises(InvalidOption) as exc:
        VoronoiParams(connect_k=0)
    assert exc.value.field == "voronoi.connect_k"
