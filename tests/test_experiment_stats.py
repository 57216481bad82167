"""The complete Table 2: learners' run keys, sensitivity variants, bootstrap intervals,
paired comparisons, computed from hand-made CSV rows whose answers are known."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tools.experiment.cases import ALL_GROUPS, RunSpec, build_specs
from tools.experiment.harness import _append, completed_keys
from tools.experiment.run import pipeline_params
from tools.experiment.stats import (
    bootstrap_mean,
    learner_of,
    paired_markdown,
    select_rows,
    sensitivity_markdown,
    table2_complete_markdown,
)


def test_learner_keys_keep_the_old_keys_for_tcfpp() -> None:
    assert RunSpec("s1-dots", "dots-1", 0).key == "dots-1.default.t300000.s0"
    fast = build_specs(["s1-dots"], [2], learners=["tcfpp-fast"])
    assert [s.key for s in fast][:1] == ["dots-1.default.tcfpp-fast.t20000.s2"]
    assert (
        learner_of(fast[0].key) == "tcfpp-fast"
        and learner_of("dots-1.default.t300000.s0") == "tcfpp"
    )
    paper = RunSpec("s1-dots", "dots-1", 0, learner="tcfpp-paper")
    assert pipeline_params(paper).reference == "shortest"
    assert pipeline_params(RunSpec("s1-dots", "dots-1", 0)).reference == "guide"
    held = build_specs(["heldout/s1-dots"], [0])
    assert [s.map_name for s in held] == list(ALL_GROUPS["heldout/s1-dots"])


def test_sensitivity_variants_change_exactly_their_setting() -> None:
    base = pipeline_params(RunSpec("s1-dots", "dots-1", 0))
    link = pipeline_params(RunSpec("s1-dots", "dots-1", 0, "link-1.0"))
    assert link.train_sim.link_length == 1.0 and link.track_sim.link_length == 1.0
    assert base.track_sim.link_length == 0.2
    margin = pipeline_params(RunSpec("s1-dots", "dots-1", 0, "margin-0.25"))
    assert margin.guide.margin == 0.25 and base.guide.margin == 0.5
    dev = pipeline_params(RunSpec("s1-dots", "dots-1", 0, "dev-4.0"))
    assert dev.reward.deviation_threshold_radii == 4.0
    assert base.reward.deviation_threshold_radii == 2.5
    assert dev.track_sim == base.track_sim and margin.reward == base.reward


def test_bootstrap_mean_and_interval() -> None:
    assert bootstrap_mean([]) is None
    assert bootstrap_mean([3.0, 3.0, 3.0]) == (3.0, 3.0, 3.0)
    x = list(np.arange(20.0))
    m, lo, hi = bootstrap_mean(x)  # type: ignore[misc]
    assert m == pytest.approx(9.5)
    assert lo < 9.5 < hi and lo > 6.0 and hi < 13.0
    assert bootstrap_mean(x) == bootstrap_mean(x)  # fixed seed


def _row(key: str, method: str, reached: bool, co: float, cr: float, **kw: object) -> dict:
    parts = key.split(".")
    return {
        "key": key,
        "group": "s1-dots",
        "map": parts[0],
        "variant": parts[1],
        "seed": parts[-1][1:],
        "method": method,
        "tracking_reached_goal": str(reached),
        "L_path": 10.0,
        "N_co": co,
        "N_cr": cr,
        **kw,
    }


ROWS = [
    # run 1 (tcfpp): learner 1/0 contacts, Dijkstra 3/0, guide 2/0
    _row("dots-1.default.t300000.s0", "tcfpp", True, 1.0, 0.0,
         final_reached_goal="False", train_s=100),
    _row("dots-1.default.t300000.s0", "dijkstra", True, 3.0, 0.0),
    _row("dots-1.default.t300000.s0", "guide", True, 2.0, 0.0),
    # run 2 (tcfpp): learner misses the goal
    _row("dots-2.default.t300000.s0", "tcfpp", False, 9.0, 9.0,
         final_reached_goal="False", train_s=300),
    _row("dots-2.default.t300000.s0", "dijkstra", True, 5.0, 1.0),
    _row("dots-2.default.t300000.s0", "guide", True, 0.0, 0.0),
    # a fast run on dots-1: its baseline rows are not the table's (tcfpp runs exist), its
    # guide row is the same case's and counted once
    _row("dots-1.default.tcfpp-fast.t20000.s0", "tcfpp-fast", True, 2.0, 0.0,
         final_reached_goal="True", train_s=10),
    _row("dots-1.default.tcfpp-fast.t20000.s0", "dijkstra", True, 7.0, 0.0),
    _row("dots-1.default.tcfpp-fast.t20000.s0", "guide", True, 2.0, 0.0),
]  # fmt: skip


def test_rows_of_the_complete_table() -> None:
    sel = select_rows(ROWS, "default", ["s1-dots"])
    assert len(sel["tcfpp"]) == 2 and len(sel["tcfpp-fast"]) == 1
    assert [r["N_co"] for r in sel["dijkstra"]] == [3.0, 5.0]  # the tcfpp runs' only
    assert len(sel["guide"]) == 2  # dots-1 s0 once, dots-2 s0
    text = table2_complete_markdown(ROWS, "frozen")
    tcfpp = next(line for line in text.splitlines() if line.startswith("| TCFPP |"))
    # 1 of 2 reached, final 0 of 2, N_co over the reached run only, wall time 200 s mean
    assert "| 2 | 1/2 | 0/2 | 10.00 [10.00, 10.00] | 1.00 [1.00, 1.00] |" in tcfpp
    assert "200.0 [100.0, 300.0]" in tcfpp
    fast = next(line for line in text.splitlines() if line.startswith("| TCFPP-fast |"))
    assert "| 1 | 1/1 | 1/1 |" in fast


def test_paired_comparisons_against_dijkstra_and_the_guide() -> None:
    text = paired_markdown(ROWS, "frozen")
    lines = text.splitlines()
    vs_dij = next(ln for ln in lines if ln.startswith("| TCFPP | Homotopic Dijkstra |"))
    # one pair where both reached (dots-1): ΔN_co = 1 − 3
    assert (
        "| 1/2 | 0.00 [0.00, 0.00] | -2.00 [-2.00, -2.00] | 0.00 [0.00, 0.00] | 1/1 | 1/1 |"
        in vs_dij
    )
    vs_guide = next(ln for ln in lines if ln.startswith("| TCFPP | Guide"))
    assert "-1.00 [-1.00, -1.00]" in vs_guide
    fast_dij = next(ln for ln in lines if ln.startswith("| TCFPP-fast | Homotopic Dijkstra |"))
    # the fast run is paired with the Dijkstra row of its own run (7), not of another
    assert "-5.00 [-5.00, -5.00]" in fast_dij
    fast_guide = next(ln for ln in lines if ln.startswith("| TCFPP-fast | Guide"))
    assert (
        "| 1/1 | 0.00 [0.00, 0.00] | 0.00 [0.00, 0.00] | 0.00 [0.00, 0.00] | 1/1 | 0/1 |"
        in fast_guide
    )


def test_sensitivity_table_lists_each_variant() -> None:
    link = [dict(r, variant="link-1.0", key=r["key"].replace("default", "link-1.0")) for r in ROWS]
    text = sensitivity_markdown(ROWS + link, "frozen")
    assert "| link-1.0 | TCFPP | 2 | 1/2 |" in text
    assert "| default | TCFPP | 2 | 1/2 |" in text


def test_a_learner_row_completes_a_run(tmp_path: Path) -> None:
    csv_path = tmp_path / "runs.csv"
    _append(csv_path, ROWS)
    assert completed_keys(csv_path) == {
        "dots-1.default.t300000.s0",
        "dots-2.default.t300000.s0",
        "dots-1.default.tcfpp-fast.t20000.s0",
    }


def test_guide_rows_are_added_to_runs_recorded_without_one(tmp_path: Path) -> None:
    from tools.experiment.harness import add_guide_rows, read_rows

    csv_path = tmp_path / "runs.csv"
    key = "two-bars-1.default.t300000.s0"
    _append(
        csv_path, [dict(_row(key, "tcfpp", True, 0.0, 0.0), group="s1-two-bars", timesteps=300000)]
    )
    assert add_guide_rows(csv_path) == 1
    guide = [r for r in read_rows(csv_path) if r["method"] == "guide"]
    assert len(guide) == 1 and guide[0]["key"] == key and not guide[0]["error"]
    # the guide of two-bars-1 reaches the goal by tracking, without contacts
    assert guide[0]["tracking_reached_goal"] == "True" and float(guide[0]["N_co"]) == 0.0
    assert add_guide_rows(csv_path) == 0  # once only
