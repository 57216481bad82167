"""Contact tests: Eq. 8 (Liang–Barsky, exact polygon test), Eq. 9, robot–obstacle."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString
from shapely.geometry import Polygon as ShapelyPolygon

from tcfpp_core.problem import Polygon, Rectangle, WorldMap
from tcfpp_core.sim.contacts import (
    ObstacleArrays,
    cable_obstacle_contact,
    cable_obstacle_hits,
    cable_robot_contact,
    liang_barsky,
    robot_collision,
    segment_polygon,
)

BOX = (1.0, 1.0, 3.0, 2.0)  # xmin, ymin, xmax, ymax
TRI = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 3.0]])


@pytest.mark.parametrize(
    ("seg", "expected"),
    [
        ((0.0, 1.5, 4.0, 1.5), True),  # straight through
        ((0.0, 0.0, 1.0, 1.0), True),  # ends on a corner
        ((2.0, 3.0, 4.0, 1.0), True),  # touches corner (3, 2) from outside
        ((0.0, 2.0, 5.0, 2.0), True),  # along the top edge
        ((1.5, 1.2, 2.5, 1.8), True),  # fully inside
        ((0.0, 3.0, 5.0, 3.0), False),  # fully outside, parallel
        ((0.0, 0.0, 0.9, 5.0), False),  # fully outside, oblique
        ((3.5, 0.0, 5.0, 3.0), False),  # beside the box
        ((0.0, 0.0, 0.5, 0.5), False),  # pointing at the box, stops short
    ],
)
def test_liang_barsky_hand_cases(seg: tuple[float, ...], expected: bool) -> None:
    assert liang_barsky(*seg, *BOX) is expected
    # reversing the segment changes nothing
    assert liang_barsky(seg[2], seg[3], seg[0], seg[1], *BOX) is expected


@pytest.mark.parametrize(
    ("seg", "expected"),
    [
        ((-1.0, 1.0, 5.0, 1.0), True),  # through
        ((2.0, 3.0, 2.0, 4.0), True),  # touches the apex
        ((0.0, 0.0, 4.0, 0.0), True),  # along the base edge
        ((1.5, 0.5, 2.5, 1.0), True),  # fully inside
        ((3.5, 2.0, 5.0, 3.0), False),  # outside, near the right edge
        ((-1.0, -1.0, 5.0, -0.5), False),  # below
    ],
)
def test_polygon_hand_cases(seg: tuple[float, ...], expected: bool) -> None:
    assert segment_polygon(*seg, TRI, 0, 3) is expected


coord = st.floats(-1.0, 5.0, allow_nan=False).map(lambda v: round(v, 2))


@settings(max_examples=300, deadline=None)
@given(coord, coord, coord, coord)
def test_rectangle_and_polygon_tests_agree_with_shapely(
    x0: float, y0: float, x1: float, y1: float
) -> None:
    seg = LineString([(x0, y0), (x1, y1)]) if (x0, y0) != (x1, y1) else shapely.Point(x0, y0)
    box, tri = shapely.box(*BOX), ShapelyPolygon(TRI)
    # A segment that only grazes a boundary within rounding (an end exactly on an edge in
    # decimal, as (0.72, 1.08) on y = 1.5 x) is a tie that float arithmetic may call either
    # way: it meets the polygon grown by 1e-9 but not the one shrunk by 1e-9. Away from
    # such ties the exact tests must agree with shapely.
    for poly in (box, tri):
        assume(seg.intersects(poly.buffer(1e-9)) == seg.intersects(poly.buffer(-1e-9)))
    assert liang_barsky(x0, y0, x1, y1, *BOX) == seg.intersects(box)
    assert segment_polygon(x0, y0, x1, y1, TRI, 0, 3) == seg.intersects(tri)


def _arrays() -> ObstacleArrays:
    return ObstacleArrays.from_map(
        WorldMap(
            10.0,
            10.0,
            (Rectangle((1.0, 1.0), (3.0, 2.0)), Polygon(((5.0, 5.0), (7.0, 5.0), (6.0, 7.0)))),
        )
    )


def test_cable_obstacle_contact_and_per_obstacle_hits() -> None:
    o = _arrays()
    free = np.array([[0.0, 5.0], [4.0, 5.0], [4.0, 9.0]])
    assert not cable_obstacle_contact(free, 3, o.rects, o.poly_verts, o.poly_offsets)
    touching = np.array([[0.0, 4.0], [6.0, 4.0], [6.0, 8.0]])  # second segment crosses tri
    assert cable_obstacle_contact(touching, 3, o.rects, o.poly_verts, o.poly_offsets)
    rh, ph = cable_obstacle_hits(touching, 3, o.rects, o.poly_verts, o.poly_offsets)
    assert list(rh) == [False] and list(ph) == [True]
    # only the first n nodes count
    assert not cable_obstacle_contact(touching, 2, o.rects, o.poly_verts, o.poly_offsets)


def test_eq9_excludes_the_last_node_and_includes_the_radius() -> None:
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    # robot at (2, 0.3): only the last node (attachment point) is within 0.5
    assert not cable_robot_contact(nodes, 3, 2.0, 0.3, 0.5)
    # robot centre exactly 0.5 from node 1: Eq. 9 is "≤ r"
    assert cable_robot_contact(nodes, 3, 1.0, 0.5, 0.5)
    assert not cable_robot_contact(nodes, 3, 1.0, 0.51, 0.5)
    # node 0 (the base) counts
    assert cable_robot_contact(nodes, 3, 0.0, -0.4, 0.5)


def test_robot_collision_touching_is_allowed_overlap_is_not() -> None:
    o = _arrays()
    args = (o.rects, o.poly_verts, o.poly_offsets, o.width, o.height)
    assert robot_collision(2.0, 2.5, 0.5, *args) == (False, False)  # touches top edge
    assert robot_collision(2.0, 2.45, 0.5, *args) == (True, False)
    assert robot_collision(6.0, 6.0, 0.5, *args) == (True, False)  # inside the triangle
    assert robot_collision(6.0, 4.5, 0.5, *args) == (False, False)  # touches its base
    assert robot_collision(6.0, 4.6, 0.5, *args) == (True, False)
    assert robot_collision(0.4, 8.0, 0.5, *args) == (False, True)  # crosses the map edge
    assert robot_collision(0.5, 8.0, 0.5, *args) == (False, False)


def test_eq9_can_skip_more_nodes_at_the_robot_end() -> None:
    nodes = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert cable_robot_contact(nodes, 3, 1.0, 0.2, 0.5, 1)
    assert not cable_robot_contact(nodes, 3, 1.0, 0.2, 0.5, 2)  # nodes 1 and 2 skipped
    assert cable_robot_contact(nodes, 3, 0.0, 0.2, 0.5, 2)
