"""Algorithm 2 (reference path under the cable constraint) and the Yen comparison mode."""

from __future__ import annotations

import itertools
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from cli.main import main
from tcfpp_core.exceptions import InvalidOption, InvalidProblem, NoPath
from tcfpp_core.geometry.clearance import path_clearance
from tcfpp_core.homotopy.reference import (
    HomotopyParams,
    ReferencePathResult,
    compute_reference_path,
)
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.homotopy.yen import enum_all_h_signatures, grid_space
from tcfpp_core.problem import Problem, problem_from_dict, problem_to_dict

ROOT = Path(__file__).resolve().parents[1]


def _problem(**cable: object) -> dict:
    return {
        "map": {
            "width": 10.0,
            "height": 10.0,
            "obstacles": [{"type": "rectangle", "min": [4.0, 4.0], "max": [6.0, 6.0]}],
        },
        "robot": {"radius": 0.5},
        "start": {"x": 8.0, "y": 5.0, "theta": 0.0},
        "goal": {"x": 2.0, "y": 3.0},
        "cable": {"base": [2.0, 5.0], **cable},
    }


# The cable runs from the base over the obstacle to the robot: h(c_cur) = [o1].
WOUND = [[2.0, 5.0], [3.5, 7.0], [6.5, 7.0], [8.0, 5.0]]  # 8.0 m deployed


def _check_path(problem: Problem, result: ReferencePathResult) -> None:
    path = result.reference_path
    assert path is not None
    assert path[0] == problem.start.xy and path[-1] == problem.goal.xy
    assert path_clearance(problem.map, path) >= problem.robot.radius - 1e-6
    assert h_signature(path, problem.map.anchors) == result.h_signature
    length = sum(math.dist(a, b) for a, b in itertools.pairwise(path))
    assert result.length == pytest.approx(length, abs=1e-9)


def test_figure_3_walk_through() -> None:
    problem = problem_from_dict(_problem(length=9.0, nodes=WOUND))
    result = compute_reference_path(problem)
    assert result.current_cable_h_signature == (1,)
    # Taut current cable: base -> corner (4,6) -> corner (6,6) -> start, on the raw obstacle.
    assert result.current_cable_taut_length == pytest.approx(2 * math.sqrt(5) + 2, abs=1e-9)
    first, second = result.candidates
    # γ1 passes below the obstacle: h = [], the cable would be [o1] ◇ [] = [o1], wound
    # round the obstacle: base -> (4,6) -> (6,6) -> (6,4) -> goal (passing below (4,4)).
    assert first.h_signature == ()
    assert first.cable_h_signature == (1,)
    assert first.required_cable_length == pytest.approx(math.sqrt(5) + 4 + math.sqrt(17), abs=1e-9)
    assert not first.feasible
    # γ3 goes back over the obstacle: h = [-o1], [o1] ◇ [-o1] = [], a straight 2 m cable.
    assert second.h_signature == (-1,)
    assert second.cable_h_signature == ()
    assert second.required_cable_length == pytest.approx(2.0, abs=1e-9)
    assert second.feasible
    assert first.length < second.length
    assert result.feasible and result.h_signature == (-1,)
    assert result.cable_h_signature == () and result.required_cable_length == pytest.approx(2.0)
    _check_path(problem, result)


def test_long_enough_cable_takes_the_shortest_class() -> None:
    problem = problem_from_dict(_problem(length=11.0, nodes=WOUND))
    result = compute_reference_path(problem)
    assert result.h_signature == () and len(result.candidates) == 1
    _check_path(problem, result)


def test_cable_attached_within_the_robot_radius() -> None:
    nodes = [*WOUND[:-1], [8.0, 5.4]]
    result = compute_reference_path(problem_from_dict(_problem(length=9.0, nodes=nodes)))
    assert result.current_cable_h_signature == (1,)
    assert result.h_signature == (-1,)


def test_scenario_1_cable_is_the_straight_segment() -> None:
    data = _problem(length=12.0)
    data["start"] = {"x": 2.0, "y": 8.0}
    data["goal"] = {"x": 8.0, "y": 8.0}
    data["cable"]["base"] = [5.0, 9.5]  # right above the obstacle: the straight cable
    result = compute_reference_path(problem_from_dict(data))  # crosses ray 1 moving -x
    assert result.current_cable_h_signature == (-1,)
    assert result.current_cable_taut_length == pytest.approx(math.hypot(3.0, 1.5))
    assert result.h_signature == (1,) and result.cable_h_signature == ()
    _check_path(problem_from_dict(data), result)


