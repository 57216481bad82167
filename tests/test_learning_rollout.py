"""Waypoint simplification of a rollout: RDP that keeps clearance and the h-signature."""

from __future__ import annotations

import itertools

import numpy as np

from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.learning.rollout import simplify_path
from tcfpp_core.problem import Problem, problem_from_dict


def _problem(box: tuple[float, float, float, float]) -> Problem:
    x0, y0, x1, y1 = box
    return problem_from_dict(
        {
            "map": {
                "width": 10,
                "height": 10,
                "obstacles": [{"type": "rectangle", "min": [x0, y0], "max": [x1, y1]}],
            },
            "start": {"x": 1, "y": 1},
            "goal": {"x": 9, "y": 1},
            "cable": {"base": [0.5, 0.5], "length": 30},
        }
    )


def _dense(*corners: tuple[float, float], step: float = 0.1) -> list[tuple[float, float]]:
    pts: list[tuple[float, float]] = []
    for a, b in itertools.pairwise(corners):
        n = max(1, round(np.hypot(b[0] - a[0], b[1] - a[1]) / step))
        for t in np.linspace(0.0, 1.0, n, endpoint=False):
            pts.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    pts.append(corners[-1])
    return pts


def test_straight_line_keeps_its_two_ends() -> None:
    problem = _problem((4, 4, 6, 6))
    assert simplify_path(problem, _dense((1, 1), (9, 1))) == ((1.0, 1.0), (9.0, 1.0))


def test_drops_a_repeated_point() -> None:
    problem = _problem((4, 4, 6, 6))
    assert simplify_path(problem, [(1, 1), (1, 1), (2, 1)]) == ((1.0, 1.0), (2.0, 1.0))


def test_never_cuts_through_an_obstacle() -> None:
    # The L around the box's top-left corner; the chord (3,3)-(7,7) crosses the box, so even
    # with a huge tolerance the corner (3, 7) must stay.
    problem = _problem((4, 4, 6, 6))
    raw = _dense((3, 3), (3, 7), (7, 7))
    out = simplify_path(problem, raw, tolerance=50.0)
    assert out == ((3.0, 3.0), (3.0, 7.0), (7.0, 7.0))


def test_keeps_the_homotopy_class() -> None:
    # A U over a small box; the chord below it keeps more clearance than the rollout had
    # (0.6 m from the left wall), so only the signature test stops it from being taken.
    problem = _problem((4.9, 4.9, 5.1, 5.1))
    raw = _dense((0.6, 4), (0.6, 8), (8, 8), (8, 4))
    assert h_signature(raw, problem.map.anchors) == (1,)
    out = simplify_path(problem, raw, tolerance=50.0)
    assert h_signature(out, problem.map.anchors) == (1,)
    assert out[0] == (0.6, 4.0) and out[-1] == (8.0, 4.0)
    assert 3 <= len(out) < len(raw)


def test_tolerance_bounds_the_deviation() -> None:
    problem = _problem((4, 4, 6, 6))
    # A gentle zig-zag of amplitude 0.05 m in open space disappears at tolerance 0.1 m.
    raw = [(1 + 0.1 * i, 2 + (0.05 if i % 2 else 0.0)) for i in range(31)]
    out = simplify_path(problem, raw, tolerance=0.1)
    assert len(out) == 2
    out2 = simplify_path(problem, raw, tolerance=0.01)
    assert len(out2) > 10
