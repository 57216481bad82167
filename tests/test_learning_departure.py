"""The departure shortcut: a plan's start straightened only when tracking shows fewer contacts."""

from __future__ import annotations

import math

import pytest

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.learning.departure import contact_steps, departure_variant, shortcut_departure
from tcfpp_core.learning.params import FastParams
from tcfpp_core.learning.rollout import PlannedPath
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Problem, problem_from_dict
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.params import DEFAULT_SIM
from tests.bench_helpers import run_benchmark

DISTANCES = FastParams().departure_distances


def _planned(problem: Problem, path: list[tuple[float, float]]) -> PlannedPath:
    pts = tuple(path)
    return PlannedPath(
        path=pts,
        raw_path=pts,
        reached_goal=True,
        collision=False,
        steps=len(pts),
        termination="goal",
        h_signature=h_signature(pts, problem.map.anchors),
    )


def test_the_variant_joins_the_start_to_the_point_at_that_arc_length() -> None:
    path = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0)]
    assert departure_variant(path, 3.0) == ((0.0, 0.0), (2.0, 1.0), (2.0, 2.0))
    assert departure_variant(path, 1.0) == ((0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 2.0))
    assert departure_variant(path, 0.0) is None and departure_variant(path, 4.0) is None


def test_the_preset_tries_every_half_metre_up_to_five_and_zero_turns_it_off() -> None:
    assert FastParams().departure_distances == tuple(0.5 * k for k in range(1, 11))
    assert FastParams(departure_max=0.0).departure_distances == ()
    assert FastParams(departure_max=1.2, departure_step=0.4).departure_distances == (
        0.4,
        0.8,
        1.2,
    )
    with pytest.raises(InvalidOption) as e:
        FastParams(departure_max=-1.0)
    assert e.value.field == "fast.departure_max"
    with pytest.raises(InvalidOption) as e:
        FastParams(departure_step=0.0)
    assert e.value.field == "fast.departure_step"


# A Scenario 2 leg whose robot starts on its deployed cable, and a plan that leaves the
# start along a direction that keeps the robot over the cable one step longer than a
# straighter one (the shape of a learned plan on this leg).
S2 = "dots-8-s2"
S2_PLAN = [
    (10.71, 13.27),
    (9.0, 11.0),
    (8.55, 10.55),
    (6.25, 8.35),
    (6.15, 8.25),
    (3.95, 5.95),
    (1.25, 4.75),
]


def test_a_straighter_departure_is_taken_when_tracking_shows_fewer_contact_steps() -> None:
    problem = load_problem(S2)
    plan = _planned(problem, [problem.start.xy, *S2_PLAN[1:]])
    before = evaluate_path(problem, plan.path).metrics
    assert before.reached_goal and before.n_cr_steps > 0
    out, metrics, s = shortcut_departure(problem, plan, before, DEFAULT_SIM, DISTANCES)
    assert s in DISTANCES and s > math.dist(plan.path[0], plan.path[1])
    # tracked again here, independently: the goal, fewer contact steps, the same class
    again = evaluate_path(problem, out.path).metrics
    assert again == metrics and again.reached_goal
    assert contact_steps(again) < contact_steps(before)
    assert h_signature(out.path, problem.map.anchors) == plan.h_signature
    # the start, then the point at arc length s, then the plan's own vertices beyond it
    assert out.path[0] == plan.path[0] and out.path[1] != plan.path[1]
    assert out.path[2:] == tuple(p for p in plan.path if p in out.path[2:])
    assert out.path[-1] == plan.path[-1] and out.raw_path == plan.raw_path


def test_no_distances_or_no_contacts_leave_the_plan_as_it_is() -> None:
    problem = load_problem(S2)
    plan = _planned(problem, [problem.start.xy, *S2_PLAN[1:]])
    before = evaluate_path(problem, plan.path).metrics
    assert shortcut_departure(problem, plan, before, DEFAULT_SIM, ()) == (plan, before, 0.0)
    room = problem_from_dict(
        {
            "map": {"width": 6, "height": 4, "obstacles": []},
            "start": {"x": 1, "y": 1, "theta": 0},
            "goal": {"x": 5, "y": 3},
            "cable": {"base": [0.5, 1.0], "length": 12},
        }
    )
    free = _planned(room, [(1.0, 1.0), (3.0, 1.0), (5.0, 3.0)])
    m = evaluate_path(room, free.path).metrics
    assert contact_steps(m) == 0
    assert shortcut_departure(room, free, m, DEFAULT_SIM, DISTANCES) == (free, m, 0.0)


def test_a_policy_stored_before_the_shortcut_replays_without_it() -> None:
    from tcfpp_core.learning.pipeline import stored_pipeline_params
    from tcfpp_core.learning.presets import PRESETS

    now = PRESETS["fast"].to_dict()
    assert stored_pipeline_params(now) == PRESETS["fast"]  # recorded: kept as it is
    kept = {k: v for k, v in now["fast"].items() if not k.startswith("departure")}
    before = {**now, "fast": kept}
    old = stored_pipeline_params(before)
    assert old.fast is not None and old.fast.departure_distances == ()
    assert old.fast.check_interval == PRESETS["fast"].fast.check_interval  # the rest as stored
    # settings without the fast preset are untouched
    table1 = PRESETS["table1"].to_dict()
    assert stored_pipeline_params(table1) == PRESETS["table1"]


@pytest.mark.parametrize(
    ("args", "named"),
    [(("--collections", "nope"), "--collections"), (("--runs", "/nonexistent.jsonl"), "--runs")],
)
def test_the_guide_departure_benchmark_refuses_bad_input_by_name(
    args: tuple[str, ...], named: str
) -> None:
    done = run_benchmark("guide_departure", *args)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0]
    assert done.stdout == ""
