"""Pure-pursuit tracking and §6.2 metrics on hand-worked cases; path validation; the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cli.main import main
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.problem import Problem, problem_from_dict
from tcfpp_core.sim.evaluate import TETHER_STALL_STEPS, default_time_limit, evaluate_path
from tcfpp_core.sim.params import SimParams, sim_params_from_dict
from tcfpp_core.sim.pursuit import pursuit_command


def _problem_dict(
    obstacles: list[dict[str, Any]] | None = None, length: float = 20.0
) -> dict[str, Any]:
    return {
        "map": {"width": 14.0, "height": 10.0, "obstacles": obstacles or []},
        "start": {"x": 2.0, "y": 5.0, "theta": 0.0},
        "goal": {"x": 12.0, "y": 5.0},
        "cable": {"base": [1.0, 5.0], "length": length},
    }


def _problem(**kw: Any) -> Problem:
    return problem_from_dict(_problem_dict(**kw))


LINE = [(2.0, 5.0), (12.0, 5.0)]


def test_straight_line_tracking_metrics_by_hand() -> None:
    m = evaluate_path(_problem(), LINE).metrics
    # 0.1 m per step; within 0.25 m of (12, 5) first at x = 11.8, after 98 steps
    assert m.steps == 98 and math.isclose(m.time_s, 9.8)
    assert m.path_length == 10.0
    assert m.reached_goal and m.reached_path_end and m.termination == "goal"
    assert m.n_co_per_min == 0.0 and m.n_cr_per_min == 0.0
    # the cable runs base (1, 5) → rear (1.5, 5), then pays out 9.8 m
    assert math.isclose(m.cable_length_used, 0.5 + 9.8, abs_tol=1e-9)
    assert m.tether_limit_events == 0
    assert math.isclose(m.tracked_length, 9.8, abs_tol=1e-9)
    assert math.isclose(m.final_pose[0], 11.8, abs_tol=1e-9)


def test_a_cable_that_gives_its_own_link_length_is_simulated_with_it() -> None:
    unit = _problem_dict()
    unit["cable"]["link_length"] = 1.0
    own = evaluate_path(problem_from_dict(unit), LINE, SimParams(link_length=0.5), True)
    told = evaluate_path(_problem(), LINE, SimParams(link_length=1.0), True)
    default = evaluate_path(_problem(), LINE, record_trace=True)
    # the cable's 1 m links win over the parameters' 0.5 m: the same run as 1 m links
    assert own.final_cable == told.final_cable
    assert own.trace is not None and own.trace["link_length"] == 1.0
    assert default.trace is not None and default.trace["link_length"] == 0.2
    gaps = [math.dist(a, b) for a, b in zip(own.final_cable, own.final_cable[1:], strict=False)]
    # 10.3 m of cable: ten whole links and the base link's remainder
    assert len(own.final_cable) == 12 and max(gaps) == pytest.approx(1.0)
    assert len(default.final_cable) > 50


def test_cable_lying_on_an_edge_counts_every_step() -> None:
    box = [{"type": "rectangle", "min": [1.2, 4.0], "max": [1.4, 5.0]}]
    m = evaluate_path(_problem(obstacles=box), LINE).metrics
    assert m.n_co_steps == 98
    assert math.isclose(m.n_co_per_min, 98 / (9.8 / 60.0))  # 600 per minute
    assert m.n_cr_steps == 0


def test_short_cable_stops_tracking_at_the_tether_limit() -> None:
    m = evaluate_path(_problem(length=5.0), LINE).metrics
    assert m.termination == "tether_limit" and not m.reached_goal
    # on a straight pull every step from the first taut one is clipped: tracking gives up
    # after exactly TETHER_STALL_STEPS of them, with none earlier
    assert m.tether_limit_events == TETHER_STALL_STEPS == 20
    # the rear stops 5 m from the base: centre at x = 6.5
    assert math.isclose(m.final_pose[0], 6.5, abs_tol=1e-3)
    assert m.cable_length_used <= 5.0 + 1e-9


def test_pursuit_turns_in_place_towards_a_target_behind() -> None:
    path = np.array([[2.0, 5.0], [0.5, 5.0]])
    v, w, _ = pursuit_command(2.0, 5.0, 0.0, path, 0, 0.6, 1.0, 2.0, math.pi / 2)
    assert v == 0.0 and abs(w) == 2.0
    # target straight ahead: straight motion
    path = np.array([[2.0, 5.0], [9.0, 5.0]])
    assert pursuit_command(2.0, 5.0, 0.0, path, 0, 0.6, 1.0, 2.0, math.pi / 2)[:2] == (1.0, 0.0)
    # target to the left: positive turn rate, κ = 2 sin α / L_d
    path = np.array([[2.0, 5.0], [2.0, 9.0]])
    v, w, _ = pursuit_command(2.0, 5.0, math.pi / 4, path, 0, 0.6, 1.0, 9.0, math.pi / 2)
    assert v == 1.0 and math.isclose(w, 2.0 * math.sin(math.pi / 4) / 0.6)


def test_trace_is_json_and_has_one_entry_per_step_plus_the_start() -> None:
    ev = evaluate_path(_problem(), LINE, record_trace=True)
    assert ev.trace is not None
    steps = ev.trace["steps"]
    assert len(steps) == ev.metrics.steps + 1
    assert steps[0]["pose"] == [2.0, 5.0, 0.0] and steps[0]["t"] == 0.0
    assert steps[0]["cable"][0] == [1.0, 5.0] and steps[-1]["cable"][-1][0] == pytest.approx(11.3)
    assert set(steps[1]) == {
        "t",
        "pose",
        "cable",
        "cable_obstacle",
        "cable_robot",
        "robot_obstacle",
        "out_of_map",
        "tether_limit",
    }
    doc = json.loads(json.dumps(ev.to_dict(), allow_nan=False))
    assert doc["metrics"]["steps"] == 98
    assert evaluate_path(_problem(), LINE).to_dict()["trace"] is None


@pytest.mark.parametrize(
    ("path", "field"),
    [
        ([(2.0, 5.0)], "path"),
        ([], "path"),
        ("nope", "path"),
        ([(2.0, 5.0), (float("inf"), 5.0)], "path[1]"),
        ([(2.0, 5.0), (3.0, 5.0), (20.0, 5.0)], "path[2]"),
        ([(2.0, 5.0), (3.0,)], "path[1]"),
        ([(2.0, 5.0), ("a", 1.0)], "path[1]"),
    ],
)
def test_bad_paths_name_the_field(path: Any, field: str) -> None:
    with pytest.raises(InvalidPath) as exc:
        evaluate_path(_problem(), path)
    assert exc.value.field == field


def test_unknown_and_bad_options() -> None:
    with pytest.raises(InvalidOption) as exc:
        sim_params_from_dict({"lookahed": 1.0})
    assert exc.value.field == "sim.lookahed"
    with pytest.raises(InvalidOption) as exc:
        sim_params_from_dict({"dt": -1.0})
    assert exc.value.field == "sim.dt"
    assert sim_params_from_dict({"lookahead": 1.0}) == SimParams(lookahead=1.0)
    # bounded so that one simulation cannot run away (time, memory)
    for bad in ({"time_limit": 1e9}, {"link_length": 1e-6}, {"dt": 5.0}, {"speed": "fast"}):
        with pytest.raises(InvalidOption):
            sim_params_from_dict(bad)


def test_time_limit_stops_tracking() -> None:
    m = evaluate_path(_problem(), LINE, SimParams(time_limit=2.0)).metrics
    assert m.termination == "time_limit" and m.steps == 20 and not m.reached_goal


def test_cli_simulate_prints_metrics_and_writes_the_trace(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    prob = tmp_path / "p.json"
    prob.write_text(json.dumps(_problem_dict()))
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"path": [list(p) for p in LINE]}))
    trace = tmp_path / "trace.json"
    assert main(["simulate", str(prob), "--path", str(path), "--trace", str(trace)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["steps"] == 98 and out["reached_goal"] is True
    assert len(json.loads(trace.read_text())["steps"]) == 99


def test_cli_simulate_bad_path_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    prob = tmp_path / "p.json"
    prob.write_text(json.dumps(_problem_dict()))
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"path": [[2.0, 5.0], [99.0, 5.0]]}))
    assert main(["simulate", str(prob), "--path", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "path[1]" in captured.err
    path.write_text(json.dumps([[2.0, 5.0]]))
    assert main(["simulate", str(prob), "--path", str(path)]) == 2


def test_cli_simulate_refuses_links_that_differ_from_the_cables_own(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = _problem_dict()
    data["cable"]["link_length"] = 1.0
    prob, path, params = tmp_path / "p.json", tmp_path / "path.json", tmp_path / "s.json"
    prob.write_text(json.dumps(data))
    path.write_text(json.dumps({"path": LINE}))
    params.write_text(json.dumps({"link_length": 0.5}))
    args = ["simulate", str(prob), "--path", str(path), "--params", str(params)]
    assert main(args) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "link_length" in captured.err
    params.write_text(json.dumps({"link_length": 1.0, "speed": 0.5}))  # the same: fine
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["reached_goal"] is True


def test_long_runs_are_bounded_and_their_trace_is_strided() -> None:
    # a 200-point zigzag: ~2.4 km of path, so the default time limit is capped at 3600 s
    zigzag = [(1.0 + 12.0 * (i % 2), 5.0) for i in range(200)]
    ev = evaluate_path(_problem(length=1e4), zigzag, SimParams(time_limit=None), True)
    assert ev.trace is not None
    m = ev.metrics
    assert default_time_limit(m.path_length, SimParams()) == 3600.0
    stride = ev.trace["stride"]
    assert stride == 8  # ceil(36000 / 5000): the trace of the longest run stays ≤ 5000 entries
    steps = ev.trace["steps"]
    # the start, every 8th step, and the last step once more if it is not one of them
    assert len(steps) == 1 + math.ceil(m.steps / stride)
    times = [s["t"] for s in steps]
    assert times[: m.steps // stride + 1] == pytest.approx(
        [i * stride * 0.1 for i in range(m.steps // stride + 1)]
    )
    assert math.isclose(times[-1], m.time_s)


def test_a_strided_trace_ends_with_the_last_step() -> None:
    # 1500 s allow 15,000 steps: stride 3; the 98 steps of LINE are not a multiple of it
    ev = evaluate_path(_problem(), LINE, SimParams(time_limit=1500.0), record_trace=True)
    assert ev.trace is not None and ev.trace["stride"] == 3
    times = [s["t"] for s in ev.trace["steps"]]
    assert times == pytest.approx([0.3 * i for i in range(33)] + [9.8])
    assert ev.trace["steps"][-1]["pose"][0] == pytest.approx(11.8)
