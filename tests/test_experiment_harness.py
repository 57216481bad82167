"""Experiment harness: the case list, resuming, the tables and the targets."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from tools.experiment.cases import GROUPS, PAPER_TABLE2, RunSpec, build_specs
from tools.experiment.harness import (
    _append,
    completed_keys,
    pending_specs,
    read_rows,
    run_experiment,
)
from tools.experiment.report import (
    check_targets,
    group_means,
    runs_markdown,
    table2_markdown,
    table3_markdown,
)


def test_twenty_cases_in_four_groups() -> None:
    specs = build_specs(list(GROUPS), [0])
    assert len(specs) == 20
    assert len({s.key for s in specs}) == 20
    assert {s.group for s in specs} == {"s1-dots", "s1-two-bars", "s2-dots", "s2-complex"}
    assert [s.map_name for s in specs if s.group == "s2-complex"] == [
        f"complex-{i}-s2" for i in range(1, 6)
    ]
    assert len(build_specs(list(GROUPS), [0, 1, 2])) == 60


def test_variants() -> None:
    assert RunSpec("s2-dots", "dots-1-s2", 0, "pcr-1.0").p_cr == -1.0
    assert RunSpec("s2-dots", "dots-1-s2", 0, "pcr-0.0").p_cr == 0.0
    assert RunSpec("s2-dots", "dots-1-s2", 0).p_cr is None
    assert not RunSpec("s1-dots", "dots-1", 0, "no-ref").use_reference
    assert RunSpec("s1-dots", "dots-1", 0).use_reference
    assert RunSpec("s2-dots", "dots-1-s2", 0).reward_overrides == {}
    assert RunSpec("s2-dots", "dots-1-s2", 0, "pcr-1.0").reward_overrides == {"p_cable_robot": -1.0}


def _row(
    key: str, group: str, method: str, L: float, co: float, cr: float, **kw: object
) -> dict[str, object]:
    row = {
        "key": key,
        "group": group,
        "map": key.split(".")[0],
        "variant": "default",
        "seed": 0,
        "method": method,
        "L_path": L,
        "N_co": co,
        "N_cr": cr,
    }
    row.update(kw)
    return row


def test_resume_skips_finished_runs_only(tmp_path: Path) -> None:
    csv_path = tmp_path / "runs.csv"
    a = RunSpec("s1-dots", "dots-1", 0, timesteps=10)
    b = RunSpec("s1-dots", "dots-2", 0, timesteps=10)
    _append(csv_path, [_row(a.key, "s1-dots", "tcfpp", 9.0, 0.0, 0.0)])
    _append(csv_path, [_row(b.key, "s1-dots", "tcfpp", 0, 0, 0, error="Boom")])
    assert completed_keys(csv_path) == {a.key}
    assert pending_specs([a, b], csv_path) == [b]
    # A retried run's later row replaces the failed one.
    _append(csv_path, [_row(b.key, "s1-dots", "tcfpp", 8.0, 1.0, 0.0)])
    assert completed_keys(csv_path) == {a.key, b.key}
    assert len(read_rows(csv_path)) == 2
    with csv_path.open() as fh:
        assert len(list(csv.DictReader(fh))) == 3


def _synthetic() -> list[dict[str, str]]:
    rows = []
    for i, (d, t) in enumerate(((10.0, 11.0), (8.0, 11.0))):
        k = f"dots-{i + 1}.default.t1.s0"
        rows.append(_row(k, "s1-dots", "dijkstra", d, 6.0, 0.0))
        rows.append(_row(k, "s1-dots", "voronoi", 14.0, 0.0, 2.0))
        rows.append(
            _row(
                k,
                "s1-dots",
                "tcfpp",
                t,
                1.0 + i,
                0.0,
                tracking_reached_goal="True" if i else "False",
            )
        )
    return [{k: str(v) for k, v in r.items()} for r in rows]


def test_group_means_by_hand() -> None:
    means = group_means(_synthetic())
    assert means["s1-dots"]["dijkstra"]["L_path"] == pytest.approx(9.0)
    assert means["s1-dots"]["tcfpp"]["N_co"] == pytest.approx(2.0)  # reached runs only
    assert means["s1-dots"]["tcfpp"]["reached"] == 1
    assert means["s1-dots"]["voronoi"]["n"] == 2
    assert means["s2-dots"]["tcfpp"]["n"] == 0


def test_targets_by_hand() -> None:
    lines = check_targets(_synthetic())
    assert lines[0].startswith("PASS: Scenario 1 (Dots)")  # 2.0 < 6, on dots-2
    assert "on the 1 case that" in lines[0]
    assert lines[0].endswith("(fewer on 1, equal on 0, more on 0)")
    assert lines[1].startswith("N/A")
    # 11 / 9 = 1.222: within +30 %.
    # Only dots-2 reached the goal: 11 / 8 = 1.375, beyond +30 %.
    assert any(line.startswith("FAIL: TCFPP path +37.5%") for line in lines)
    assert any(line.startswith("PASS: no N_cr") for line in lines)
    assert any(line.startswith("FAIL: goal reached by tracking in 1/2") for line in lines)


def test_contact_target_compares_the_same_cases() -> None:
    # TCFPP fails the only case with contacts: Dijkstra's group mean (3.0) would make
    # TCFPP's 0.0 look better, but on the case it reached both have none.
    rows = []
    for i, (d_co, reached) in enumerate(((6.0, "False"), (0.0, "True"))):
        k = f"dots-{i + 1}-s2.default.t1.s0"
        rows.append(_row(k, "s2-dots", "dijkstra", 10.0, d_co, 0.0))
        rows.append(_row(k, "s2-dots", "tcfpp", 10.0, 0.0, 0.0, tracking_reached_goal=reached))
    lines = check_targets([{k: str(v) for k, v in r.items()} for r in rows])
    s2 = next(line for line in lines if "Scenario 2 (Dots)" in line)
    assert s2.startswith("FAIL") and "0.00 < Dijkstra N_co 0.00" in s2
    assert s2.endswith("(fewer on 0, equal on 1, more on 0: a tie, neither has any contact)")


def test_contact_rates_equal_up_to_rounding_are_a_tie() -> None:
    # the same 60 contact steps over 6 s, computed two ways, differ in the last bits
    rows = [
        _row("dots-3-s2.default.t1.s0", "s2-dots", "dijkstra", 12.7, 600.0, 0.0),
        _row(
            "dots-3-s2.default.t1.s0",
            "s2-dots",
            "tcfpp",
            12.8,
            599.9999999999999,
            0.0,
            tracking_reached_goal="True",
        ),
    ]
    lines = check_targets([{k: str(v) for k, v in r.items()} for r in rows])
    s2 = next(line for line in lines if "Scenario 2 (Dots)" in line)
    assert s2.startswith("FAIL")
    assert s2.endswith("(fewer on 0, equal on 1, more on 0: a tie)")


def test_table3_compares_the_seeds_the_penalty_variants_ran_with() -> None:
    rows = []
    for seed, variant, cr in ((0, "default", 2.0), (1, "default", 50.0), (0, "pcr-0.0", 4.0)):
        k = f"dots-1-s2.{variant}.t1.s{seed}"
        rows.append(
            _row(k, "s2-dots", "tcfpp", 10.0, 0.0, cr, seed=seed, variant=variant)
            | {"tracking_reached_goal": "True"}
        )
    table = table3_markdown([{k: str(v) for k, v in r.items()} for r in rows])
    half = next(line for line in table.splitlines() if line.startswith("| 0.5 |"))
    zero = next(line for line in table.splitlines() if line.startswith("| 0 |"))
    assert half.startswith("| 0.5 | 1/1 ") and "| 2.00 (" in half  # seed 1 left out
    assert zero.startswith("| 0 | 1/1 ") and "| 4.00 (" in zero


def test_goal_target_counts_each_seed() -> None:
    rows: list[dict[str, object]] = []
    for seed, reached in ((0, "False"), (0, "True"), (1, "True"), (1, "True")):
        k = f"dots-{len(rows) + 1}.default.t1.s{seed}"
        final = "True" if seed == 1 else "False"  # seed 0's plan came from a snapshot
        rows.append(
            _row(k, "s1-dots", "tcfpp", 10.0, 0.0, 0.0, seed=seed, tracking_reached_goal=reached)
            | {"final_reached_goal": final}
        )
    lines = check_targets([{k: str(v) for k, v in r.items()} for r in rows])
    goal = next(line for line in lines if "goal reached by tracking in" in line)
    assert goal.startswith("FAIL: goal reached by tracking in 3/4 TCFPP runs (75%")
    assert goal.endswith(
        "seed 0: 1/2, seed 1: 2/2); by the final policy's plan in 2/4, by a snapshot's in 1"
    )


def test_every_run_table_has_one_line_per_case_and_seed_in_group_order() -> None:
    rows = _synthetic()
    # a second seed of dots-1, and a Two bars case listed first in the CSV
    extra = [
        _row("two-bars-1.default.t1.s0", "s1-two-bars", "tcfpp", 12.0, 0.0, 0.0),
        _row("dots-1.default.t1.s1", "s1-dots", "dijkstra", 10.0, 6.0, 0.0, seed=1),
        _row(
            "dots-1.default.t1.s1",
            "s1-dots",
            "tcfpp",
            10.5,
            0.5,
            0.0,
            seed=1,
            tracking_reached_goal="True",
            plan_source="snapshot@4000",
            train_goal_rate=0.25,
        ),
    ]
    rows = [{k: str(v) for k, v in r.items()} for r in extra[:1]] + rows
    rows += [{k: str(v) for k, v in r.items()} for r in extra[1:]]
    lines = runs_markdown(rows).splitlines()
    body = [line.split(" | ") for line in lines[2:]]
    assert [(c[0].lstrip("| "), c[1]) for c in body] == [
        ("dots-1", "0"),
        ("dots-1", "1"),
        ("dots-2", "0"),
        ("two-bars-1", "0"),
    ]
    d1s1 = body[1]
    assert d1s1[2] == "yes (snapshot@4000)" and d1s1[4] == "10.00 / 6.00 / 0.00"
    assert d1s1[5] == "–"  # no Voronoi row for that run
    assert d1s1[6] == "10.50 / 0.50 / 0.00" and d1s1[7] == "0.25"
    assert body[0][2] == "no" and body[3][4] == "–"


def test_other_learners_runs_stay_out_of_the_table1_report() -> None:
    # A fast-preset run records its own baselines under its own key; they must not add
    # Dijkstra rows to Table 2 or lines to the every-run table.
    k = "dots-1.default.tcfpp-fast.t1.s0"
    other = [
        _row(k, "s1-dots", "dijkstra", 30.0, 60.0, 0.0),
        _row(k, "s1-dots", "voronoi", 30.0, 0.0, 0.0),
        _row(k, "s1-dots", "tcfpp-fast", 30.0, 0.0, 0.0, tracking_reached_goal="True"),
    ]
    rows = _synthetic() + [{a: str(v) for a, v in r.items()} for r in other]
    means = group_means(rows)["s1-dots"]
    assert means["dijkstra"]["n"] == 2
    assert means["dijkstra"]["L_path"] == pytest.approx(9.0)
    assert len(runs_markdown(rows).splitlines()) == 2 + 2
    assert "2 (1 reached)" in table2_markdown(rows)


def test_table_shows_the_paper_beside_ours() -> None:
    table = table2_markdown(_synthetic())
    assert f"9.00 ({PAPER_TABLE2['s1-dots']['dijkstra'][0]:g})" in table
    assert "2 (1 reached)" in table


def test_end_to_end_tiny_run_and_resume(tmp_path: Path) -> None:
    # 300 steps: below learning_starts, so the policy is untrained and the baselines get the
    # reference path's signature; the rows must say so.
    spec = RunSpec("s1-two-bars", "two-bars-1", 0, timesteps=300)
    csv_path = tmp_path / "runs.csv"
    ran = run_experiment([spec], csv_path, tmp_path, tmp_path / "pol", jobs=1)
    assert ran == 1
    rows = read_rows(csv_path)
    assert {r["method"] for r in rows} == {"dijkstra", "voronoi", "guide", "tcfpp"}
    by = {r["method"]: r for r in rows}
    # the guide tracked alone, no learning, reaches the goal on this map
    assert by["guide"]["tracking_reached_goal"] == "True" and not by["guide"]["error"]
    assert not by["dijkstra"]["error"], by["dijkstra"]["error"]
    # An untrained network does not cross the map: no plan, and the baselines take the
    # reference path's class, and say so.
    assert by["tcfpp"]["tracking_reached_goal"] == "False"
    assert by["tcfpp"]["plan_source"] == "none"
    assert by["dijkstra"]["signature_source"] == by["voronoi"]["signature_source"] == "reference"
    assert float(by["dijkstra"]["L_path"]) < float(by["voronoi"]["L_path"])
    assert (tmp_path / "paths" / f"{spec.key}.json").exists()
    assert run_experiment([spec], csv_path, tmp_path, tmp_path / "pol", jobs=1) == 0


def test_targets_count_only_the_papers_cases() -> None:
    # A held-out TCFPP run that misses the goal with a long path must not move the targets
    # of the frozen cases.
    frozen = _synthetic()
    extra = _row("dots-6.default.t1.s0", "heldout/s1-dots", "dijkstra", 10.0, 0.0, 0.0)
    miss = _row(
        "dots-6.default.t1.s0",
        "heldout/s1-dots",
        "tcfpp",
        30.0,
        0.0,
        5.0,
        tracking_reached_goal="True",
    )
    mixed = frozen + [{k: str(v) for k, v in r.items()} for r in (extra, miss)]
    assert check_targets(mixed) == check_targets(frozen)
    assert any("in 1/2" in line for line in check_targets(mixed))
