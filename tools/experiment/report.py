"""Summaries of the experiment CSV: Table 2 beside the paper's, the targets, Fig. 6.

matplotlib is imported inside :func:`plot_fig6` only (the core never imports it at module
level).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tools.experiment.cases import (
    GROUP_TITLES,
    GROUPS,
    METHOD_TITLES,
    METHODS,
    PAPER_TABLE2,
    PAPER_TABLE3,
)
from tools.experiment.stats import learner_of

__all__ = [
    "check_targets",
    "group_means",
    "plot_fig6",
    "runs_markdown",
    "table2_markdown",
    "table3_markdown",
]


_RATE_TOL = 1e-6
"""Contact rates [1/min] closer than this count as equal in the targets."""


def _f(row: dict[str, str], name: str) -> float | None:
    v = row.get(name, "")
    try:
        out = float(v)
    except (TypeError, ValueError):
        return None
    return out if math.isfinite(out) else None


def _truthy(v: str | None) -> bool:
    return str(v).strip().lower() in ("true", "1", "yes")


def _ok(rows: Sequence[dict[str, str]], variant: str) -> list[dict[str, str]]:
    """The finished rows of ``variant`` from the runs of the Table 1 learner (``tcfpp``).

    The runs of the other learners record their own baseline rows under their own keys;
    those belong to the complete tables (:mod:`tools.experiment.stats`), and counting them
    here would repeat every baseline once per learner run.
    """
    return [
        r
        for r in rows
        if r.get("variant") == variant
        and not r.get("error")
        and learner_of(r.get("key", "")) == "tcfpp"
    ]


def _by_key(rows: Sequence[dict[str, str]], variant: str) -> dict[str, dict[str, dict[str, str]]]:
    """run key -> method -> row, over the finished rows of ``variant``."""
    out: dict[str, dict[str, dict[str, str]]] = {}
    for row in _ok(rows, variant):
        out.setdefault(row.get("key", ""), {})[row.get("method", "")] = row
    return out


def group_means(
    rows: Sequence[dict[str, str]], variant: str = "default"
) -> dict[str, dict[str, dict[str, Any]]]:
    """group -> method -> {L_path, N_co, N_cr (means), n (rows), reached (TCFPP goal count)}.

    Baseline means are over every finished Table 1 run of the group. TCFPP means are over
    the runs whose plan reached the goal by tracking only (a failed attempt's length and
    contact rates say nothing about the planner's paths); ``n`` counts all TCFPP runs,
    ``reached`` those.
    """
    out: dict[str, dict[str, dict[str, Any]]] = {}
    ok = _ok(rows, variant)
    for group in GROUPS:
        out[group] = {}
        for method in METHODS:
            sel = [r for r in ok if r.get("group") == group and r.get("method") == method]
            stats: dict[str, Any] = {"n": len(sel)}
            used = sel
            if method == "tcfpp":
                used = [r for r in sel if _reached(r)]
            for name in ("L_path", "N_co", "N_cr"):
                vals = [v for v in (_f(r, name) for r in used) if v is not None]
                stats[name] = sum(vals) / len(vals) if vals else None
            if method == "tcfpp":
                stats["reached"] = sum(_reached(r) for r in sel)
            stats["tracked"] = sum(_truthy(r.get("tracking_reached_goal")) for r in sel)
            out[group][method] = stats
    return out


def _cell(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def table2_markdown(rows: Sequence[dict[str, str]], variant: str = "default") -> str:
    """Table 2 of means, ours above the paper's (``ours / paper``) for each group."""
    means = group_means(rows, variant)
    lines = []
    head = "| Method | " + " | ".join(
        f"{GROUP_TITLES[g]} L_path | N_co | N_cr | runs" for g in GROUPS
    )
    lines.append(head + " |")
    lines.append("|---" * (1 + 4 * len(GROUPS)) + "|")
    for method in METHODS:
        cells = [METHOD_TITLES[method]]
        for group in GROUPS:
            st = means[group][method]
            paper = PAPER_TABLE2[group][method]
            for i, name in enumerate(("L_path", "N_co", "N_cr")):
                cells.append(f"{_cell(st[name])} ({paper[i]:g})")
            runs = str(st["n"])
            if method == "tcfpp":
                runs = f"{st['n']} ({st.get('reached', 0)} reached)"
            cells.append(runs)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def table3_markdown(rows: Sequence[dict[str, str]], group: str = "s2-dots") -> str:
    """Table 3: TCFPP on one group for p_cr in {1.0, 0.5, 0.0} (ours, paper in brackets).

    The p_cr = 0.5 row is the default variant on the seeds that the other two rows were
    run with, so that all three rows compare the same trainings' seeds.
    """
    lines = [
        "| p_cr | success | L_path | N_co | N_cr |",
        "|---|---|---|---|---|",
    ]
    seeds = {r.get("seed") for r in rows if r.get("variant", "").startswith("pcr-")}
    same = [r for r in rows if r.get("seed") in seeds]
    for pcr, variant in ((1.0, "pcr-1.0"), (0.5, "default"), (0.0, "pcr-0.0")):
        st = group_means(same, variant)[group]["tcfpp"]
        paper = PAPER_TABLE3[pcr]
        succ = f"{st.get('reached', 0)}/{st['n']}" if st["n"] else "–"
        lines.append(
            f"| {pcr:g} | {succ} ({paper[0]}) | {_cell(st['L_path'])} ({paper[1]:g}) | "
            f"{_cell(st['N_co'])} ({paper[2]:g}) | {_cell(st['N_cr'])} ({paper[3]:g}) |"
        )
    return "\n".join(lines)


TARGET_LENGTH_RATIO = 1.3
"""TCFPP's plans may be at most this much longer than Dijkstra's on average [1]."""

TARGET_GOAL_FRACTION = 0.9
"""TCFPP's plans must reach the goal by tracking in at least this fraction of runs [1]."""


def _reached(row: dict[str, str] | None) -> bool:
    """The row's path reaches the goal by tracking (for TCFPP: a policy's plan does)."""
    return row is not None and _truthy(row.get("tracking_reached_goal"))


def check_targets(rows: Sequence[dict[str, str]], variant: str = "default") -> list[str]:
    """The experiment's targets, each as a line ``PASS|FAIL|N/A: ...``.

    Fewer cable–obstacle contacts than Dijkstra in each group, a length within
    :data:`TARGET_LENGTH_RATIO` of Dijkstra's, no cable–robot contact in Scenario 1, and the
    goal reached in :data:`TARGET_GOAL_FRACTION` of the runs. Every target but the last is
    judged on the runs whose plan reached the goal by tracking. Only the paper's cases
    (the frozen groups) count: the held-out and harder collections have tables of their own.
    """
    rows = [r for r in rows if r.get("group") in GROUPS]
    by_key = _by_key(rows, variant)
    tc = [r for r in _ok(rows, variant) if r.get("method") == "tcfpp"]
    out = [_contact_target(by_key, group) for group in GROUPS]
    out += [line for line in (_length_target(by_key), _s1_cable_robot_target(tc)) if line]
    if tc:
        out.append(_goal_target(tc))
    return out


def _contact_target(by_key: dict[str, dict[str, dict[str, str]]], group: str) -> str:
    # Paired: both methods on the cases where the TCFPP plan reached the goal. A Dijkstra
    # mean over every case would credit TCFPP with the contacts of cases it failed.
    pairs = [
        (_f(m["tcfpp"], "N_co"), _f(m["dijkstra"], "N_co"))
        for m in by_key.values()
        if "tcfpp" in m
        and "dijkstra" in m
        and m["tcfpp"].get("group") == group
        and _reached(m["tcfpp"])
    ]
    both = [(a, b) for a, b in pairs if a is not None and b is not None]
    if not both:
        return f"N/A: {GROUP_TITLES[group]}: TCFPP N_co < Dijkstra N_co (no runs)"
    t_co = sum(a for a, _ in both) / len(both)
    d_co = sum(b for _, b in both) / len(both)
    # Rates are steps / time: the same step count can differ in the last bits (600 and
    # 599.9999999999999 per minute), so "equal" allows a 1e-6 per-minute tolerance.
    same = math.isclose(t_co, d_co, abs_tol=_RATE_TOL)
    verdict = "PASS" if t_co < d_co and not same else "FAIL"
    tie = ""
    if same:
        tie = ": a tie, neither has any contact" if d_co <= _RATE_TOL else ": a tie"
    ties = [math.isclose(a, b, abs_tol=_RATE_TOL) for a, b in both]
    equal = sum(ties)
    fewer = sum(a < b and not t for (a, b), t in zip(both, ties, strict=True))
    plural = "s" if len(both) != 1 else ""
    return (
        f"{verdict}: {GROUP_TITLES[group]}: TCFPP N_co {t_co:.2f} < "
        f"Dijkstra N_co {d_co:.2f} on the {len(both)} case{plural} that reached the goal "
        f"(fewer on {fewer}, equal on {equal}, more on {len(both) - fewer - equal}{tie})"
    )


def _length_target(by_key: dict[str, dict[str, dict[str, str]]]) -> str | None:
    ratios = []
    for methods in by_key.values():
        t_row, d_row = methods.get("tcfpp"), methods.get("dijkstra")
        if not t_row or not d_row or not _reached(t_row):
            continue
        lt, ld = _f(t_row, "L_path"), _f(d_row, "L_path")
        if lt and ld:
            ratios.append(lt / ld)
    if not ratios:
        return None
    mean_ratio = sum(ratios) / len(ratios)
    return (
        f"{'PASS' if mean_ratio <= TARGET_LENGTH_RATIO else 'FAIL'}: TCFPP path "
        f"{100 * (mean_ratio - 1):+.1f}% longer than Dijkstra's on average over the "
        f"{len(ratios)} cases that reached the goal "
        f"(target ≤ {100 * (TARGET_LENGTH_RATIO - 1):+.0f}%)"
    )


def _s1_cable_robot_target(tc: list[dict[str, str]]) -> str | None:
    s1 = [r for r in tc if r.get("group", "").startswith("s1")]
    if not s1:
        return None
    # The target is about plans: judged on the runs that reached the goal; the attempts of
    # failed runs are counted separately for transparency.
    ok_vals = [v for v in (_f(r, "N_cr") for r in s1 if _reached(r)) if v is not None]
    every = [v for v in (_f(r, "N_cr") for r in s1) if v is not None]
    bad = sum(1 for v in ok_vals if v > 0)
    return (
        f"{'PASS' if bad == 0 and ok_vals else 'FAIL'}: no N_cr for TCFPP in Scenario 1 "
        f"({bad} of {len(ok_vals)} runs that reached the goal with N_cr > 0; "
        f"{sum(1 for v in every if v > 0)} of {len(every)} counting failed runs' attempts)"
    )


def _goal_target(tc: list[dict[str, str]]) -> str:
    reached = sum(_reached(r) for r in tc)
    frac = reached / len(tc)
    seeds = sorted({r.get("seed", "") for r in tc}, key=lambda s: (len(s), s))
    per_seed = ""
    if len(seeds) > 1:
        counts = []
        for seed in seeds:
            sel = [r for r in tc if r.get("seed", "") == seed]
            counts.append(f"seed {seed}: {sum(_reached(r) for r in sel)}/{len(sel)}")
        per_seed = "; " + ", ".join(counts)
    final = sum(_truthy(r.get("final_reached_goal")) for r in tc)
    return (
        f"{'PASS' if frac >= TARGET_GOAL_FRACTION else 'FAIL'}: goal reached by tracking in "
        f"{reached}/{len(tc)} TCFPP runs ({100 * frac:.0f}%, target "
        f"≥ {100 * TARGET_GOAL_FRACTION:.0f}%{per_seed}); by the final policy's plan in "
        f"{final}/{len(tc)}, by a snapshot's in {reached - min(final, reached)}"
    )


def _plan_cell(t: dict[str, str] | None) -> str:
    """``yes (final)``, ``yes (snapshot@N)`` or ``no``: whether the plan reaches the goal by
    tracking, and which policy's plan it is."""
    if t is None:
        return "–"
    source = t.get("plan_source") or ""
    if not _reached(t):
        return "no"
    return f"yes ({source})" if source else "yes"


def _triple(row: dict[str, str] | None) -> str:
    if row is None:
        return "–"
    return " / ".join(_cell(_f(row, name)) for name in ("L_path", "N_co", "N_cr"))


def runs_markdown(rows: Sequence[dict[str, str]], variant: str = "default") -> str:
    """Every run of a variant, one line per case and seed, in the paper's group order.

    Columns: whether the TCFPP plan reached the goal by tracking (and which policy's plan
    it is), the class the baselines were given
    (and where it came from), ``L_path / N_co / N_cr`` of each method, and the training's
    goal rate over its last 100 episodes and speed.
    """
    by_key = _by_key(rows, variant)
    order = {
        name: (gi, ni) for gi, names in enumerate(GROUPS.values()) for ni, name in enumerate(names)
    }

    def sort_key(key: str) -> tuple[int, int, int, str]:
        first = next(iter(by_key[key].values()))
        g, n = order.get(first.get("map", ""), (len(order), 0))
        seed = first.get("seed", "")
        return g, n, int(seed) if seed.isdigit() else -1, key

    lines = [
        "| case | seed | TCFPP plan reaches goal (policy) | class given to baselines | "
        + " | ".join(f"{METHOD_TITLES[m]} L / N_co / N_cr" for m in METHODS)
        + " | training goal rate | train steps/s |",
        "|---" * (6 + len(METHODS)) + "|",
    ]
    for key in sorted(by_key, key=sort_key):
        m = by_key[key]
        t = m.get("tcfpp")
        first = next(iter(m.values()))
        base = m.get("dijkstra") or m.get("voronoi") or {}
        cls = f"{base.get('signature_source', '')} {base.get('h_signature', '')}".strip()
        rate = _f(t, "train_goal_rate") if t else None
        speed = _f(t, "steps_per_s") if t else None
        cells = [
            first.get("map", ""),
            first.get("seed", ""),
            _plan_cell(t),
            cls or "–",
            *(_triple(m.get(method)) for method in METHODS),
            _cell(rate),
            "–" if speed is None else f"{speed:.0f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_fig6(
    rows: Sequence[dict[str, str]],
    results_dir: Path,
    img_dir: Path,
    *,
    variant: str = "default",
    seed: int | None = None,
) -> list[Path]:
    """Fig. 6-style figures, one PNG per group: each map with the three paths.

    Green: Homotopic Dijkstra, blue: Homotopic Voronoi, red: TCFPP (as the paper), dashed
    grey: the reference path (the training guide); the deployed cable of Scenario 2 in
    black. A variant other than ``default`` writes ``fig6-<group>-<variant>.png``, for the
    groups it has runs in only.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon as MplPolygon

    from tcfpp_core.maps import load_problem

    colours = {"dijkstra": "tab:green", "voronoi": "tab:blue", "tcfpp": "tab:red"}
    keys: dict[str, str] = {}
    for r in rows:
        if r.get("variant") != variant or r.get("method") != "tcfpp" or r.get("error"):
            continue
        if seed is not None and str(seed) != r.get("seed"):
            continue
        keys.setdefault(r["map"], r["key"])
    written = []
    img_dir.mkdir(parents=True, exist_ok=True)
    suffix = "" if variant == "default" else f"-{variant}"
    for group, names in GROUPS.items():
        if suffix and not any(n in keys for n in names):
            continue
        fig, axes = plt.subplots(1, len(names), figsize=(4 * len(names), 4.3))
        for ax, name in zip(axes, names, strict=True):
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(name, fontsize=10)
            try:
                problem = load_problem(name)
            except Exception:
                ax.text(0.5, 0.5, "map missing", ha="center", transform=ax.transAxes)
                continue
            ax.set_xlim(0, problem.map.width)
            ax.set_ylim(0, problem.map.height)
            for shape in problem.map.shapes:
                ax.add_patch(
                    MplPolygon(list(shape.exterior.coords), closed=True, fc="0.6", ec="0.3")
                )
            if problem.cable.nodes is not None:
                cx, cy = zip(*problem.cable.nodes, strict=True)
                ax.plot(cx, cy, color="k", lw=1.0, alpha=0.7)
            ax.plot(*problem.cable.base, "s", color="tab:green", ms=6)
            ax.plot(*problem.start.xy, "o", color="tab:blue", ms=7)
            ax.plot(*problem.goal.xy, "*", color="tab:red", ms=12)
            key = keys.get(name)
            rec_path = results_dir / "paths" / f"{key}.json" if key else None
            if rec_path is None or not rec_path.exists():
                ax.text(0.5, 0.02, "not run yet", ha="center", transform=ax.transAxes)
                continue
            rec = json.loads(rec_path.read_text(encoding="utf-8"))
            ref = rec.get("reference_path")
            if ref:
                rx, ry = zip(*ref, strict=True)
                ax.plot(rx, ry, "--", color="0.4", lw=1.0)
            for method in ("dijkstra", "voronoi", "tcfpp"):
                pts = rec.get("paths", {}).get(method)
                if pts:
                    px, py = zip(*pts, strict=True)
                    ax.plot(px, py, color=colours[method], lw=1.8)
        fig.suptitle(
            f"{GROUP_TITLES[group]}{f' ({variant})' if suffix else ''} — green: Dijkstra, "
            "blue: Voronoi, red: TCFPP"
        )
        fig.tight_layout()
        out = img_dir / f"fig6-{group}{suffix}.png"
        fig.savefig(out, dpi=80)
        plt.close(fig)
        written.append(out)
    return written