def test_infeasible_goal_gets_the_papers_advice() -> None:
    data = _problem(length=3.0)
    data["start"] = {"x": 2.0, "y": 2.0}
    data["goal"] = {"x": 8.5, "y": 8.5}
    data["cable"]["base"] = [1.0, 1.0]
    result = compute_reference_path(problem_from_dict(data))
    assert not result.feasible
    assert result.reference_path is None and result.h_signature is None
    assert result.message is not None and "redefine" in result.message.lower()
    assert result.complete and result.proof == "exhaustive"
    assert result.candidates  # all examined, none feasible
    assert all(not c.feasible for c in result.candidates)
    for c in result.candidates:
        # Exact, or (past the reporting budget) a lower bound of at least the cable length.
        req = c.required_cable_length
        assert (req if req is not None else c.required_cable_length_at_least) >= 3.0
    out = result.to_dict()
    assert out["feasible"] is False and out["reference_path"] is None


def test_response_json_matches_the_contract() -> None:
    problem = problem_from_dict(_problem(length=9.0, nodes=WOUND))
    out = compute_reference_path(problem).to_dict()
    json.dumps(out, allow_nan=False)
    assert {
        "feasible",
        "method",
        "reference_path",
        "length",
        "h_signature",
        "cable",
        "candidates",
        "message",
    } <= set(out)
    assert {"h_signature", "required_length", "length"} <= set(out["cable"])
    assert out["cable"]["length"] == 9.0
    assert {
        "h_signature",
        "length",
        "cable_h_signature",
        "required_cable_length",
        "feasible",
    } <= set(out["candidates"][0])
    assert out["method"] == "default" and out["message"] is None
    assert out["reference_path"][0] == [8.0, 5.0] and out["reference_path"][-1] == [2.0, 3.0]


def test_exhausted_budget_is_reported_not_raised() -> None:
    problem = problem_from_dict(_problem(length=9.0, nodes=WOUND))
    result = compute_reference_path(problem, HomotopyParams(max_expansions=3))
    assert not result.complete
    assert result.current_cable_taut_length is None  # its own search ran out too
    assert result.to_dict()["complete"] is False


def test_not_connected_raises_no_path() -> None:
    data = _problem(length=12.0)
    data["map"]["obstacles"] = [{"type": "rectangle", "min": [4.0, 0.0], "max": [6.0, 10.0]}]
    data["cable"]["base"] = [8.0, 1.0]
    with pytest.raises(NoPath):
        compute_reference_path(problem_from_dict(data))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"method": "astar"}, "method"),
        ({"k": 0}, "k"),
        ({"grid_resolution": -0.2}, "grid_resolution"),
        ({"quad_segs": 0}, "quad_segs"),
        ({"bound_margin": math.nan}, "bound_margin"),
    ],
)
def test_bad_params_name_the_field(kwargs, field) -> None:
    with pytest.raises(InvalidOption) as exc:
        HomotopyParams(**kwargs)
    assert exc.value.field == field


# ---------------------------------------------------------------------------------------
# Every result keeps the robot clear: bundled maps and random problems
# ---------------------------------------------------------------------------------------


def _bundled() -> list[str]:
    try:
        from tcfpp_core.maps import list_maps
    except ImportError:  # pragma: no cover - the bundled maps are optional here
        return []
    return [m.name for m in list_maps()]


@pytest.mark.parametrize("name", _bundled())
def test_bundled_maps(name) -> None:
    from tcfpp_core.maps import load_problem

    problem = load_problem(name)
    result = compute_reference_path(problem)
    assert result.feasible, name
    _check_path(problem, result)
    assert result.required_cable_length is not None
    assert result.required_cable_length < problem.cable.length


rect = st.tuples(st.floats(0.5, 8.5), st.floats(0.5, 8.5), st.floats(0.3, 2.5), st.floats(0.3, 2.5))
pt = st.tuples(st.floats(0.6, 9.4), st.floats(0.6, 9.4))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.lists(rect, min_size=1, max_size=6), pt, pt, pt, st.floats(3.0, 30.0))
def test_random_problems_give_valid_paths(rects, start, goal, base, length) -> None:
    obstacles = [
        {"type": "rectangle", "min": [x, y], "max": [min(x + w, 9.9), min(y + h, 9.9)]}
        for x, y, w, h in rects
    ]
    data = {
        "map": {"width": 10.0, "height": 10.0, "obstacles": obstacles},
        "robot": {"radius": 0.5},
        "start": {"x": start[0], "y": start[1]},
        "goal": {"x": goal[0], "y": goal[1]},
        "cable": {"base": list(base), "length": max(length, math.dist(base, start) + 0.01)},
    }
    try:
        problem = problem_from_dict(data)
    except InvalidProblem:
        assume(False)
        return
    try:
        result = compute_reference_path(problem)
    except NoPath:
        return
    assert result.complete
    if result.feasible:
        _check_path(problem, result)
        assert result.required_cable_length is not None
        assert result.required_cable_length < problem.cable.length
    else:
        assert all(not c.feasible for c in result.candidates)
        assert result.proof in ("exhaustive", "bounded")


# ---------------------------------------------------------------------------------------
# The paper's Algorithm 1 (Yen on a grid), on a small map
# ---------------------------------------------------------------------------------------


