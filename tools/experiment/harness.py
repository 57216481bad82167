"""The experiment driver: resumable, parallel runs of :func:`~.run.run_spec` into a CSV.

Resuming: a run whose learner row is already in the CSV without an error is skipped, so
an interrupted experiment restarted with the same arguments continues where it stopped.
Rows of a run that failed are appended again when it is retried; readers keep the last row
per ``(key, method)``.

Parallelism: runs go to ``jobs`` worker processes (``spawn``: no torch state is inherited
across a fork), each with one torch thread; only the parent writes the CSV, one run at a
time, flushing after each, so a kill loses at most the runs in flight.
"""

from __future__ import annotations

import csv
import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any

from tcfpp_core.exceptions import InvalidOption
from tools.experiment.cases import LEARNERS, RunSpec
from tools.experiment.run import CSV_FIELDS, guide_row, run_spec

__all__ = ["add_guide_rows", "completed_keys", "pending_specs", "read_rows", "run_experiment"]


def read_rows(csv_path: Path) -> list[dict[str, str]]:
    """All rows, keeping only the last one per ``(key, method)``."""
    if not csv_path.exists():
        return []
    with csv_path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    last: dict[tuple[str, str], dict[str, str]] = {}
    for row in rows:
        last[(row.get("key", ""), row.get("method", ""))] = row
    return list(last.values())


def completed_keys(csv_path: Path) -> set[str]:
    """Keys of runs whose learner row (``tcfpp``, ``tcfpp-paper``, ``tcfpp-fast``) is
    present without an error."""
    return {
        r["key"] for r in read_rows(csv_path) if r.get("method") in LEARNERS and not r.get("error")
    }


def pending_specs(specs: Sequence[RunSpec], csv_path: Path) -> list[RunSpec]:
    """The specs not yet completed in ``csv_path``."""
    done = completed_keys(csv_path)
    return [s for s in specs if s.key not in done]


def _append(csv_path: Path, rows: list[dict[str, Any]]) -> None:
    new = not csv_path.exists() or csv_path.stat().st_size == 0
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    with csv_path.open("a", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(CSV_FIELDS), extrasaction="ignore")
        if new:
            writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, "") for k in CSV_FIELDS})
        fh.flush()


def spec_of(row: dict[str, str]) -> RunSpec:
    """The :class:`RunSpec` of a CSV row (its learner read from the key)."""
    parts = row["key"].split(".")
    learner = parts[2] if len(parts) == 5 and parts[2] in LEARNERS else "tcfpp"
    return RunSpec(
        row["group"],
        row["map"],
        int(row["seed"]),
        row.get("variant") or "default",
        int(row["timesteps"]),
        learner,
    )


def add_guide_rows(csv_path: Path) -> int:
    """Append a ``guide`` row to every finished run that has none; returns how many."""
    rows = read_rows(csv_path)
    have = {r["key"] for r in rows if r.get("method") == "guide" and not r.get("error")}
    todo = [
        r
        for r in rows
        if r.get("method") in LEARNERS and not r.get("error") and r["key"] not in have
    ]
    for r in todo:
        _append(csv_path, [guide_row(spec_of(r))])
    return len(todo)


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)


def run_experiment(
    specs: Sequence[RunSpec],
    csv_path: Path,
    out_dir: Path,
    policy_dir: Path,
    *,
    jobs: int = 1,
    on_start: Callable[[RunSpec], None] | None = None,
    on_done: Callable[[RunSpec, list[dict[str, Any]]], None] | None = None,
) -> int:
    """Run the pending specs; returns how many ran.

    Args:
        specs: all runs wanted (completed ones are skipped).
        csv_path: the results CSV (appended to).
        out_dir: where ``paths/<key>.json`` records go.
        policy_dir: where policy zips go.
        jobs: worker processes (1 runs in this process).
        on_start, on_done: progress hooks, called in this process.
    """
    if not 1 <= jobs <= 64:
        raise InvalidOption("must be between 1 and 64", "jobs")
    todo = pending_specs(specs, csv_path)
    policy_dir.mkdir(parents=True, exist_ok=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    if jobs == 1:
        for spec in todo:
            if on_start:
                on_start(spec)
            rows, _ = run_spec(spec, out_dir, policy_dir)
            _append(csv_path, rows)
            if on_done:
                on_done(spec, rows)
        return len(todo)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init) as pool:
        queue = list(todo)
        running: dict[Future[Any], RunSpec] = {}
        while queue or running:
            while queue and len(running) < jobs:
                spec = queue.pop(0)
                if on_start:
                    on_start(spec)
                running[pool.submit(run_spec, spec, out_dir, policy_dir)] = spec
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for fut in finished:
                spec = running.pop(fut)
                try:
                    rows, _ = fut.result()
                except Exception as exc:  # a crashed worker process
                    rows = [
                        {
                            "key": spec.key,
                            "group": spec.group,
                            "map": spec.map_name,
                            "variant": spec.variant,
                            "seed": spec.seed,
                            "timesteps": spec.timesteps,
                            "method": m,
                            "error": f"{type(exc).__name__}: {exc}",
                        }
                        for m in ("dijkstra", "voronoi", "guide", spec.learner)
                    ]
                _append(csv_path, rows)
                if on_done:
                    on_done(spec, rows)
    return len(todo)
