"""Scenario 2 generation: settled cables, the bundled files, reproducibility."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from tcfpp_core.maps import list_maps, load_map_dict, load_problem
from tcfpp_core.problem import Polygon, Rectangle, Robot, WorldMap, problem_from_dict
from tcfpp_core.sim.simulator import attach_point
from tools.mapgen.scenario2 import SCENARIO2_SOURCES, main, settle_cable

WMAP = WorldMap(
    10.0, 10.0, (Rectangle((4.0, 4.0), (6.0, 6.0)), Polygon(((7.0, 1.0), (9.0, 1.0), (8.0, 3.0))))
)


def _valid(nodes: tuple[tuple[float, float], ...], length: float = 30.0) -> None:
    start = nodes[-1]
    problem_from_dict(
        {
            "map": {
                "width": 10.0,
                "height": 10.0,
                "obstacles": [
                    {"type": "rectangle", "min": [4.0, 4.0], "max": [6.0, 6.0]},
                    {"type": "polygon", "vertices": [[7.0, 1.0], [9.0, 1.0], [8.0, 3.0]]},
                ],
            },
            "start": {"x": start[0], "y": start[1]},
            "goal": {"x": 1.0, "y": 9.0},
            "cable": {"base": list(nodes[0]), "length": length, "nodes": [list(p) for p in nodes]},
        }
    )


@pytest.mark.parametrize(
    "cable",
    [
        [(1.0, 5.0), (9.0, 5.0)],  # straight through the box
        [(1.0, 5.0), (5.0, 5.5), (9.0, 5.0)],  # a node inside the box
        [(1.0, 1.0), (9.5, 2.0)],  # through the triangle
        [(3.0, 3.0), (7.0, 7.0)],  # corner to corner of the box
    ],
)
def test_settled_cable_is_accepted_and_keeps_its_ends(cable: list[tuple[float, float]]) -> None:
    with pytest.raises(Exception, match="crosses obstacle"):
        _valid(tuple(cable))
    settled = settle_cable(WMAP, cable)
    assert settled[0] == cable[0] and settled[-1] == cable[-1]
    _valid(settled)
    # the detour hugs the obstacle: no longer than going round its bounding box
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(settled))
    assert length < sum(math.dist(a, b) for a, b in itertools.pairwise(cable)) + 4.1


def test_a_free_cable_is_unchanged() -> None:
    cable = ((1.0, 1.0), (1.0, 9.0), (3.0, 9.0))
    assert settle_cable(WMAP, cable) == cable


def test_bundled_scenario2_problems_are_valid_and_listed() -> None:
    listed = {m.name: m for m in list_maps()}
    for src in SCENARIO2_SOURCES:
        name = f"{src}-s2"
        assert listed[name].scenario == 2
        p = load_problem(name)
        p1 = load_problem(src)
        assert p.map == p1.map and p.cable.base == p1.cable.base
        assert p.cable.length == p1.cable.length
        nodes = p.cable.nodes
        assert nodes is not None and nodes[0] == p.cable.base
        # the cable ends at the robot's rear (its attachment point)
        ax, ay = attach_point(p.start.x, p.start.y, p.start.theta, p.robot.radius)
        assert math.dist(nodes[-1], (ax, ay)) < 1e-5
        assert load_map_dict(name)["name"] == name


@pytest.mark.parametrize("src", SCENARIO2_SOURCES)
def test_bundled_scenario2_legs_follow_the_next_goal_rule(src: str) -> None:
    """The rule of the module doc, checked on the files (the generator itself is slow, and
    its check of the route against the cable, made before the robot turns, is covered by
    the reproduction test below)."""
    from shapely.geometry import LineString
    from shapely.geometry import Point as P

    from tcfpp_core.homotopy import compute_reference_path
    from tcfpp_core.learning.guide import guide_path
    from tcfpp_core.sim.evaluate import evaluate_path

    p = load_problem(f"{src}-s2")
    r = p.robot.radius
    goal = P(p.goal.xy)
    assert p.cable.nodes is not None
    cable = LineString(p.cable.nodes)
    assert min(p.goal.x, p.goal.y, p.map.width - p.goal.x, p.map.height - p.goal.y) >= r + 0.5
    assert all(s.distance(goal) >= r + 0.1 for s in p.map.shapes)
    assert cable.distance(goal) >= r + 2.0
    # the rule is stated on the paper's reference path (radius only, no clearance margin)
    bare = dataclasses.replace(p, robot=Robot(r, 0.0))
    ref = compute_reference_path(bare)
    assert ref.feasible and ref.reference_path is not None and ref.h_signature is not None
    route = LineString(ref.reference_path)
    # the robot faces the route: heading within one turn step of the point 1 m along it
    ahead = route.interpolate(1.0)
    bearing = math.atan2(ahead.y - p.start.y, ahead.x - p.start.x)
    assert abs(math.remainder(bearing - p.start.theta, 2 * math.pi)) <= 0.1 + 0.05
    # tracking the training guide in the simulator reaches the goal (the cable's length
    # does not stop the robot)
    guide = guide_path(p, ref.h_signature, ref.reference_path)
    assert evaluate_path(p, guide).metrics.reached_goal


@pytest.mark.slow
def test_generator_reproduces_the_bundled_files() -> None:
    # Depends on the reference-path, guide and simulator code too: after changing any of
    # them, regenerate the files. About 3 minutes, so it is in the slow set.
    assert main(["--check"]) == 0, "stale: run python -m tools.mapgen.scenario2"


def test_an_unknown_way_of_laying_the_cable_is_refused_by_name() -> None:
    from tcfpp_core.exceptions import InvalidProblem
    from tools.mapgen.scenario2 import build_scenario2

    with pytest.raises(InvalidProblem) as err:
        build_scenario2("dots-1", first_leg="taut", limit=1)
    assert err.value.field == "first_leg"


def test_a_cable_cut_to_the_taut_length_is_shorter_and_still_fits() -> None:
    """``cable_slack``: a leg's cable is cut to that many times the taut length its
    reference class needs at the goal (never below the deployed length), and the same
    class stays feasible with it."""
    from tcfpp_core.homotopy import compute_reference_path
    from tcfpp_core.problem import problem_to_dict
    from tools.mapgen.scenario2 import _shortened

    leg = load_problem("dots-5-s2")
    bare = dataclasses.replace(leg, robot=Robot(leg.robot.radius, 0.0))
    before = compute_reference_path(bare)
    assert before.feasible and before.required_cable_length is not None
    need = before.required_cable_length
    length = _shortened(leg, 1.02, need)
    assert need < length <= 1.02 * need + 0.1 < leg.cable.length
    data = problem_to_dict(bare)
    data["cable"]["length"] = length
    after = compute_reference_path(problem_from_dict(data))
    assert after.feasible and after.h_signature == before.h_signature


@pytest.mark.parametrize(
    ("option", "value", "rule"),
    [
        *(("--cable-slack", v, ">= 1") for v in ("0.9", "nan", "lots")),
        *(("--link", v, "> 0") for v in ("0", "-1", "inf", "short")),
    ],
)
def test_the_survey_refuses_a_number_out_of_range_by_name(
    option: str, value: str, rule: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from tools.mapgen.heldout import main as heldout_main

    with pytest.raises(SystemExit) as done:
        heldout_main(["--survey", "11", option, value])
    assert done.value.code == 2
    assert f"{option}: must be a finite number {rule}" in capsys.readouterr().err
