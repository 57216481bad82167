"""The fast preset's figures: wall time to the plan, reached by tracking, no worse than guide.

For every problem of the chosen collections and every seed, one train-and-plan run of a
preset (``fast`` by default), one at a time in this process, exactly as a service job runs
it (:func:`~tcfpp_core.learning.pipeline.train_and_plan` with
:func:`~tcfpp_core.learning.presets.preset_params`). Printed per run: wall time from the
start of the job to the returned plan (and the process's CPU time, which a busy machine
inflates less), whether the plan reaches the goal by tracking, its
N_co and N_cr next to the tracked guide's, where the plan came from and how many training
steps it took. Then per collection and in all: median and p95 wall time, % reached and %
of cases no worse than the guide (N_co and N_cr both at most the guide's, reached or not
counting as worse). The targets are a median ≤ 30 s, p95 ≤ 90 s, ≥ 95 % reached and
≥ 95 % no worse; the ratios to them are printed. "No worse" compares N_co and N_cr per
minute, as Table 2 does; beside it, the share no worse in contact *steps* (the counts
before the per-minute normalisation: a plan with the guide's contact steps that arrives
sooner has a higher rate) is printed as a second figure, not the target.

Wall times depend on the machine, so every run also records the machine's plain-torch
cost of one gradient step of the fast preset's network (``floor_ms``, measured once per
invocation, as in ``benchmarks/training.py``), and the summary gives the median of it next
to the times: runs recorded on different machines read against it.

The collections are the harness's (``frozen``, ``heldout``, ``hard``); the harder group
runs with its own cable links (``COLLECTION_LINK``: the paper's unit links), training and
tracking alike, as in the harness.

``--jsonl`` keeps every run and makes the benchmark resumable: runs already in the file
(same collection, problem, seed and preset) are not run again but count in the summary.
``--timesteps N`` changes the preset's step budget (to ask whether a larger one helps);
such runs are recorded under the preset's name with ``@N`` appended. ``--previous`` runs
the fast preset with its earlier settings (a budget of 20,000 steps with ε decaying over
30 % of it, a check every 1,000 steps; recorded as ``fast-20k``), to compare the two on
the same problems and machine. ``--no-departure`` runs the present settings without the
departure shortcut (``tcfpp_core.learning.departure``; recorded as ``fast-nodep``), to
measure what the shortcut alone changes.

    ./dev bench fast_preset [--collections frozen heldout] [--seeds 0 1] [--preset fast]
        [--maps dots-1 ...] [--timesteps N | --previous | --no-departure]
        [--jsonl runs.jsonl]

Collections: ``frozen`` (the 20 problems of Table 2), ``heldout`` (20 problems of the same
generators with new seeds), ``fresh`` and ``fresh2`` (20 more each, new seeds again),
``hard`` (the harder Scenario 2 group). Run it on an idle
machine: the wall times are the figures.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks.training import floor_s
from tcfpp_core.learning.pipeline import PipelineParams, no_worse_than, train_and_plan
from tcfpp_core.learning.presets import PRESETS, preset_params
from tcfpp_core.maps import load_problem
from tools.experiment.cases import COLLECTION_LINK, COLLECTIONS
from tools.experiment.run import earlier_fast, with_link

TARGETS = {"median_s": 30.0, "p95_s": 90.0, "reached": 0.95, "no_worse": 0.95}


def _summary(label: str, runs: list[dict]) -> None:
    if not runs:
        return
    t = np.array([r["wall_s"] for r in runs])
    reached = float(np.mean([r["reached"] for r in runs]))
    nw = float(np.mean([r["no_worse"] for r in runs]))
    med, p95 = float(np.median(t)), float(np.percentile(t, 95))
    cpu = np.array([r.get("cpu_s", np.nan) for r in runs], dtype=float)
    counted = [r for r in runs if "no_worse_steps" in r]
    nws = float(np.mean([r["no_worse_steps"] for r in counted])) if counted else float("nan")
    floors = np.array([r.get("floor_ms", np.nan) for r in runs], dtype=float)
    floor = float(np.nanmedian(floors)) if np.isfinite(floors).any() else float("nan")
    print(
        f"{label:10} runs {len(runs):3d} | median {med:6.1f} s (target/median "
        f"{TARGETS['median_s'] / med:4.1f}) | p95 {p95:6.1f} s (target/p95 "
        f"{TARGETS['p95_s'] / p95:4.1f}) | reached {100 * reached:5.1f} % | "
        f"no worse than guide {100 * nw:5.1f} % | CPU median {np.nanmedian(cpu):6.1f} s | "
        f"no worse in contact steps {100 * nws:5.1f} % of {len(counted)} | floor "
        f"{floor:.2f} ms/step ({int(np.isfinite(floors).sum())} runs)"
    )


def _floor_ms(params: PipelineParams) -> float:
    """This machine's plain-torch cost of one gradient step of the preset's network [ms]."""
    from gymnasium import spaces

    box = spaces.Box(
        low=np.array([0.0, 0.0, -np.pi], dtype=np.float32),
        high=np.array([15.0, 15.0, np.pi], dtype=np.float32),
    )
    n = 2_000
    return 1000.0 * floor_s(params.dqn, box, n) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--collections", nargs="+", default=["frozen", "heldout"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--preset", default="fast", choices=sorted(PRESETS))
    ap.add_argument("--maps", nargs="+", default=None, help="only these problem names")
    ap.add_argument("--timesteps", type=int, default=None, help="the preset's step budget")
    ap.add_argument("--previous", action="store_true", help="the fast preset's earlier settings")
    ap.add_argument(
        "--no-departure", action="store_true", help="the present settings without the shortcut"
    )
    ap.add_argument("--jsonl", default=None, help="also append every run to this file")
    args = ap.parse_args()
    params = preset_params(args.preset)
    preset = args.preset
    if args.no_departure:
        if args.preset != "fast" or args.timesteps is not None or args.previous:
            print(
                "fast_preset: --no-departure: only with --preset fast, without --timesteps "
                "and --previous",
                file=sys.stderr,
            )
            sys.exit(2)
        assert params.fast is not None
        params = replace(params, fast=replace(params.fast, departure_max=0.0))
        preset = "fast-nodep"
    if args.previous:
        if args.preset != "fast" or args.timesteps is not None:
            print(
                "fast_preset: --previous: only with --preset fast and without --timesteps",
                file=sys.stderr,
            )
            sys.exit(2)
        params, preset = earlier_fast(params), "fast-20k"
    if args.timesteps is not None:
        if not 1 <= args.timesteps <= 10**7:
            print("fast_preset: --timesteps: must be an integer in [1, 10000000]", file=sys.stderr)
            sys.exit(2)
        params = replace(params, dqn=replace(params.dqn, total_timesteps=args.timesteps))
        preset = f"{args.preset}@{args.timesteps}"
    for coll in args.collections:
        if coll not in COLLECTIONS:
            print(
                f"fast_preset: --collections: unknown {coll!r}; known: {sorted(COLLECTIONS)}",
                file=sys.stderr,
            )
            sys.exit(2)
    floor_ms = _floor_ms(params)
    print(
        f"preset {preset}: net {list(params.dqn.net_arch)}, budget "
        f"{params.dqn.total_timesteps} steps, seeds {args.seeds}; this machine's plain-torch "
        f"gradient step {floor_ms:.2f} ms"
    )
    print(
        f"{'problem':16} {'seed':>4} {'wall s':>7} {'cpu s':>6} {'reached':>7} {'N_co':>6} "
        f"{'N_cr':>6} "
        f"{'g N_co':>6} {'g N_cr':>6} {'steps':>6} plan"
    )
    every: dict[str, list[dict]] = {}
    done: dict[tuple[str, str, int, str], dict] = {}
    if args.jsonl and Path(args.jsonl).exists():
        for line in Path(args.jsonl).read_text(encoding="utf-8").splitlines():
            if line.strip():
                r = json.loads(line)
                done[(r["collection"], r["map"], int(r["seed"]), r["preset"])] = r
    out = open(args.jsonl, "a", encoding="utf-8") if args.jsonl else None  # noqa: SIM115
    for coll in args.collections:
        names = [n for group in COLLECTIONS[coll].values() for n in group]
        if args.maps:
            names = [n for n in names if n in args.maps]
        # the harder group runs with its own links (training and tracking alike)
        link = COLLECTION_LINK.get(coll)
        run_params = params if link is None else with_link(params, link)
        for seed in args.seeds:
            for name in names:
                if (coll, name, seed, preset) in done:
                    every.setdefault(coll, []).append(done[(coll, name, seed, preset)])
                    continue
                problem = load_problem(name)
                t0, c0 = time.perf_counter(), time.process_time()
                plan = train_and_plan(problem, run_params, seed=seed)
                wall = time.perf_counter() - t0
                cpu = time.process_time() - c0
                g = plan.guide_metrics
                m = plan.metrics
                nw = bool(plan.reached_goal and (g is None or no_worse_than(m, g)))
                steps = plan.progress.timesteps if plan.progress else 0
                run = {
                    "collection": coll,
                    "map": name,
                    "seed": seed,
                    "preset": preset,
                    "wall_s": wall,
                    "cpu_s": cpu,
                    "reached": plan.reached_goal,
                    "no_worse": nw,
                    "N_co": m.n_co_per_min,
                    "N_cr": m.n_cr_per_min,
                    "guide_N_co": None if g is None else g.n_co_per_min,
                    "guide_N_cr": None if g is None else g.n_cr_per_min,
                    "steps": steps,
                    "plan_source": plan.plan_source,
                    # the departure shortcut's arc length on the chosen plan [m] (0: none)
                    "departure_m": next(
                        (t.departure_m for t in plan.tried if t.source == plan.plan_source), 0.0
                    ),
                    "n_co_steps": m.n_co_steps,
                    "n_cr_steps": m.n_cr_steps,
                    "guide_n_co_steps": None if g is None else g.n_co_steps,
                    "guide_n_cr_steps": None if g is None else g.n_cr_steps,
                    "no_worse_steps": bool(
                        plan.reached_goal
                        and (
                            g is None
                            or (m.n_co_steps <= g.n_co_steps and m.n_cr_steps <= g.n_cr_steps)
                        )
                    ),
                    "floor_ms": floor_ms,
                }
                every.setdefault(coll, []).append(run)
                gco = float("nan") if g is None else g.n_co_per_min
                gcr = float("nan") if g is None else g.n_cr_per_min
                print(
                    f"{name:16} {seed:4d} {wall:7.1f} {cpu:6.1f} {plan.reached_goal!s:>7} "
                    f"{m.n_co_per_min:6.1f} {m.n_cr_per_min:6.1f} {gco:6.1f} {gcr:6.1f} "
                    f"{steps:6d} {plan.plan_source}"
                    + (f" (departure {run['departure_m']:g} m)" if run["departure_m"] else ""),
                    flush=True,
                )
                if out is not None:
                    out.write(json.dumps(run) + "\n")
                    out.flush()
    if out is not None:
        out.close()
    for coll, runs in every.items():
        _summary(coll, runs)
    _summary("all", [r for runs in every.values() for r in runs])


if __name__ == "__main__":
    main()
