"""Benchmark of real maps: import, and reference paths cold and warm on imported maps.

Prints, for the warehouse map (30 m x 50 m at 0.05 m, 100+ obstacles) and the TurtleBot3
sandbox (``tests/data/maps``):

* import time of the map_server map (YAML + PGM to a planning map), p50;
* the reference path cold (every cache dropped and the problem parsed again before the
  run: visibility graphs, terminals, clearance field), p50 over the goals;
* the reference path warm (the map's graphs cached, as in the service; a new goal each
  run), p50 and p95;

each wall clock and, in parentheses, the process's CPU time (``time.process_time``),
which a loaded machine inflates far less;

and for the bundled maps the warm p50 with the reference figure it must not exceed
(``--bundled-reference-ms``, today's 1.7 ms) and their ratio. Targets (docs/real-maps.md):
warehouse import <= 2 s, cold <= 1 s, warm p50 <= 100 ms.

Usage::

    .venv/bin/python benchmarks/maps.py
    .venv/bin/python benchmarks/maps.py --repeats 10 --cold-runs 5
    .venv/bin/python benchmarks/maps.py --figure docs/img/real-map-sandbox.png

Wall-clock figures depend on the machine's load; run it alone when you can.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tcfpp_core.geometry import clearance  # noqa: E402
from tcfpp_core.homotopy import visibility  # noqa: E402
from tcfpp_core.homotopy.reference import compute_reference_path  # noqa: E402
from tcfpp_core.maps import list_maps, load_map_dict  # noqa: E402
from tcfpp_core.maps.mapio import import_map_server  # noqa: E402
from tcfpp_core.problem import problem_from_dict  # noqa: E402

DATA = ROOT / "tests" / "data" / "maps"

# start, cable base and goals in each map's frame (grid frame shifted by the origin)
WAREHOUSE = {
    "file": "warehouse.yaml",
    "start": (-3.5, -8.5),
    "base": (-3.8, -9.0),
    "length": 80.0,
    "robot": {"radius": 0.5},
    "goals": [(4.75 - 5.0, 4.9 + 3 * k - 10.0) for k in (2, 6, 10, 13)]
    + [(14.75 - 5.0, 4.9 + 3 * k - 10.0) for k in (3, 8, 12)]
    + [(24.75 - 5.0, 4.9 + 3 * k - 10.0) for k in (1, 5, 9)],
}
SANDBOX = {
    "file": "tb3_sandbox.yaml",
    "start": (-1.6, -0.55),
    "base": (-1.6, -1.6),
    "length": 12.0,
    "robot": {"radius": 0.15},
    "goals": [(0.55, 0.55), (-0.55, 0.55), (0.55, -0.55), (-0.55, -0.55), (0.0, 0.55), (1.6, 0.55)],
}


def _pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, round(q / 100 * (len(s) - 1))))]


def _drop_caches() -> None:
    visibility.clear_graph_cache()
    clearance.clearance_field.cache_clear()


def _read(spec: dict[str, Any]) -> tuple[str, bytes]:
    yaml_path = DATA / spec["file"]
    text = yaml_path.read_text()
    image = (DATA / yaml_path.with_suffix(".pgm").name).read_bytes()
    return text, image


def _problem(spec: dict[str, Any], map_obj: dict[str, Any], goal: tuple[float, float]) -> Any:
    return problem_from_dict(
        {
            "map": map_obj,
            "robot": spec["robot"],
            "start": {"x": spec["start"][0], "y": spec["start"][1]},
            "goal": {"x": goal[0], "y": goal[1]},
            "cable": {"base": list(spec["base"]), "length": spec["length"]},
        }
    )


def bench_map(name: str, spec: dict[str, Any], repeats: int, cold_runs: int) -> dict[str, float]:
    text, image = _read(spec)
    imports = []
    for _ in range(3):
        t = time.perf_counter()
        imported = import_map_server(text, image)
        imports.append(time.perf_counter() - t)
    map_obj = imported.map
    goals = spec["goals"]
    cold, cold_cpu = [], []
    for i in range(cold_runs):
        _drop_caches()
        goal = goals[i % len(goals)]
        t, c = time.perf_counter(), time.process_time()
        result = compute_reference_path(_problem(spec, map_obj, goal))
        cold.append(time.perf_counter() - t)
        cold_cpu.append(time.process_time() - c)
        assert result.feasible, (name, goal)
    warm, warm_cpu = [], []
    complete = 0
    for _ in range(repeats):
        for goal in goals:
            problem = _problem(spec, map_obj, goal)
            t, c = time.perf_counter(), time.process_time()
            result = compute_reference_path(problem)
            warm.append(time.perf_counter() - t)
            warm_cpu.append(time.process_time() - c)
            complete += int(result.complete)
    words = [
        len(compute_reference_path(_problem(spec, map_obj, g)).h_signature or ()) for g in goals
    ]
    print(
        f"{name:10s} obstacles {len(map_obj['obstacles']):4d}  import p50 "
        f"{statistics.median(imports):6.3f} s  cold p50 {statistics.median(cold):6.3f} s "
        f"(cpu {statistics.median(cold_cpu):6.3f} s)  warm p50 "
        f"{1e3 * statistics.median(warm):7.1f} ms (cpu {1e3 * statistics.median(warm_cpu):7.1f}"
        f" ms)  p95 {1e3 * _pct(warm, 95):7.1f} ms  complete {complete}/{len(warm)}  "
        f"longest word {max(words)} letters"
    )
    return {"import": statistics.median(imports), "cold": statistics.median(cold)}


def bench_bundled(repeats: int, reference_ms: float) -> None:
    warm, warm_cpu = [], []
    for info in list_maps():
        problem = problem_from_dict(load_map_dict(info.name))
        compute_reference_path(problem)
        for _ in range(repeats):
            t, c = time.perf_counter(), time.process_time()
            compute_reference_path(problem)
            warm.append(time.perf_counter() - t)
            warm_cpu.append(time.process_time() - c)
    p50 = 1e3 * statistics.median(warm)
    print(
        f"bundled    {len(list_maps())} maps  warm p50 {p50:.2f} ms (cpu "
        f"{1e3 * statistics.median(warm_cpu):.2f} ms)  p95 {1e3 * _pct(warm, 95):.2f} ms  "
        f"reference {reference_ms:.2f} ms  ratio {p50 / reference_ms:.2f}"
    )


def draw_sandbox(out: Path) -> None:
    """The imported sandbox (in its map frame), its reference path and guide to one goal."""
    from tcfpp_core.viz.render import RenderOptions, render_png

    text, image = _read(SANDBOX)
    map_obj = import_map_server(text, image).map
    problem = _problem(SANDBOX, map_obj, (0.55, 0.55))
    result = compute_reference_path(problem)
    assert result.reference_path is not None and result.guide is not None
    render_png(
        problem,
        out,
        path=result.reference_path,
        paths=[("guide", result.guide)],
        options=RenderOptions(
            title="tb3_sandbox imported (map frame, origin (-10, -10) m); r = 0.15 m, "
            "clearance 0.1 m",
            width=900,
            height=900,
        ),
    )
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5, help="warm runs per goal")
    ap.add_argument("--cold-runs", type=int, default=5, help="cold runs per map")
    ap.add_argument("--bundled-repeats", type=int, default=20, help="warm runs per bundled map")
    ap.add_argument(
        "--bundled-reference-ms", type=float, default=1.7, help="today's bundled warm p50 [ms]"
    )
    ap.add_argument("--figure", type=Path, help="only draw the sandbox example here (PNG)")
    args = ap.parse_args(argv)
    if args.figure:
        draw_sandbox(args.figure)
        return 0
    bench_map("warehouse", WAREHOUSE, args.repeats, args.cold_runs)
    bench_map("sandbox", SANDBOX, args.repeats, args.cold_runs)
    bench_bundled(args.bundled_repeats, args.bundled_reference_ms)
    return 0


if __name__ == "__main__":
    sys.exit(main())
