"""The complete Table 2: every row, success counted apart, 95 % bootstrap intervals, paired
per-case comparisons and the sensitivity table, from the experiment CSV.

* Rows (:data:`~tools.experiment.cases.ROW_METHODS`): Homotopic Dijkstra, Homotopic
  Voronoi, the guide tracked alone (no learning), TCFPP-paper (trained on Algorithm 2's
  shortest path), TCFPP (trained on the guide) and TCFPP-fast.
* Columns: runs; success by tracking (``tracking_reached_goal``: the tracked path ends at
  the goal), and for the learners the final policy's success next to the selected plan's;
  L_path, N_co, N_cr (means over the runs whose tracking reached the goal: a failed
  attempt's contacts say nothing about the planner); the wall time to the plan (learners:
  ``train_s``, the whole train-and-plan run).
* Intervals: 95 % percentile bootstrap (``scipy.stats.bootstrap``, 2,000 resamples, fixed
  seed) of the mean over the runs, i.e. over seeds and cases together.
* Paired comparisons: each learner run against Dijkstra and against the guide on the same
  case and seed: mean difference with its interval, and how many runs are no worse on
  both contact counts.

The baselines' rows come from the ``tcfpp`` learner's runs when there are any (they are
given its plan's class, as in §6.3), else from the runs of the learner named in the table.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from tools.experiment.cases import (
    COLLECTIONS,
    GROUP_TITLES,
    LEARNERS,
    METHOD_TITLES,
    ROW_METHODS,
    SENSITIVITY,
)

__all__ = [
    "bootstrap_mean",
    "learner_of",
    "paired_markdown",
    "select_rows",
    "sensitivity_markdown",
    "table2_complete_markdown",
]

_RESAMPLES = 2000
_TOL = 1e-6


def learner_of(key: str) -> str:
    """The learner of a run key (``map.variant.tN.sS`` is ``tcfpp``)."""
    parts = key.split(".")
    return parts[2] if len(parts) == 5 and parts[2] in LEARNERS else "tcfpp"


def _f(row: dict[str, str], name: str) -> float | None:
    try:
        v = float(row.get(name, ""))
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _true(v: Any) -> bool:
    return str(v).strip().lower() in ("true", "1", "yes")


def bootstrap_mean(values: Sequence[float]) -> tuple[float, float, float] | None:
    """(mean, low, high): the mean and its 95 % percentile bootstrap interval; ``None`` for
    no values. One value, or all equal, gives a zero-width interval."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return None
    m = float(x.mean())
    if x.size == 1 or float(np.ptp(x)) == 0.0:
        return m, m, m
    from scipy.stats import bootstrap

    res = bootstrap(
        (x,),
        np.mean,
        confidence_level=0.95,
        n_resamples=_RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(0),
    )
    ci = res.confidence_interval
    return m, float(ci.low), float(ci.high)


def _ci(values: Sequence[float], digits: int = 2, pct: bool = False) -> str:
    b = bootstrap_mean(values)
    if b is None:
        return "–"
    k = 100.0 if pct else 1.0
    m, lo, hi = (v * k for v in b)
    d = 0 if pct else digits
    return f"{m:.{d}f} [{lo:.{d}f}, {hi:.{d}f}]"


def select_rows(
    rows: Sequence[dict[str, str]], variant: str, groups: Sequence[str]
) -> dict[str, list[dict[str, str]]]:
    """method -> the finished rows of ``variant`` in ``groups`` that make its table row."""
    ok = [
        r
        for r in rows
        if r.get("variant") == variant and not r.get("error") and r.get("group") in groups
    ]
    out: dict[str, list[dict[str, str]]] = {m: [] for m in ROW_METHODS}
    have_tcfpp = any(r.get("method") == "tcfpp" for r in ok)
    seen_guide: set[tuple[str, str]] = set()
    for r in ok:
        method = r.get("method", "")
        learner = learner_of(r.get("key", ""))
        if method in LEARNERS:
            out[method].append(r)
        elif method in ("dijkstra", "voronoi"):
            if learner == "tcfpp" or not have_tcfpp:
                out[method].append(r)
        elif method == "guide":
            case = (r.get("map", ""), r.get("seed", ""))
            if case not in seen_guide:  # the same guide in every learner's run
                seen_guide.add(case)
                out[method].append(r)
    return out


def _reached(rows: Sequence[dict[str, str]]) -> list[dict[str, str]]:
    return [r for r in rows if _true(r.get("tracking_reached_goal"))]


def _cells(method: str, rows: list[dict[str, str]]) -> list[str]:
    n = len(rows)
    if n == 0:
        return ["0", *["–"] * 6]
    reached = _reached(rows)
    succ = f"{len(reached)}/{n}"
    final = "–"
    wall = "–"
    if method in LEARNERS:
        fin = sum(_true(r.get("final_reached_goal")) for r in rows)
        final = f"{fin}/{n}"
        wall = _ci([v for r in rows if (v := _f(r, "train_s")) is not None], 1)
    vals = {
        k: [v for r in reached if (v := _f(r, k)) is not None] for k in ("L_path", "N_co", "N_cr")
    }
    return [str(n), succ, final, _ci(vals["L_path"]), _ci(vals["N_co"]), _ci(vals["N_cr"]), wall]


