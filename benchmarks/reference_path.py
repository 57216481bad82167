"""Benchmark of the reference-path computation: both methods on the bundled maps.

Prints, per map family:

* the default method's time per reference path, warm (the per-map visibility graphs are
  cached, as in the service) and cold (graph caches dropped and the problem rebuilt
  from JSON before each run): p50 / p95;
* the Yen method's time (paper's Algorithm 1, ``--k`` paths per run, four runs per
  problem) and the ratio yen / default (warm p50 and cold);
* the cold start of ``tcfpp reference-path`` (a fresh process, wall clock);
* how the default's time grows with 5, 10, 20, 40 random rectangles.

Usage::

    .venv/bin/python benchmarks/reference_path.py                  # all maps, yen k=10
    .venv/bin/python benchmarks/reference_path.py --k 120 --maps dots-1
    .venv/bin/python benchmarks/reference_path.py --no-yen --repeats 50

Wall-clock figures depend on the machine's load; run it alone when you can.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tcfpp_core.exceptions import InvalidProblem, NoPath  # noqa: E402
from tcfpp_core.homotopy import visibility  # noqa: E402
from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path  # noqa: E402
from tcfpp_core.maps import list_maps, load_map_dict  # noqa: E402
from tcfpp_core.problem import Problem, problem_from_dict, problem_to_dict  # noqa: E402


def _pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    if not s:
        return math.nan
    i = min(len(s) - 1, max(0, math.ceil(q / 100 * len(s)) - 1))
    return s[i]


def _drop_caches() -> None:
    visibility.clear_graph_cache()
    from tcfpp_core.homotopy import yen

    yen._build_grid.cache_clear()


def _time(fn, *args) -> float:  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t


def _default_times(data: dict, repeats: int) -> tuple[list[float], list[float]]:
    cold = []
    for _ in range(max(1, repeats // 5)):
        _drop_caches()
        t = time.perf_counter()
        compute_reference_path(problem_from_dict(data))
        cold.append(time.perf_counter() - t)
    problem = problem_from_dict(data)
    compute_reference_path(problem)
    warm = [_time(compute_reference_path, problem) for _ in range(repeats)]
    return cold, warm


def _cli_cold(name: str, runs: int) -> list[float]:
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(load_map_dict(name), f)
    exe = str(Path(sys.executable).with_name("tcfpp"))
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run([exe, "reference-path", f.name], check=True, capture_output=True)
        out.append(time.perf_counter() - t)
    Path(f.name).unlink()
    return out


def _random_problem(n: int, rng: random.Random) -> Problem:
    while True:
        obstacles = []
        for _ in range(n):
            w, h = rng.uniform(0.3, 1.5), rng.uniform(0.3, 1.5)
            x, y = rng.uniform(0, 10 - w), rng.uniform(0, 10 - h)
            obstacles.append({"type": "rectangle", "min": [x, y], "max": [x + w, y + h]})
        y0 = rng.uniform(0.6, 9.4)
        data = {
            "map": {"width": 10.0, "height": 10.0, "obstacles": obstacles},
            "robot": {"radius": 0.5},
            "start": {"x": 0.6, "y": y0},
            "goal": {"x": 9.4, "y": rng.uniform(0.6, 9.4)},
            "cable": {"base": [0.3, y0], "length": 20.0},
        }
        try:
            p = problem_from_dict(data)
            compute_reference_path(p)
            return p
        except (InvalidProblem, NoPath):
            continue


FIG3_PROBLEM = {
    "map": {
        "width": 10.0,
        "height": 10.0,
        "obstacles": [{"type": "rectangle", "min": [4.0, 4.0], "max": [6.0, 6.0]}],
    },
    "robot": {"radius": 0.5},
    "start": {"x": 8.0, "y": 5.0},
    "goal": {"x": 2.0, "y": 3.0},
    "cable": {
        "base": [2.0, 5.0],
        "length": 9.0,
        "nodes": [[2.0, 5.0], [3.5, 7.0], [6.5, 7.0], [8.0, 5.0]],
    },
}
"""The Fig. 3-like walk-through of tests/test_homotopy_reference.py."""


def _figure(out: Path) -> None:
    """Draw the Fig. 3-like walk-through: candidates and the taut cables they imply."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tcfpp_core.homotopy.hsearch import shortest_path_in_class

    problem = problem_from_dict(FIG3_PROBLEM)
    res = compute_reference_path(problem)
    fig, ax = plt.subplots(figsize=(6, 6))
    for shape in problem.map.shapes:
        ax.fill(*shape.exterior.xy, color="0.6")
    for x, y in problem.map.anchors:
        ax.annotate("", (x, 10), (x, y), arrowprops={"arrowstyle": "->", "color": "green"})
    cx, cy = zip(*problem.cable_polyline, strict=True)
    ax.plot(cx, cy, color="0.3", lw=3, alpha=0.5, label="current cable, h = [1]")
    colours = ["tab:red", "tab:blue", "tab:purple"]
    for c, col in zip(res.candidates, colours, strict=False):
        px, py = zip(*c.path, strict=True)
        tag = "chosen" if c.feasible else "infeasible"
        ax.plot(px, py, color=col, lw=2, label=f"candidate h = {list(c.h_signature)} ({tag})")
        taut = shortest_path_in_class(
            problem.map, 0.0, problem.cable.base, problem.goal.xy, c.cable_h_signature
        )
        tx, ty = zip(*taut, strict=True)
        ax.plot(
            tx,
            ty,
            color=col,
            lw=1,
            ls="--",
            label=f"taut cable {list(c.cable_h_signature)}: {c.required_cable_length:.2f} m",
        )
    for p, name in (
        (problem.cable.base, "base"),
        (problem.start.xy, "start"),
        (problem.goal.xy, "goal"),
    ):
        ax.plot(*p, "ko")
        ax.annotate(name, p, textcoords="offset points", xytext=(5, 5))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.set_aspect("equal")
    ax.set_title(f"Algorithm 2 with L_cable = {problem.cable.length:g} m")
    ax.legend(loc="lower right", fontsize=7)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print(f"figure written to {out}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default="", help="comma-separated names or families (all)")
    ap.add_argument("--k", type=int, default=10, help="paths per Yen run (paper: 120)")
    ap.add_argument("--repeats", type=int, default=20, help="warm runs per map (default)")
    ap.add_argument("--no-yen", action="store_true", help="skip the Yen method")
    ap.add_argument("--cli-runs", type=int, default=5, help="cold CLI runs")
    ap.add_argument("--growth-runs", type=int, default=10, help="random maps per count")
    ap.add_argument("--figure", type=Path, help="only draw the Fig. 3-like example here")
    args = ap.parse_args()
    if args.figure:
        _figure(args.figure)
        return 0

    infos = list_maps()
    if args.maps:
        want = {w.strip() for w in args.maps.split(",") if w.strip()}
        infos = [m for m in infos if m.name in want or m.family in want]
    print(f"python {sys.version.split()[0]}; {len(infos)} maps; yen k={args.k}")

    fam_cold: dict[str, list[float]] = defaultdict(list)
    fam_warm: dict[str, list[float]] = defaultdict(list)
    fam_yen: dict[str, list[float]] = defaultdict(list)
    fam_ratio: dict[str, list[float]] = defaultdict(list)
    fam_ratio_cold: dict[str, list[float]] = defaultdict(list)
    print(f"\n{'map':<16}{'cold ms':>9}{'warm p50':>10}{'yen s':>9}{'yen/def':>10}  classes")
    for info in infos:
        data = load_map_dict(info.name)
        cold, warm = _default_times(data, args.repeats)
        key = f"{info.family} s{info.scenario}"
        fam_cold[key] += cold
        fam_warm[key] += warm
        res = compute_reference_path(problem_from_dict(data))
        yen_s = math.nan
        agree = ""
        if not args.no_yen:
            _drop_caches()
            t0 = time.perf_counter()
            yres = compute_reference_path(
                problem_from_dict(data), HomotopyParams(method="yen", k=args.k)
            )
            yen_s = time.perf_counter() - t0
            if yres.feasible and res.length:
                same = "same class" if yres.h_signature == res.h_signature else "OTHER class"
                agree = f"  yen: {same}, length x{(yres.length or math.nan) / res.length:.3f}"
            else:
                agree = f"  yen: feasible={yres.feasible}"
            fam_yen[key].append(yen_s)
            fam_ratio[key].append(yen_s / statistics.median(warm))
            fam_ratio_cold[key].append(yen_s / statistics.median(cold))
        print(
            f"{info.name:<16}{1e3 * statistics.median(cold):9.1f}"
            f"{1e3 * statistics.median(warm):10.2f}{yen_s:9.2f}"
            f"{yen_s / statistics.median(warm):10.0f}  {res.h_signature}{agree}"
        )

    print("\nper family (default: ms; yen: s)")
    print(
        f"{'family':<14}{'warm p50':>9}{'warm p95':>9}{'cold p50':>9}{'cold p95':>9}"
        f"{'yen p50':>9}{'yen/warm':>10}{'yen/cold':>10}"
    )
    for key in fam_warm:
        print(
            f"{key:<14}{1e3 * _pct(fam_warm[key], 50):9.2f}{1e3 * _pct(fam_warm[key], 95):9.2f}"
            f"{1e3 * _pct(fam_cold[key], 50):9.1f}{1e3 * _pct(fam_cold[key], 95):9.1f}"
            f"{_pct(fam_yen[key], 50):9.2f}{_pct(fam_ratio[key], 50):10.0f}"
            f"{_pct(fam_ratio_cold[key], 50):10.0f}"
        )
    allw = [x for v in fam_warm.values() for x in v]
    allc = [x for v in fam_cold.values() for x in v]
    print(
        f"{'all':<14}{1e3 * _pct(allw, 50):9.2f}{1e3 * _pct(allw, 95):9.2f}"
        f"{1e3 * _pct(allc, 50):9.1f}{1e3 * _pct(allc, 95):9.1f}"
    )

    if args.cli_runs and infos:
        t = _cli_cold(infos[0].name, args.cli_runs)
        print(
            f"\n`tcfpp reference-path` cold start on {infos[0].name}: "
            f"median {statistics.median(t):.3f} s, max {max(t):.3f} s ({len(t)} runs)"
        )

    if args.growth_runs:
        print("\ngrowth with obstacle count (random rectangles, 10 m x 10 m, r = 0.5 m)")
        print(f"{'n':>4}{'warm p50 ms':>13}{'warm p95 ms':>13}{'cold p50 ms':>13}{'graph V':>9}")
        rng = random.Random(0)
        for n in (5, 10, 20, 40):
            warm, cold, nv = [], [], []
            for _ in range(args.growth_runs):
                p = _random_problem(n, rng)
                _drop_caches()
                q = problem_from_dict(problem_to_dict(p))
                cold.append(_time(compute_reference_path, q))
                warm += [_time(compute_reference_path, q) for _ in range(5)]
                nv.append(visibility.visibility_graph(q.map, 0.5).n_vertices)
            print(
                f"{n:>4}{1e3 * _pct(warm, 50):13.2f}{1e3 * _pct(warm, 95):13.2f}"
                f"{1e3 * _pct(cold, 50):13.1f}{statistics.median(nv):9.0f}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
