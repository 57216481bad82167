"""Homotopic Dijkstra baseline: exact answers on a one-obstacle map."""

from __future__ import annotations

import itertools
import math

import pytest
import shapely
from shapely.geometry import LineString

from tcfpp_core.baselines.dijkstra import DijkstraParams, homotopic_dijkstra
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.problem import Problem, problem_from_dict


def _one_box(**over: object) -> Problem:
    data = {
        "map": {
            "width": 10,
            "height": 10,
            "obstacles": [{"type": "rectangle", "min": [4, 4], "max": [6, 6]}],
        },
        "start": {"x": 1, "y": 5},
        "goal": {"x": 9, "y": 5},
        "cable": {"base": [0.5, 5], "length": 30},
    }
    data.update(over)
    return problem_from_dict(data)


def _length(path: tuple) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


# Exact shortest path around the box grown by r = 0.5 (rounded corners), worked by
# hand: tangent from (1, 5) to the circle of radius 0.5 about the corner (4, 6), d = √10,
# tangent length √(10 − 0.25) = 3.12250; arc of atan(1/3) + asin(0.5/√10) = 0.48055 rad,
# 0.24028 m; the 2 m top edge; the same on the far side.
R = 0.5
EXACT = 2 * (math.sqrt(10 - R**2) + R * (math.atan(1 / 3) + math.asin(R / math.sqrt(10)))) + 2


def test_exact_length_constant_is_hand_value() -> None:
    assert pytest.approx(8.7256, abs=1e-4) == EXACT


@pytest.mark.parametrize(("sig", "above"), [((1,), True), ((), False)])
def test_two_classes_go_round_the_two_sides(sig: tuple[int, ...], above: bool) -> None:
    problem = _one_box()
    path = homotopic_dijkstra(problem, sig)
    assert path[0] == (1.0, 5.0)
    assert path[-1] == (9.0, 5.0)
    assert h_signature(path, problem.map.anchors) == sig
    # Crossing the column x = 5 of the box: above it for [1], below it for [].
    line = LineString(path)
    cut = line.intersection(LineString([(5, 0), (5, 10)]))
    y = cut.y
    assert (y > 6.5) if above else (y < 3.5)
    # Within 2 % of the exact shortest path of the class, never shorter.
    assert EXACT - 1e-6 <= _length(path) <= EXACT * 1.02


def test_path_keeps_the_inflated_clearance() -> None:
    problem = _one_box()
    box = shapely.box(4, 4, 6, 6)
    for sig in ((1,), ()):
        path = homotopic_dijkstra(problem, sig)
        for a, b in itertools.pairwise(path):
            assert box.distance(LineString([a, b])) >= R - 1e-9


def test_winding_class_is_found_and_longer() -> None:
    problem = _one_box()
    wind = homotopic_dijkstra(problem, (1, 1))
    assert h_signature(wind, problem.map.anchors) == (1, 1)
    assert _length(wind) > _length(homotopic_dijkstra(problem, (1,))) + 4.0


def test_unshortened_grid_path_is_longer_but_same_class() -> None:
    problem = _one_box()
    raw = homotopic_dijkstra(problem, (1,), DijkstraParams(shorten=False))
    assert h_signature(raw, problem.map.anchors) == (1,)
    assert _length(raw) >= EXACT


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
        homotopic_dijkstra(problem, ())


@pytest.mark.parametrize(
    ("sig", "field"),
    [
        ([0], "h_signature[0]"),
        ([2], "h_signature[0]"),
        ("1", "h_signature"),
        ([1.5], "h_signature[0]"),
    ],
)
def test_bad_signature_names_the_field(sig: object, field: str) -> None:
    with pytest.raises(InvalidOption) as exc:
        homotopic_dijkstra(_one_box(), sig)  # type: ignore[arg-type]
    assert exc.value.field == field


def test_bad_params_name_the_field() -> None:
    with pytest.raises(InvalidOption) as exc:
        DijkstraParams(resolution=0.0)
    assert exc.value.field == "dijkstra.resolution"
