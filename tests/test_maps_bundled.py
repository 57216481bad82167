"""The bundled maps and the ``tcfpp_core.maps`` API."""

from __future__ import annotations

import itertools
import json
import math
from importlib import resources

import numpy as np
import pytest
import shapely

from tcfpp_core.exceptions import InvalidOption, TcfppError
from tcfpp_core.maps import FAMILIES, MapInfo, list_maps, load_map_dict, load_problem
from tcfpp_core.problem import Problem, problem_from_dict, problem_to_dict
from tcfpp_core.sim.simulator import TetheredSim, attach_point
from tools.mapgen.scenario1 import _start_heading, build_all

SCENARIO1 = [f"{fam}-{i}" for fam in FAMILIES for i in range(1, 6)]


def _heldout() -> set[str]:
    """Names of the held-out problems (``data/heldout/``, their own generator and tests)."""
    folder = resources.files("tcfpp_core.maps").joinpath("data", "heldout")
    if not folder.is_dir():
        return set()
    return {e.name[:-5] for e in folder.iterdir() if e.name.endswith(".json")}


def test_fifteen_scenario1_maps_in_paper_order() -> None:
    infos = [i for i in list_maps() if i.scenario == 1 and i.name not in _heldout()]
    assert [i.name for i in infos] == SCENARIO1
    assert [i.family for i in infos] == [n.rsplit("-", 1)[0] for n in SCENARIO1]
    assert all(i.description for i in infos)


def test_map_info_is_frozen() -> None:
    info = list_maps()[0]
    assert isinstance(info, MapInfo)
    with pytest.raises(AttributeError):
        info.name = "x"  # type: ignore[misc]
    assert info.to_dict() == {
        "name": "dots-1",
        "family": "dots",
        "scenario": 1,
        "description": info.description,
    }


def test_scenario2_files_are_listed_with_their_family() -> None:
    s2 = [i for i in list_maps() if i.scenario == 2 and i.name not in _heldout()]
    folder = resources.files("tcfpp_core.maps").joinpath("data", "scenario2")
    on_disk = (
        sorted(e.name[:-5] for e in folder.iterdir() if e.name.endswith(".json"))
        if folder.is_dir()
        else []
    )
    assert sorted(i.name for i in s2) == on_disk
    for info in s2:
        assert info.name.endswith("-s2")
        assert info.family in FAMILIES
        assert load_problem(info.name).scenario == 2


@pytest.mark.parametrize("name", SCENARIO1)
def test_bundled_map_is_a_sensible_problem(name: str) -> None:
    data = load_map_dict(name)
    p = load_problem(name)
    assert isinstance(p, Problem)
    assert p.name == name
    assert p.scenario == 1 and "nodes" not in data["cable"]
    assert (p.map.width, p.map.height) == (15.0, 15.0)
    assert p.robot.radius == 0.5
    family = name.rsplit("-", 1)[0]
    n = len(p.map.obstacles)
    if family == "dots":
        assert 9 <= n <= 20
        # small squares, 0.75 - 1.35 m
        for ob in p.map.obstacles:
            w, h = ob.max[0] - ob.min[0], ob.max[1] - ob.min[1]  # type: ignore[union-attr]
            assert w == pytest.approx(h, abs=3e-3) and 0.75 - 3e-3 <= w <= 1.35 + 3e-3
        # every gap leaves the 1 m robot at least 0.95 m to spare
        shapes = p.map.shapes
        gaps = [a.distance(b) for i, a in enumerate(shapes) for b in shapes[i + 1 :]]
        assert min(gaps) >= 1.95 - 1e-6
    elif family == "two-bars":
        assert n == 2
        # the two bars touch opposite walls and leave one passage 1.95 - 2.4 m wide
        a, b = p.map.shapes
        assert 1.95 - 1e-6 <= a.distance(b) <= 2.4 + 1e-6
    else:
        assert n >= 5
        kinds = {type(o).__name__ for o in p.map.obstacles}
        assert kinds == {"Rectangle", "Polygon"}
    # the goal is several metres away and not in line of sight of the start
    assert math.dist(p.start.xy, p.goal.xy) >= 7.5
    sight = shapely.LineString([p.start.xy, p.goal.xy]).buffer(p.robot.radius)
    assert any(sight.intersects(s) for s in p.map.shapes)
    # the base is near the start (the straight cable was checked by problem_from_dict)
    assert math.dist(p.cable.base, p.start.xy) <= 3.75
    assert 18.0 <= p.cable.length <= 27.0


