"""Validation of the problem model (every bad input) through the Python API.

Every bad input must raise :class:`InvalidProblem` whose ``field`` names the offending
input as a dotted path. The base problem is the contract example of the problem model.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from typing import Any

import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from tcfpp_core.exceptions import InvalidProblem, TcfppError
from tcfpp_core.problem import (
    MAX_OBSTACLES,
    MAX_POLYGON_VERTICES,
    Cable,
    Polygon,
    Pose,
    Problem,
    Rectangle,
    Robot,
    WorldMap,
    problem_from_dict,
    problem_to_dict,
)

CONTRACT: dict[str, Any] = {
    "map": {
        "width": 10.0,
        "height": 10.0,
        "obstacles": [
            {"type": "rectangle", "min": [4.0, 3.5], "max": [6.0, 6.0]},
            {"type": "polygon", "vertices": [[1, 7], [2.5, 7], [1.5, 8.5]]},
        ],
    },
    "robot": {"radius": 0.5},
    "start": {"x": 2.0, "y": 5.0, "theta": 0.0},
    "goal": {"x": 8.0, "y": 5.0},
    "cable": {"base": [1.0, 1.0], "length": 12.0, "nodes": [[1.0, 1.0], [2.0, 5.0]]},
}


def base() -> dict[str, Any]:
    return copy.deepcopy(CONTRACT)


def _set(data: dict[str, Any], path: str, value: Any) -> dict[str, Any]:
    """Set ``data[a][b][0]...`` from a dotted path like ``map.obstacles.0.min``."""
    keys: list[Any] = [int(k) if k.isdigit() else k for k in path.split(".")]
    obj: Any = data
    for k in keys[:-1]:
        obj = obj[k]
    obj[keys[-1]] = value
    return data


def _del(data: dict[str, Any], path: str) -> dict[str, Any]:
    keys: list[Any] = [int(k) if k.isdigit() else k for k in path.split(".")]
    obj: Any = data
    for k in keys[:-1]:
        obj = obj[k]
    del obj[keys[-1]]
    return data


def expect_field(data: object, field: str) -> InvalidProblem:
    with pytest.raises(InvalidProblem) as info:
        problem_from_dict(data)
    assert info.value.field == field, str(info.value)
    assert isinstance(info.value, TcfppError)
    assert isinstance(info.value, ValueError)
    return info.value


# --- the contract example itself ---------------------------------------------------------


def test_contract_example_parses_to_the_expected_objects() -> None:
    p = problem_from_dict(base())
    assert p.map == WorldMap(
        10.0,
        10.0,
        (
            Rectangle((4.0, 3.5), (6.0, 6.0)),
            Polygon(((1.0, 7.0), (2.5, 7.0), (1.5, 8.5))),
        ),
    )
    assert p.start == Pose(2.0, 5.0, 0.0)
    assert p.goal == Pose(8.0, 5.0, 0.0)
    assert p.cable == Cable((1.0, 1.0), 12.0, ((1.0, 1.0), (2.0, 5.0)))
    assert p.robot == Robot(0.5)
    assert p.scenario == 2
    assert p.cable_polyline == ((1.0, 1.0), (2.0, 5.0))
    # rectangle centre; triangle centroid ((1 + 2.5 + 1.5) / 3, (7 + 7 + 8.5) / 3)
    assert p.map.anchors[0] == (5.0, 4.75)
    assert p.map.anchors[1] == pytest.approx((5.0 / 3.0, 7.5))


def test_scenario1_when_nodes_omitted_and_defaults() -> None:
    d = base()
    del d["cable"]["nodes"]
    del d["robot"]
    del d["start"]["theta"]
    p = problem_from_dict(d)
    assert p.scenario == 1
    assert p.cable.nodes is None
    assert p.cable_polyline == ((1.0, 1.0), (2.0, 5.0))
    assert p.robot.radius == 0.5
    assert p.start.theta == 0.0
    assert p.cable.deployed_length(p.start.xy) == pytest.approx(math.hypot(1.0, 4.0))


def test_the_cable_may_give_its_own_link_length() -> None:
    from tcfpp_core.problem import problem_to_dict

    p = problem_from_dict(base())
    assert p.cable.link_length is None
    assert "link_length" not in problem_to_dict(p)["cable"]
    for link in (0.01, 1, 5.0):
        d = _set(base(), "cable.link_length", link)
        p = problem_from_dict(d)
        assert p.cable.link_length == link
        assert problem_to_dict(p)["cable"]["link_length"] == link
        assert problem_from_dict(problem_to_dict(p)) == p
    # null is the same as leaving it out
    assert problem_from_dict(_set(base(), "cable.link_length", None)).cable.link_length is None


def test_non_convex_polygon_anchor_is_inside() -> None:
    # A U whose centroid (x = 1.5) lies in the notch; the anchor must be an interior point.
    d = base()
    d["map"]["obstacles"][1] = {
        "type": "polygon",
        "vertices": [[0, 7], [3, 7], [3, 9], [2, 9], [2, 8], [1, 8], [1, 9], [0, 9]],
    }
    d["start"] = {"x": 2.0, "y": 5.0}
    p = problem_from_dict(d)
    ax, ay = p.map.anchors[1]
    assert p.map.obstacles[1].shape.contains(shapely.Point(ax, ay)), (
        "anchor must lie strictly inside the polygon"
    )


# --- start and goal ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("which", "x", "y"),
    [
        ("start", 5.0, 5.0),  # inside the rectangle
        ("start", 3.7, 5.0),  # centre free, disc overlaps the rectangle
        ("start", 1.6, 7.5),  # inside the triangle
        ("start", -1.0, 5.0),  # outside the map
        ("start", 9.8, 5.0),  # disc crosses the right wall
        ("start", 5.0, 10.0),  # on the top edge
        ("goal", 5.0, 4.0),
        ("goal", 6.3, 4.0),
        ("goal", 11.0, 5.0),
        ("goal", 0.2, 0.2),
    ],
)
def test_start_goal_inside_obstacle_or_outside_map(which: str, x: float, y: float) -> None:
    d = base()
    d[which]["x"], d[which]["y"] = x, y
    if which == "start":
        del d["cable"]["nodes"]  # the cable check comes after; keep it out of the way
    expect_field(d, which)


def test_start_exactly_one_radius_from_obstacle_is_accepted() -> None:
    d = base()
    d["start"]["x"] = 3.5  # rectangle starts at x = 4.0
    del d["cable"]["nodes"]
    assert problem_from_dict(d).start.x == 3.5


# --- numbers ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        ("map.width", 0.0, "map.width"),
        ("map.width", -10.0, "map.width"),
        ("map.height", 0, "map.height"),
        ("robot.radius", 0.0, "robot.radius"),
        ("robot.radius", -0.5, "robot.radius"),
        ("robot.radius", 5.0, "robot.radius"),  # does not fit in a 10 m map
        ("cable.length", 0.0, "cable.length"),
        ("cable.length", -3.0, "cable.length"),
        ("cable.length", 2.0, "cable.length"),  # shorter than the deployed cable (4.12 m)
        ("map.width", math.inf, "map.width"),
        ("map.height", math.nan, "map.height"),
        ("robot.radius", math.inf, "robot.radius"),
        ("cable.length", math.inf, "cable.length"),
        ("cable.length", math.nan, "cable.length"),
        ("cable.link_length", 0.0, "cable.link_length"),
        ("cable.link_length", 0.005, "cable.link_length"),  # below 0.01 m
        ("cable.link_length", 5.5, "cable.link_length"),  # above 5 m
        ("cable.link_length", math.inf, "cable.link_length"),
        ("cable.link_length", "1", "cable.link_length"),
        ("cable.link_length", True, "cable.link_length"),
        ("start.x", math.nan, "start.x"),
        ("start.y", -math.inf, "start.y"),
        ("start.theta", math.nan, "start.theta"),
        ("goal.x", math.inf, "goal.x"),
        ("map.obstacles.0.min", [math.nan, 3.5], "map.obstacles[0].min[0]"),
        ("map.obstacles.0.max", [6.0, math.inf], "map.obstacles[0].max[1]"),
        (
            "map.obstacles.1.vertices",
            [[1, 7], [math.nan, 7], [1.5, 8.5]],
            "map.obstacles[1].vertices[1][0]",
        ),
        ("cable.base", [math.nan, 1.0], "cable.base[0]"),
        ("cable.nodes", [[1.0, 1.0], [math.inf, 5.0]], "cable.nodes[1][0]"),
        ("start.x", "2.0", "start.x"),
        ("start.x", True, "start.x"),
        ("start.x", None, "start.x"),
        ("map.width", [10], "map.width"),
    ],
)
def test_bad_numbers(path: str, value: Any, field: str) -> None:
    expect_field(_set(base(), path, value), field)


# --- obstacles --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("obstacle", "field"),
    [
        ({"type": "rectangle", "min": [6.0, 3.5], "max": [4.0, 6.0]}, "map.obstacles[0].max"),
        ({"type": "rectangle", "min": [4.0, 6.0], "max": [6.0, 3.5]}, "map.obstacles[0].max"),
        ({"type": "rectangle", "min": [4.0, 3.5], "max": [4.0, 6.0]}, "map.obstacles[0].max"),
        ({"type": "rectangle", "min": [4.0, 3.5], "max": [6.0, 3.5]}, "map.obstacles[0].max"),
        ({"type": "rectangle", "min": [4.0, 3.5]}, "map.obstacles[0].max"),
        ({"type": "rectangle", "max": [6.0, 6.0]}, "map.obstacles[0].min"),
        ({"type": "rectangle", "min": [4.0], "max": [6.0, 6.0]}, "map.obstacles[0].min"),
        ({"type": "rectangle", "min": "4,3", "max": [6.0, 6.0]}, "map.obstacles[0].min"),
        ({"min": [4.0, 3.5], "max": [6.0, 6.0]}, "map.obstacles[0].type"),
        ({"type": "circle", "centre": [5, 5]}, "map.obstacles[0].type"),
        ({"type": "rectangle", "min": [4, 3.5], "max": [6, 6], "z": 1}, "map.obstacles[0].z"),
        ({"type": "rectangle", "min": [8.0, 3.5], "max": [10.5, 6.0]}, "map.obstacles[0]"),
        ({"type": "rectangle", "min": [-0.1, 3.5], "max": [1.0, 6.0]}, "map.obstacles[0]"),
        ("rectangle", "map.obstacles[0]"),
    ],
)
def test_bad_rectangles(obstacle: Any, field: str) -> None:
    d = base()
    d["map"]["obstacles"][0] = obstacle
    expect_field(d, field)


@pytest.mark.parametrize(
    ("vertices", "field"),
    [
        # bow tie: edges (1,7)-(2.5,8.5) and (2.5,7)-(1,8.5) cross
        ([[1, 7], [2.5, 8.5], [2.5, 7], [1, 8.5]], "map.obstacles[1].vertices"),
        # all on one line: no area
        ([[1, 7], [2, 7.5], [3, 8]], "map.obstacles[1].vertices"),
        # a ring that touches itself at (2, 8)
        ([[1, 7], [3, 7], [2, 8], [3, 9], [1, 9], [2, 8]], "map.obstacles[1].vertices"),
        ([[1, 7], [2.5, 7]], "map.obstacles[1].vertices"),
        ([[1, 7]] * (MAX_POLYGON_VERTICES + 1), "map.obstacles[1].vertices"),
        ("1,7 2,7 1,8", "map.obstacles[1].vertices"),
        ([[1, 7], [2.5, 7], [1.5]], "map.obstacles[1].vertices[2]"),
    ],
)
def test_bad_polygons(vertices: Any, field: str) -> None:
    d = base()
    d["map"]["obstacles"][1]["vertices"] = vertices
    expect_field(d, field)


def test_polygon_closing_vertex_is_dropped() -> None:
    d = base()
    d["map"]["obstacles"][1]["vertices"] = [[1, 7], [2.5, 7], [1.5, 8.5], [1, 7]]
    p = problem_from_dict(d)
    assert p.map.obstacles[1] == Polygon(((1.0, 7.0), (2.5, 7.0), (1.5, 8.5)))


def test_more_obstacles_than_the_limit() -> None:
    d = base()
    tiny = {"type": "rectangle", "min": [0.0, 0.0], "max": [0.1, 0.1]}
    d["map"]["obstacles"] = [tiny] * (MAX_OBSTACLES + 1)
    err = expect_field(d, "map.obstacles")
    assert str(MAX_OBSTACLES) in err.message
    # the limit is a parameter of problem_from_dict
    d["map"]["obstacles"] = base()["map"]["obstacles"]
    with pytest.raises(InvalidProblem) as info:
        problem_from_dict(d, max_obstacles=1)
    assert info.value.field == "map.obstacles"


def test_exactly_the_limit_is_accepted() -> None:
    # MAX_OBSTACLES 0.1 m squares on a 0.5 m pitch in a 100 m x 100 m world
    obs = [
        {
            "type": "rectangle",
            "min": [20 + 0.5 * (i % 20), 20 + 0.5 * (i // 20)],
            "max": [20.1 + 0.5 * (i % 20), 20.1 + 0.5 * (i // 20)],
        }
        for i in range(MAX_OBSTACLES)
    ]
    d = base()
    d["map"] = {"width": 100.0, "height": 100.0, "obstacles": obs}
    assert len(problem_from_dict(d).map.obstacles) == MAX_OBSTACLES


def test_obstacles_not_a_list() -> None:
    expect_field(_set(base(), "map.obstacles", "none"), "map.obstacles")
    expect_field(_set(base(), "map.obstacles", {"type": "rectangle"}), "map.obstacles")


# --- cable ------------------------------------------------------------------------------


def test_cable_not_starting_at_base() -> None:
    d = base()
    d["cable"]["nodes"] = [[1.5, 1.0], [2.0, 5.0]]
    expect_field(d, "cable.nodes[0]")


def test_cable_not_ending_at_robot() -> None:
    d = base()
    d["cable"]["nodes"] = [[1.0, 1.0], [1.0, 4.0]]  # 1.41 m from the start
    expect_field(d, "cable.nodes[1]")
    d["cable"]["nodes"] = [[1.0, 1.0], [2.0, 3.0], [2.0, 4.49]]  # 0.51 m from the start
    expect_field(d, "cable.nodes[2]")


def test_cable_ending_within_robot_radius_is_accepted() -> None:
    d = base()
    d["cable"]["nodes"] = [[1.0, 1.0], [2.0, 3.0], [2.0, 4.5]]  # exactly 0.5 m
    assert problem_from_dict(d).cable.nodes == ((1.0, 1.0), (2.0, 3.0), (2.0, 4.5))


def test_deployed_cable_crossing_an_obstacle() -> None:
    d = base()
    # (1,1) -> (7,1) -> (7,5) -> (2,5): the last segment runs through the rectangle
    d["cable"]["nodes"] = [[1.0, 1.0], [7.0, 1.0], [7.0, 5.0], [2.0, 5.0]]
    err = expect_field(d, "cable.nodes")
    assert "obstacle 1" in err.message


def test_straight_scenario1_cable_crossing_an_obstacle() -> None:
    d = base()
    del d["cable"]["nodes"]
    d["cable"]["base"] = [5.0, 1.0]
    d["start"] = {"x": 5.0, "y": 7.0}  # base -> start passes through the rectangle
    err = expect_field(d, "cable.base")
    assert "obstacle 1" in err.message


def test_cable_lying_along_an_edge_or_touching_a_corner_is_accepted() -> None:
    d = base()
    d["start"] = {"x": 6.5, "y": 5.0}
    # up the rectangle's bottom edge from its lower-left corner, then up its right edge
    d["cable"]["nodes"] = [[1.0, 1.0], [4.0, 3.5], [6.0, 3.5], [6.0, 5.0], [6.5, 5.0]]
    p = problem_from_dict(d)
    assert p.cable.nodes is not None and len(p.cable.nodes) == 5


@pytest.mark.parametrize(
    ("cable", "field"),
    [
        ({"base": [-1.0, 1.0], "length": 12.0}, "cable.base"),
        ({"base": [5.0, 4.0], "length": 12.0}, "cable.base"),  # inside the rectangle
        ({"base": [1.0], "length": 12.0}, "cable.base"),
        ({"length": 12.0}, "cable.base"),
        ({"base": [1.0, 1.0]}, "cable.length"),
        ({"base": [1.0, 1.0], "length": 12.0, "nodes": [[1.0, 1.0]]}, "cable.nodes"),
        ({"base": [1.0, 1.0], "length": 12.0, "nodes": "1,1 2,5"}, "cable.nodes"),
        (
            {"base": [1.0, 1.0], "length": 12.0, "nodes": [[1.0, 1.0], [1.0, 12.0], [2.0, 5.0]]},
            "cable.nodes[1]",
        ),
        ({"base": [1.0, 1.0], "length": 12.0, "colour": "red"}, "cable.colour"),
        ([1.0, 1.0], "cable"),
    ],
)
def test_bad_cables(cable: Any, field: str) -> None:
    d = base()
    d["cable"] = cable
    expect_field(d, field)


# --- missing fields, wrong shapes -------------------------------------------------------


@pytest.mark.parametrize(
    ("path", "field"),
    [
        ("map", "map"),
        ("start", "start"),
        ("goal", "goal"),
        ("cable", "cable"),
        ("map.width", "map.width"),
        ("map.height", "map.height"),
        ("start.x", "start.x"),
        ("start.y", "start.y"),
        ("goal.x", "goal.x"),
        ("goal.y", "goal.y"),
        ("cable.base", "cable.base"),
        ("cable.length", "cable.length"),
        ("map.obstacles.0.type", "map.obstacles[0].type"),
        ("map.obstacles.1.vertices", "map.obstacles[1].vertices"),
    ],
)
def test_missing_fields(path: str, field: str) -> None:
    expect_field(_del(base(), path), field)


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ([], "problem"),
        ("problem", "problem"),
        (None, "problem"),
        (42, "problem"),
        ({**CONTRACT, "extra": 1}, "extra"),
        ({**CONTRACT, "map": [10, 10]}, "map"),
        ({**CONTRACT, "start": [2.0, 5.0]}, "start"),
        ({**CONTRACT, "robot": 0.5}, "robot"),
        ({**CONTRACT, "robot": {"radius": 0.5, "speed": 1}}, "robot.speed"),
        ({**CONTRACT, "goal": {"x": 8.0, "y": 5.0, "z": 0.0}}, "goal.z"),
        ({**CONTRACT, "map": {**CONTRACT["map"], "depth": 3}}, "map.depth"),
        ({**CONTRACT, "name": 3}, "name"),
        ({**CONTRACT, "description": ["x"]}, "description"),
    ],
)
def test_wrong_shapes(data: Any, field: str) -> None:
    expect_field(copy.deepcopy(data), field)


def test_error_message_names_the_field() -> None:
    d = base()
    d["map"]["obstacles"][0]["max"] = [3.0, 6.0]
    err = expect_field(d, "map.obstacles[0].max")
    assert str(err).startswith("map.obstacles[0].max: ")


# --- round trip -------------------------------------------------------------------------


def test_round_trip_contract_both_scenarios() -> None:
    for scenario2 in (True, False):
        d = base()
        if not scenario2:
            del d["cable"]["nodes"]
        d["name"], d["description"] = "contract", "the contract example"
        p = problem_from_dict(d)
        assert problem_from_dict(problem_to_dict(p)) == p
        # and through JSON text
        assert problem_from_dict(json.loads(json.dumps(problem_to_dict(p)))) == p


def test_round_trip_keeps_goal_heading() -> None:
    d = base()
    d["goal"]["theta"] = 1.25
    p = problem_from_dict(d)
    assert p.goal.theta == 1.25
    assert problem_from_dict(problem_to_dict(p)) == p


_coord = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)


@st.composite
def problems(draw: st.DrawFn) -> Problem:
    """Random valid problems: obstacles in disjoint cells of a 4 x 4 grid of 5 m cells.

    Cell 0 holds the base and the start, cell 15 the goal; every other cell may hold one
    rectangle or triangle inside its middle 3 m, so nothing overlaps and start, goal and the
    straight cable stay clear.
    """
    obstacles: list[dict[str, Any]] = []
    for cell in range(1, 15):
        kind = draw(st.sampled_from(["none", "rectangle", "polygon"]))
        ox, oy = 5.0 * (cell % 4) + 1.0, 5.0 * (cell // 4) + 1.0
        if kind == "rectangle":
            x0, y0 = ox + 1.5 * draw(_coord), oy + 1.5 * draw(_coord)
            w, h = 0.1 + 1.4 * draw(_coord), 0.1 + 1.4 * draw(_coord)
            obstacles.append({"type": "rectangle", "min": [x0, y0], "max": [x0 + w, y0 + h]})
        elif kind == "polygon":
            obstacles.append(
                {
                    "type": "polygon",
                    "vertices": [
                        [ox, oy],
                        [ox + 1.0 + 2.0 * draw(_coord), oy],
                        [ox + 3.0 * draw(_coord), oy + 1.0 + 2.0 * draw(_coord)],
                    ],
                }
            )
    radius = 0.1 + 0.5 * draw(_coord)
    start = {"x": 1.0 + 3.0 * draw(_coord), "y": 1.0 + 3.0 * draw(_coord)}
    if draw(st.booleans()):
        start["theta"] = draw(st.floats(-math.pi, math.pi, allow_nan=False))
    goal: dict[str, Any] = {"x": 16.0 + 3.0 * draw(_coord), "y": 16.0 + 3.0 * draw(_coord)}
    if draw(st.booleans()):
        goal["theta"] = draw(st.floats(-math.pi, math.pi, allow_nan=False))
    bx, by = 0.5 + 4.0 * draw(_coord), 0.5 + 4.0 * draw(_coord)
    cable: dict[str, Any] = {"base": [bx, by], "length": 10.0 + 20.0 * draw(_coord)}
    if draw(st.booleans()):
        # a deployed cable wandering inside cell 0, ending at the robot
        mids = draw(st.lists(st.tuples(_coord, _coord), max_size=5))
        cable["nodes"] = (
            [[bx, by]]
            + [[0.5 + 4.0 * a, 0.5 + 4.0 * b] for a, b in mids]
            + [[start["x"], start["y"]]]
        )
    data = {
        "map": {"width": 20.0, "height": 20.0, "obstacles": obstacles},
        "robot": {"radius": radius},
        "start": start,
        "goal": goal,
        "cable": cable,
    }
    pts = cable.get("nodes", [[bx, by], [start["x"], start["y"]]])
    deployed = sum(math.dist(a, b) for a, b in itertools.pairwise(pts))
    cable["length"] += deployed  # never shorter than the deployed cable
    if draw(st.booleans()):
        data["name"] = draw(st.text(max_size=10))
    return problem_from_dict(data)


@settings(max_examples=60, deadline=None)
@given(problems())
def test_round_trip_property(p: Problem) -> None:
    d = problem_to_dict(p)
    assert problem_from_dict(d) == p
    assert problem_from_dict(json.loads(json.dumps(d, allow_nan=False))) == p


def test_integer_beyond_float_range_is_rejected_not_crashing() -> None:
    # json.loads turns a long digit string into a Python int; float() of it overflows
    expect_field(_set(base(), "map.width", 10**400), "map.width")
    expect_field(_set(base(), "cable.base", [1, -(10**400)]), "cable.base[1]")


# --- fuzzing: any JSON value anywhere gives a Problem or an InvalidProblem --------------


def _paths(obj: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            out += _paths(v, (*prefix, i))
    return out


_PATHS = _paths(CONTRACT)

_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(min_value=-(10**400), max_value=10**400)
    | st.floats()  # includes nan and +-inf, which Python's json reads from NaN/Infinity
    | st.text(max_size=5),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.sampled_from(["x", "y", "min", "max", "type", "q"]), inner, max_size=3)
    ),
    max_leaves=8,
)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(_PATHS), _json, st.booleans())
def test_fuzzed_problem_never_raises_anything_else(
    where: tuple[Any, ...], value: Any, delete: bool
) -> None:
    d = base()
    obj: Any = d
    for k in where[:-1]:
        obj = obj[k]
    if delete:
        del obj[where[-1]]
    else:
        obj[where[-1]] = value
    try:
        p = problem_from_dict(d)
    except InvalidProblem as exc:
        assert exc.field, "every rejection names a field"
        assert "\n" not in str(exc)
    else:
        assert problem_from_dict(problem_to_dict(p)) == p
