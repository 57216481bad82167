"""The training guide: the reference class drawn with a preferred clearance."""

from __future__ import annotations

import itertools
import math

import pytest

from tcfpp_core.baselines.dijkstra import DijkstraParams
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.geometry.clearance import clearance_field, path_clearance
from tcfpp_core.homotopy import compute_reference_path, h_signature
from tcfpp_core.learning.guide import GuideParams, guide_path
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Problem, problem_from_dict
from tcfpp_core.sim.paths import resample_polyline

R = 0.5


def _gap(width: float) -> Problem:
    """Two boxes leaving one vertical gap of ``width`` [m] centred on x = 5, and open
    space around them; start and goal below and above the gap."""
    half = width / 2
    return problem_from_dict(
        {
            "map": {
                "width": 10,
                "height": 10,
                "obstacles": [
                    {"type": "rectangle", "min": [1.5, 4], "max": [5 - half, 6]},
                    {"type": "rectangle", "min": [5 + half, 4], "max": [8.5, 6]},
                ],
            },
            "start": {"x": 4.5, "y": 1},
            "goal": {"x": 5.8, "y": 9},
            "cable": {"base": [4.5, 0.5], "length": 30},
        }
    )


def _length(path: tuple) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


def test_guide_runs_down_the_middle_of_a_narrow_gap() -> None:
    p = _gap(1.6)  # 0.3 m to spare on each side of the 1 m robot
    ref = compute_reference_path(p)
    assert ref.feasible and ref.reference_path is not None
    guide = guide_path(p, ref.h_signature or (), ref.reference_path)
    assert h_signature(guide, p.map.anchors) == ref.h_signature
    # the reference path keeps only the robot's clearance (0.1 m) beyond the radius at a gap
    # side; the guide passes the gap near its centre line
    inside = [q for q in resample_polyline(guide, 0.05) if 4.0 <= q[1] <= 6.0]
    assert inside and all(abs(q[0] - 5.0) <= 0.1 for q in inside)
    assert R + 0.1 - 1e-6 <= path_clearance(p.map, ref.reference_path) < R + 0.2
    assert path_clearance(p.map, guide) >= R + 0.25


def test_guide_keeps_the_margin_where_there_is_room() -> None:
    p = load_problem("two-bars-1")  # a 2.4 m passage: room for the full 0.5 m margin
    ref = compute_reference_path(p)
    assert ref.reference_path is not None
    margin = 0.5
    guide = guide_path(p, ref.h_signature or (), ref.reference_path, GuideParams(margin=margin))
    assert guide[0] == pytest.approx(p.start.xy) and guide[-1] == pytest.approx(p.goal.xy)
    assert h_signature(guide, p.map.anchors) == ref.h_signature
    # away from the ends (which may sit closer), the guide keeps most of the margin
    field = clearance_field(p.map)
    pts = resample_polyline(guide, 0.1)
    ends = [p.start.xy, p.goal.xy]
    middle = [q for q in pts if min(math.dist(q, e) for e in ends) > 1.5]
    assert float(field.points(middle).min()) >= R + 0.8 * margin
    # at a modest cost in length
    assert _length(ref.reference_path) < _length(guide) < 1.15 * _length(ref.reference_path)


def test_zero_margin_returns_the_reference_path() -> None:
    p = _gap(2.0)
    ref = compute_reference_path(p)
    assert ref.reference_path is not None
    got = guide_path(p, ref.h_signature or (), ref.reference_path, GuideParams(margin=0.0))
    assert got == tuple(ref.reference_path)


def test_unrealisable_class_falls_back_to_the_reference_path() -> None:
    p = _gap(2.0)
    ref = compute_reference_path(p)
    assert ref.reference_path is not None
    # a grid too coarse to pass the gap: the search fails, the shortest path is returned
    coarse = GuideParams(resolution=1.0)
    assert guide_path(p, ref.h_signature or (), ref.reference_path, coarse) == tuple(
        ref.reference_path
    )


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"margin": -0.1}, "guide.margin"),
        ({"margin": 3.0}, "guide.margin"),
        ({"weight": -1.0}, "guide.weight"),
        ({"resolution": 0.0}, "guide.resolution"),
        ({"margin": True}, "guide.margin"),
        ({"max_states": 0}, "guide.max_states"),
        ({"max_states": 2.5}, "guide.max_states"),
    ],
)
def test_bad_guide_params_name_the_field(over: dict, field: str) -> None:
    with pytest.raises(InvalidOption) as info:
        GuideParams(**over)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("over", "field"),
    [
        ({"preferred_margin": -0.1}, "dijkstra.preferred_margin"),
        ({"preferred_margin": float("nan")}, "dijkstra.preferred_margin"),
        ({"preferred_weight": -1.0}, "dijkstra.preferred_weight"),
    ],
)
def test_bad_soft_clearance_params_name_the_field(over: dict, field: str) -> None:
    with pytest.raises(InvalidOption) as info:
        DijkstraParams(**over)
    assert info.value.field == field