def _small() -> Problem:
    return problem_from_dict(
        {
            "map": {
                "width": 5.0,
                "height": 4.0,
                "obstacles": [{"type": "rectangle", "min": [2.0, 1.7], "max": [3.0, 2.6]}],
            },
            "robot": {"radius": 0.3},
            "start": {"x": 0.9, "y": 2.1},
            "goal": {"x": 4.1, "y": 2.1},
            "cable": {"base": [0.5, 0.5], "length": 6.0},
        }
    )


def test_yen_paths_are_valid_and_stored_under_their_signature() -> None:
    p = _small()
    d = enum_all_h_signatures(p.map, 0.3, p.start.xy, p.goal.xy, k=6)
    assert () in d  # the obstacle's lower side is shorter (its anchor is low)
    space = grid_space(p.map, 0.3)
    for h, path in d.items():
        assert h_signature(path, p.map.anchors) == h
        assert path[0] == p.start.xy and path[-1] == p.goal.xy
        assert bool(space.clear(path[:-1], path[1:]).all())


def test_yen_inverts_the_reverse_runs_and_keeps_the_shortest(monkeypatch) -> None:
    # Algorithm 1 lines 4-25 with Yen's output fixed: start->goal gives a path below the
    # obstacle; goal->start gives one above it (h = [-1] as run, so [1] start->goal) and
    # a longer one below (same class as the first: not kept).
    from tcfpp_core.homotopy import yen as yen_module

    p = _small()
    below = [(4, 6), (20, 6)]  # cell centres (0.9, 1.3), (4.1, 1.3)
    above = [(20, 15), (4, 15)]  # (4.1, 3.1), (0.9, 3.1), right to left
    low = [(20, 5), (4, 5)]  # (4.1, 1.1), (0.9, 1.1)

    def fake(g, source, target, weight=None):
        if source == "start":
            yield ["start", *below, "goal"]
        else:
            yield ["goal", *above, "start"]
            yield ["goal", *low, "start"]

    monkeypatch.setattr(yen_module.nx, "shortest_simple_paths", fake)
    d = enum_all_h_signatures(p.map, 0.3, p.start.xy, p.goal.xy, k=5)
    assert set(d) == {(), (1,)}
    for h, path in d.items():
        assert path[0] == p.start.xy and path[-1] == p.goal.xy
        assert h_signature(path, p.map.anchors) == h
    assert max(y for _, y in d[(1,)]) > 2.9  # the goal->start path over the top
    assert min(y for _, y in d[()]) == pytest.approx(1.3)  # not replaced by the y=1.1 one


def test_yen_method_agrees_with_default_on_a_small_map() -> None:
    p = _small()
    yen = compute_reference_path(p, HomotopyParams(method="yen", k=6))
    default = compute_reference_path(p)
    assert yen.method == "yen" and yen.feasible
    assert yen.h_signature == default.h_signature
    assert yen.length is not None and default.length is not None
    # Shortened grid paths are near the visibility-graph optimum (which is within the
    # polygonal-disc excess of the true optimum).
    assert default.length - 0.02 <= yen.length <= default.length * 1.1
    _check_path(p, yen)


# ---------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------


def test_cli_prints_the_response(tmp_path, capsys) -> None:
    f = tmp_path / "p.json"
    f.write_text(json.dumps(problem_to_dict(problem_from_dict(_problem(length=9.0, nodes=WOUND)))))
    assert main(["reference-path", str(f)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["feasible"] is True and out["h_signature"] == [-1]


def test_cli_bad_option_and_no_path_exit_2(tmp_path, capsys) -> None:
    f = tmp_path / "p.json"
    f.write_text(json.dumps(_problem(length=9.0, nodes=WOUND)))
    assert main(["reference-path", str(f), "--k", "0"]) == 2
    err = capsys.readouterr()
    assert err.out == "" and len(err.err.strip().splitlines()) == 1 and "k" in err.err
    assert main(["reference-path", str(f), "--method", "bogus"]) == 2
    data = _problem(length=12.0)
    data["map"]["obstacles"] = [{"type": "rectangle", "min": [4.0, 0.0], "max": [6.0, 10.0]}]
    data["cable"]["base"] = [8.0, 1.0]
    f.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["reference-path", str(f)]) == 2
    err = capsys.readouterr()
    assert err.out == "" and "not connected" in err.err


def test_cli_cold_start_does_not_import_torch_or_networkx(tmp_path) -> None:
    f = tmp_path / "p.json"
    f.write_text(json.dumps(_problem(length=9.0, nodes=WOUND)))
    code = (
        "import sys; from cli.main import main; rc = main(['reference-path', sys.argv[1]]); "
        "bad = [m for m in ('torch', 'networkx', 'matplotlib') if m in sys.modules]; "
        "sys.stderr.write(repr(bad)); sys.exit(rc)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(f)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0
    assert proc.stderr == "[]"
    assert json.loads(proc.stdout)["feasible"] is True
