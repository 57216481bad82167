"""The reference path's guide: tracking it with pure pursuit touches nothing, on every map."""

from __future__ import annotations

import dataclasses

import pytest

from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path
from tcfpp_core.maps import list_maps, load_problem
from tcfpp_core.problem import Robot
from tcfpp_core.sim.evaluate import evaluate_path

NAMES = [m.name for m in list_maps()]


@pytest.mark.parametrize("name", NAMES)
def test_tracking_the_guide_gives_no_robot_obstacle_step(name: str) -> None:
    problem = load_problem(name)
    result = compute_reference_path(problem)
    assert result.feasible and result.guide is not None
    assert result.guide[0] == problem.start.xy and result.guide[-1] == problem.goal.xy
    metrics = evaluate_path(problem, result.guide).metrics
    assert metrics.robot_obstacle_steps == 0
    assert metrics.out_of_map_steps == 0
    # the guide is the chosen class, drawn with room to spare
    assert result.h_signature is not None


def test_without_clearance_the_shortest_path_grazes_obstacles() -> None:
    """The check above can fail: the radius-only shortest path of ``dots-1`` (the paper's
    reference path) does touch obstacles when tracked."""
    problem = load_problem("dots-1")
    bare = dataclasses.replace(problem, robot=Robot(problem.robot.radius, 0.0))
    result = compute_reference_path(bare, HomotopyParams(guide_margin=0.0))
    assert result.clearance_kept == 0.0 and result.guide == result.reference_path
    assert evaluate_path(bare, result.reference_path).metrics.robot_obstacle_steps > 0