def table2_complete_markdown(
    rows: Sequence[dict[str, str]], collection: str = "frozen", variant: str = "default"
) -> str:
    """The complete Table 2 of a collection (see the module doc)."""
    groups = _group_names(collection)
    lines = [
        f"Collection: {collection}; variant: {variant}. Means over the runs whose tracking "
        "reached the goal, with 95 % bootstrap intervals over seeds and cases; success "
        "counts every run (selected plan = the pipeline's plan; final = the final policy's "
        "own plan).",
        "",
    ]
    for group in groups:
        sel = select_rows(rows, variant, [group])
        if not any(sel.values()):
            continue
        lines += [
            f"**{GROUP_TITLES.get(group.split('/')[-1], group)}** ({group})",
            "",
            "| method | runs | success by tracking | final-policy success | L_path [m] | "
            "N_co [1/min] | N_cr [1/min] | wall time to plan [s] |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for method in ROW_METHODS:
            lines.append(
                f"| {METHOD_TITLES[method]} | " + " | ".join(_cells(method, sel[method])) + " |"
            )
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def _group_names(collection: str) -> list[str]:
    groups = list(COLLECTIONS[collection])
    return groups if collection == "frozen" else [f"{collection}/{g}" for g in groups]


def _pairs(
    sel: dict[str, list[dict[str, str]]],
    ok: Sequence[dict[str, str]],
    learner: str,
    against: str,
) -> list[tuple[dict[str, str], dict[str, str]]]:
    """(learner row, reference row) per run, the reference of the same case and seed (and,
    for a baseline, of the same run: it was given that run's class)."""
    if against == "guide":
        ref = {(r.get("map"), r.get("seed")): r for r in sel["guide"]}
        return [
            (r, ref[(r.get("map"), r.get("seed"))])
            for r in sel[learner]
            if (r.get("map"), r.get("seed")) in ref
        ]
    by_key = {r.get("key"): r for r in ok if r.get("method") == against}
    by_case = {(r.get("map"), r.get("seed")): r for r in sel[against]}
    out = []
    for r in sel[learner]:
        other = by_key.get(r.get("key")) or by_case.get((r.get("map"), r.get("seed")))
        if other is not None:
            out.append((r, other))
    return out


def paired_markdown(
    rows: Sequence[dict[str, str]], collection: str = "frozen", variant: str = "default"
) -> str:
    """Each learner against Dijkstra and against the guide, run by run (same case, seed)."""
    groups = _group_names(collection)
    sel = select_rows(rows, variant, groups)
    ok = [
        r
        for r in rows
        if r.get("variant") == variant and not r.get("error") and r.get("group") in groups
    ]
    lines = [
        f"Collection: {collection}; variant: {variant}. Pairs where both reached the goal by "
        "tracking; differences learner − reference, means with 95 % bootstrap intervals; "
        "no worse: N_co and N_cr both at most the reference's.",
        "",
        "| learner | against | pairs (both reached) | ΔL_path [m] | ΔN_co [1/min] | "
        "ΔN_cr [1/min] | no worse | better on N_co + N_cr |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for learner in LEARNERS:
        for against in ("dijkstra", "guide"):
            pairs = _pairs(sel, ok, learner, against)
            both = [
                (a, b)
                for a, b in pairs
                if _true(a.get("tracking_reached_goal")) and _true(b.get("tracking_reached_goal"))
            ]
            if not pairs:
                continue

            def diff(
                k: str, both: list[tuple[dict[str, str], dict[str, str]]] = both
            ) -> list[float]:
                return [
                    (_f(a, k) or 0.0) - (_f(b, k) or 0.0)
                    for a, b in both
                    if _f(a, k) is not None and _f(b, k) is not None
                ]

            co, cr = diff("N_co"), diff("N_cr")
            nw = sum(1 for x, y in zip(co, cr, strict=True) if x <= _TOL and y <= _TOL)
            better = sum(1 for x, y in zip(co, cr, strict=True) if x + y < -_TOL)
            lines.append(
                f"| {METHOD_TITLES[learner]} | {METHOD_TITLES[against]} | "
                f"{len(both)}/{len(pairs)} | "
                f"{_ci(diff('L_path'))} | {_ci(co)} | {_ci(cr)} | {nw}/{len(both)} | "
                f"{better}/{len(both)} |"
            )
    return "\n".join(lines) + "\n"


def sensitivity_markdown(rows: Sequence[dict[str, str]], collection: str = "frozen") -> str:
    """Per sensitivity dimension: the default and its variants, every row method, over all
    groups of the collection: success by tracking, N_co and N_cr (intervals as above)."""
    groups = _group_names(collection)
    lines = [f"Collection: {collection}, all groups together.", ""]
    stat: Callable[[list[dict[str, str]], str], str] = lambda rs, k: _ci(  # noqa: E731
        [v for r in _reached(rs) if (v := _f(r, k)) is not None]
    )
    for title, variants in SENSITIVITY.items():
        lines += [
            f"**{title}**",
            "",
            "| variant | method | runs | success by tracking | N_co [1/min] | N_cr [1/min] |",
            "|---|---|---|---|---|---|",
        ]
        for variant in ("default", *variants):
            sel = select_rows(rows, variant, groups)
            for method in ROW_METHODS:
                rs = sel[method]
                if not rs:
                    continue
                lines.append(
                    f"| {variant} | {METHOD_TITLES[method]} | {len(rs)} | "
                    f"{len(_reached(rs))}/{len(rs)} | {stat(rs, 'N_co')} | {stat(rs, 'N_cr')} |"
                )
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"
