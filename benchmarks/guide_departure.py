"""The departure shortcut applied to the guide: how much of the plans' gain it gives alone.

The fast preset straightens a plan's first metres when tracking shows fewer contact steps
(``tcfpp_core.learning.departure``). The shortcut needs no learning, so it can straighten
the guide itself. For every problem of the chosen collections this tracks the guide, as
Table 2's *Guide* row does, then the guide with the fast preset's shortcut. It prints both,
and how many problems the shortcut improves. With ``--runs`` (a ``benchmarks/fast_preset.py``
JSONL file) it also counts the runs no worse than the guide and no worse than the
straightened guide, each compared per minute as the target is.

    ./dev bench guide_departure [--collections frozen heldout fresh fresh2]
        [--runs docs/results/fast-preset-departure.jsonl]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from tcfpp_core.homotopy import compute_reference_path
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.learning.departure import shortcut_departure
from tcfpp_core.learning.guide import guide_path
from tcfpp_core.learning.pipeline import no_worse_than
from tcfpp_core.learning.presets import preset_params
from tcfpp_core.learning.rollout import PlannedPath
from tcfpp_core.maps import load_problem
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.metrics import Metrics
from tools.experiment.cases import COLLECTION_LINK, COLLECTIONS

PARAMS = preset_params("fast")
"""The fast preset: its guide, tracking and shortcut settings."""


def guide_both_ways(name: str) -> tuple[Metrics, Metrics, float]:
    """The tracked guide's metrics, the straightened guide's and the arc length taken."""
    params = PARAMS
    assert params.fast is not None
    problem = load_problem(name)
    ref = compute_reference_path(problem)
    assert ref.reference_path is not None and ref.h_signature is not None
    path = tuple(guide_path(problem, ref.h_signature, ref.reference_path, params.guide))
    plain = evaluate_path(problem, path, params.track_sim).metrics
    as_plan = PlannedPath(
        path=path,
        raw_path=path,
        reached_goal=True,
        collision=False,
        steps=0,
        termination="goal",
        h_signature=h_signature(path, problem.map.anchors),
    )
    _, straight, s = shortcut_departure(
        problem, as_plan, plain, params.track_sim, params.fast.departure_distances
    )
    return plain, straight, s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collections", nargs="+", default=["frozen", "heldout", "fresh", "fresh2"])
    ap.add_argument("--runs", default=None, help="a fast_preset.py JSONL file to compare")
    args = ap.parse_args()
    for coll in args.collections:
        if coll not in COLLECTIONS or coll in COLLECTION_LINK:
            known = sorted(c for c in COLLECTIONS if c not in COLLECTION_LINK)
            print(
                f"guide_departure: --collections: unknown {coll!r}; known: {known}",
                file=sys.stderr,
            )
            sys.exit(2)
    runs: list[dict] = []
    if args.runs is not None:
        try:
            text = Path(args.runs).read_text(encoding="utf-8")
            runs = [json.loads(line) for line in text.splitlines() if line.strip()]
        except (OSError, ValueError) as e:
            print(f"guide_departure: --runs: cannot read {args.runs}: {e}", file=sys.stderr)
            sys.exit(2)
    t0 = time.perf_counter()
    straightened: dict[str, Metrics] = {}
    print(f"{'problem':16} {'N_co':>6} {'N_cr':>6} {'-> N_co':>7} {'-> N_cr':>7} {'s [m]':>5}")
    for coll in args.collections:
        names = [n for group in COLLECTIONS[coll].values() for n in group]
        improved = 0
        for name in names:
            plain, straight, s = guide_both_ways(name)
            straightened[name] = straight
            improved += s > 0
            print(
                f"{name:16} {plain.n_co_per_min:6.1f} {plain.n_cr_per_min:6.1f} "
                f"{straight.n_co_per_min:7.1f} {straight.n_cr_per_min:7.1f} {s:5g}"
            )
        print(f"{coll}: the shortcut improves the guide on {improved} of {len(names)} problems")
    if runs:
        counted = [r for r in runs if r["map"] in straightened]
        plain_nw = sum(bool(r["no_worse"]) for r in counted)
        straight_nw = sum(
            bool(r["reached"])
            and no_worse_than(
                _rates(r["N_co"], r["N_cr"], straightened[r["map"]]), straightened[r["map"]]
            )
            for r in counted
        )
        n = len(counted)
        print(
            f"{args.runs}: {n} runs; no worse than the guide {plain_nw} "
            f"({100 * plain_nw / max(n, 1):.1f} %), no worse than the straightened guide "
            f"{straight_nw} ({100 * straight_nw / max(n, 1):.1f} %)"
        )
    print(f"({time.perf_counter() - t0:.1f} s)")


def _rates(n_co: float, n_cr: float, like: Metrics) -> Metrics:
    """A run's recorded per-minute rates as metrics ``no_worse_than`` can compare."""
    return replace(like, n_co_per_min=float(n_co), n_cr_per_min=float(n_cr))


if __name__ == "__main__":
    main()