@pytest.mark.parametrize("name", SCENARIO1)
def test_bundled_map_starts_with_the_cable_clear_of_the_robot(name: str) -> None:
    # The straight initial cable base -> attachment point must not pass under the robot:
    # otherwise Eq. 9 counts a contact for every method before any planning (dots-3 and
    # complex-1 did, with the start facing the goal).
    p = load_problem(name)
    flags = TetheredSim(p).contacts()
    assert not flags.cable_robot
    centre = shapely.Point(p.start.xy)
    att = attach_point(p.start.x, p.start.y, p.start.theta, p.robot.radius)
    assert shapely.LineString([p.cable.base, att]).distance(centre) >= p.robot.radius - 1e-6


@pytest.mark.parametrize(
    ("start", "goal", "base"),
    [
        ((1.0, 1.0), (8.5, 9.0), (2.5, 0.5)),  # dots-3: facing the goal puts the cable under
        ((1.0, 5.3), (9.0, 8.5), (0.5, 6.5)),  # complex-1: likewise
        ((1.0, 1.0), (9.0, 9.0), (0.5, 0.0)),  # base behind: the goal heading is kept
        ((5.0, 5.0), (9.0, 5.0), (9.0, 5.2)),  # base straight ahead: turned by over 90 deg
    ],
)
def test_start_heading_faces_the_goal_unless_the_cable_would_lie_under_the_robot(
    start: tuple[float, float], goal: tuple[float, float], base: tuple[float, float]
) -> None:
    r = 0.5 / 1.5
    theta = _start_heading(start, goal, base, r)
    to_goal = math.atan2(goal[1] - start[1], goal[0] - start[0])
    c, b = np.asarray(start), np.asarray(base)
    h = np.array([math.cos(theta), math.sin(theta)])
    clear = float((c - b) @ h)
    h_goal = np.array([math.cos(to_goal), math.sin(to_goal)])
    if float((c - b) @ h_goal) >= r:
        assert theta == pytest.approx(to_goal)
    else:
        # the nearest admissible heading, just inside the limit
        assert r < clear < r + 0.05 * math.dist(start, base)
        off = abs(math.remainder(theta - to_goal, math.tau))
        for other in np.linspace(-math.pi, math.pi, 721):
            hh = np.array([math.cos(other), math.sin(other)])
            if float((c - b) @ hh) >= r:
                assert abs(math.remainder(other - to_goal, math.tau)) >= off - 0.051


def test_complex_family_has_triangles_pentagons_and_non_convex_polygons() -> None:
    counts = {"triangle": 0, "pentagon": 0, "non-convex": 0}
    for i in range(1, 6):
        for ob in load_problem(f"complex-{i}").map.obstacles:
            if type(ob).__name__ != "Polygon":
                continue
            shape = ob.shape
            if len(ob.vertices) == 3:
                counts["triangle"] += 1
            if len(ob.vertices) == 5:
                counts["pentagon"] += 1
            if shape.convex_hull.area > shape.area + 1e-9:
                counts["non-convex"] += 1
    assert all(v >= 3 for v in counts.values()), counts


def test_committed_files_match_the_generator() -> None:
    built = {m["name"]: m for m in build_all()}
    assert sorted(built) == sorted(SCENARIO1)
    for name, data in built.items():
        assert load_map_dict(name) == json.loads(json.dumps(data))


@pytest.mark.parametrize("name", SCENARIO1)
def test_round_trip(name: str) -> None:
    p = load_problem(name)
    assert problem_from_dict(problem_to_dict(p)) == p


def test_load_map_dict_returns_a_fresh_copy() -> None:
    d = load_map_dict("dots-1")
    d["map"]["obstacles"].clear()
    assert len(load_map_dict("dots-1")["map"]["obstacles"]) == 9


@pytest.mark.parametrize("name", ["dots-0", "dots-99", "nope", "", "../problem", "DOTS-1"])
def test_unknown_name(name: str) -> None:
    for fn in (load_map_dict, load_problem):
        with pytest.raises(InvalidOption) as info:
            fn(name)
        assert info.value.field == "name"
        assert isinstance(info.value, TcfppError)


@pytest.mark.parametrize("name", SCENARIO1)
def test_bundled_map_goal_is_reachable_with_its_cable(name: str) -> None:
    # Algorithm 2 (``tcfpp_core.homotopy``) is the judge of "a sensible problem":
    # a feasible reference path exists, longer than the straight start-goal segment
    # (obstacles are in the way) and within the cable length.
    reference = pytest.importorskip("tcfpp_core.homotopy.reference")
    p = load_problem(name)
    result = reference.compute_reference_path(p)
    assert result.feasible, name
    path = result.reference_path
    assert path is not None
    assert path[0] == pytest.approx(p.start.xy) and path[-1] == pytest.approx(p.goal.xy)
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(path))
    assert math.dist(p.start.xy, p.goal.xy) + 0.05 < length < p.cable.length
