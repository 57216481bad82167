"""One experiment run: reference path, TCFPP training and rollout, both baselines, metrics.

The baselines are given the h-signature of the TCFPP path (§6.3). When the trained policy
does not reach the goal, its path's class says little, so the baselines get the reference
path's signature instead; the rows say which (``signature_source``).
"""

from __future__ import annotations

import json
import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Any

from tcfpp_core._types import HSignature, Polyline
from tcfpp_core.experiment.cases import RunSpec

__all__ = ["CSV_FIELDS", "EXPERIMENT_GOAL_TOLERANCE", "run_spec"]

CSV_FIELDS = (
    "key",
    "group",
    "map",
    "scenario",
    "variant",
    "seed",
    "timesteps",
    "method",
    "planned_reached_goal",
    "tracking_reached_goal",
    "L_path",
    "N_co",
    "N_cr",
    "time_s",
    "h_signature",
    "signature_source",
    "train_s",
    "steps_per_s",
    "train_episodes",
    "train_goal_rate",
    "error",
)
"""Columns of the results CSV (one row per run and method)."""


def _metrics_row(problem: Any, path: Polyline) -> dict[str, Any]:
    from tcfpp_core.sim.evaluate import evaluate_path

    m = evaluate_path(problem, path).metrics
    return {
        "tracking_reached_goal": bool(m.reached_goal),
        "L_path": float(m.path_length),
        "N_co": float(m.n_co_per_min),
        "N_cr": float(m.n_cr_per_min),
        "time_s": float(m.time_s),
    }


EXPERIMENT_GOAL_TOLERANCE = 0.5
"""Goal tolerance [m] of the training environment in the experiment: the robot radius, i.e.
the goal lies under the robot's disc. The simulator's default (0.25 m) is close to the
0.2 m state grid, and in our first runs greedy policies that had found the route passed
0.3–0.4 m from the goal and went on (see ``docs/results.md``). Tracking (the metrics)
keeps the simulator's default; the planned path ends on the goal itself."""


def _reward_for(spec: RunSpec) -> Any:
    from tcfpp_core.env.reward import RewardParams

    over = spec.reward_overrides
    return replace(RewardParams(), **over) if over else None


def run_spec(spec: RunSpec, out_dir: Path, policy_dir: Path) -> tuple[list[dict[str, Any]], dict]:
    """Run one spec; returns the CSV rows and the paths record (also written to
    ``out_dir/paths/<key>.json``). Errors become rows with ``error`` set, never raise."""
    from tcfpp_core.baselines.dijkstra import homotopic_dijkstra
    from tcfpp_core.baselines.voronoi import homotopic_voronoi
    from tcfpp_core.homotopy.reference import compute_reference_path
    from tcfpp_core.learning.guide import guide_path
    from tcfpp_core.learning.params import DQNParams
    from tcfpp_core.learning.rollout import plan_with_policy
    from tcfpp_core.learning.train import train_policy
    from tcfpp_core.maps import load_problem
    from tcfpp_core.sim.params import SimParams

    base = {
        "key": spec.key,
        "group": spec.group,
        "map": spec.map_name,
        "variant": spec.variant,
        "seed": spec.seed,
        "timesteps": spec.timesteps,
    }
    rows: list[dict[str, Any]] = []
    record: dict[str, Any] = {"key": spec.key, "map": spec.map_name, "paths": {}}
    try:
        problem = load_problem(spec.map_name)
        base["scenario"] = problem.scenario
        ref = compute_reference_path(problem)
        if not ref.feasible or ref.reference_path is None:
            raise RuntimeError(f"no feasible reference path for {spec.map_name}")
        ref_path: Polyline = guide_path(problem, ref.h_signature or (), ref.reference_path)
        record["shortest_reference_path"] = [list(p) for p in ref.reference_path]
        record["reference_path"] = [list(p) for p in ref_path]
        record["reference_h_signature"] = list(ref.h_signature or ())
        reward = _reward_for(spec)
        sim = SimParams(goal_tolerance=EXPERIMENT_GOAL_TOLERANCE)
        params = DQNParams(total_timesteps=spec.timesteps)
        t0 = time.monotonic()
        outcome = train_policy(
            problem,
            ref_path,
            params,
            seed=spec.seed,
            reward=reward,
            sim=sim,
            use_reference=spec.use_reference,
            out_path=policy_dir / f"{spec.key}.zip",
            progress_interval_s=5.0,
        )
        train_s = time.monotonic() - t0
        assert outcome.policy_path is not None
        planned = plan_with_policy(
            outcome.policy_path,
            problem,
            ref_path,
            reward=reward,
            sim=sim,
            use_reference=spec.use_reference,
        )
        sig: HSignature
        if planned.reached_goal:
            sig, source = planned.h_signature, "tcfpp"
        else:
            sig, source = tuple(ref.h_signature or ()), "reference"
        paths: dict[str, Polyline] = {"tcfpp": planned.path}
        errors: dict[str, str] = {}
        for name, fn in (("dijkstra", homotopic_dijkstra), ("voronoi", homotopic_voronoi)):
            try:
                paths[name] = fn(problem, sig)
            except Exception as exc:  # a baseline failure must not lose the TCFPP run
                errors[name] = f"{type(exc).__name__}: {exc}"
        for method in ("dijkstra", "voronoi", "tcfpp"):
            row = dict(base, method=method, h_signature=json.dumps(list(sig)))
            row["signature_source"] = source
            if method == "tcfpp":
                row.update(
                    planned_reached_goal=planned.reached_goal,
                    train_s=round(train_s, 2),
                    steps_per_s=round(outcome.progress.steps_per_s, 1),
                    train_episodes=outcome.progress.episodes,
                    train_goal_rate=outcome.progress.goal_reached_rate,
                    h_signature=json.dumps(list(planned.h_signature)),
                )
            if method in paths:
                try:
                    row.update(_metrics_row(problem, paths[method]))
                except Exception as exc:
                    row["error"] = f"{type(exc).__name__}: {exc}"
                record["paths"][method] = [list(p) for p in paths[method]]
            else:
                row["error"] = errors[method]
            rows.append(row)
        record["signature"] = list(sig)
        record["signature_source"] = source
        record["planned_reached_goal"] = planned.reached_goal
    except Exception as exc:
        detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        rows = [dict(base, method=m, error=detail) for m in ("dijkstra", "voronoi", "tcfpp")]
        record["error"] = detail
    (out_dir / "paths").mkdir(parents=True, exist_ok=True)
    (out_dir / "paths" / f"{spec.key}.json").write_text(
        json.dumps(record, indent=1) + "\n", encoding="utf-8"
    )
    return rows, record
