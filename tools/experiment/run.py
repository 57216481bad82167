"""One experiment run: the train-and-plan pipeline, both baselines, their tracked metrics.

The learner's row is exactly what a user's training job returns for the same problem, seed
and settings (:func:`~tcfpp_core.learning.pipeline.train_and_plan` with the learner's
preset, :data:`~tools.experiment.cases.LEARNERS`, but the budget and the variant's
changes). Each run also has a ``guide`` row: the guide tracked alone, no learning. Every
method is tracked with the same simulation parameters (a ``link-X`` variant's links for
all of them). The baselines are given the h-signature of the TCFPP plan (§6.3). When no
policy's plan reaches the goal, its class says little, so the baselines get the reference
path's signature instead; the rows say which (``signature_source``).

The ``tcfpp-fast`` learner is the fast preset with its earlier settings
(:func:`earlier_fast`): its rows of Table 2 were measured with them, and a run of the
harness adds rows that read with those already recorded. The present settings' figures
come from ``benchmarks/fast_preset.py``.
"""

from __future__ import annotations

import json
import time
import traceback
from dataclasses import replace
from pathlib import Path
from typing import Any

from tcfpp_core._types import HSignature, Polyline
from tools.experiment.cases import EARLIER_FAST_BUDGET, RunSpec

__all__ = ["CSV_FIELDS", "earlier_fast", "guide_row", "pipeline_params", "run_spec", "with_link"]

CSV_FIELDS = (
    "key",
    "group",
    "map",
    "scenario",
    "variant",
    "seed",
    "timesteps",
    "method",
    "tracking_reached_goal",
    "plan_source",
    "final_reached_goal",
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
"""Columns of the results CSV (one row per run and method). ``tracking_reached_goal``:
tracking the method's path reaches the goal; ``plan_source`` (TCFPP): the policy whose
plan it is, ``none`` when no policy's plan reaches the goal (the row then tracks the final
policy's attempt); ``final_reached_goal`` (TCFPP): the final policy's own plan reaches
the goal by tracking."""


def _metrics_row(problem: Any, path: Polyline, sim: Any) -> dict[str, Any]:
    from tcfpp_core.sim.evaluate import evaluate_path

    return _row_of(evaluate_path(problem, path, sim).metrics)


def _row_of(m: Any) -> dict[str, Any]:
    return {
        "tracking_reached_goal": bool(m.reached_goal),
        "L_path": float(m.path_length),
        "N_co": float(m.n_co_per_min),
        "N_cr": float(m.n_cr_per_min),
        "time_s": float(m.time_s),
    }


def with_link(params: Any, link: float) -> Any:
    """``params`` (a ``PipelineParams``) with cable links of ``link`` [m] in training and
    in tracking alike."""
    return replace(
        params,
        train_sim=replace(params.train_sim, link_length=link),
        track_sim=replace(params.track_sim, link_length=link),
    )


def spec_problem(spec: RunSpec) -> Any:
    """The run's problem: its bundled file, with the run's cable links when it sets them
    (a problem's own ``cable.link_length`` wins over the simulation parameters', so a
    ``link-X`` variant must set both)."""
    from tcfpp_core.maps import load_problem

    problem = load_problem(spec.map_name)
    link = spec.link_length
    if link is None or problem.cable.link_length == link:
        return problem
    return replace(problem, cable=replace(problem.cable, link_length=link))


def earlier_fast(params: Any) -> Any:
    """The fast preset ``params`` with its earlier settings: a budget of 20,000 steps with
    ε decaying over 30 % of it, a check every 1,000 steps and no departure shortcut (the
    present ones: 40,000, 15 %, 500 and the shortcut; the ε schedule is the same step for
    step)."""
    dqn = replace(params.dqn, total_timesteps=EARLIER_FAST_BUDGET, exploration_fraction=0.3)
    return replace(
        params, dqn=dqn, fast=replace(params.fast, check_interval=1_000, departure_max=0.0)
    )


def pipeline_params(spec: RunSpec) -> Any:
    """The pipeline settings of a run: the learner's preset (the fast one with its earlier
    settings, :func:`earlier_fast`), the budget and the variant's reward, link length or
    guide margin."""
    from tcfpp_core.learning.presets import preset_params

    if spec.preset == "fast":
        base = earlier_fast(preset_params("fast"))
        base = replace(base, dqn=replace(base.dqn, total_timesteps=spec.timesteps))
    else:
        base = preset_params(spec.preset, {"total_timesteps": spec.timesteps})
    out = replace(
        base,
        reward=replace(base.reward, **spec.reward_overrides),
        use_reference=spec.use_reference,
    )
    if spec.link_length is not None:
        out = with_link(out, spec.link_length)
    if spec.guide_margin is not None:
        out = replace(out, guide=replace(out.guide, margin=spec.guide_margin))
    return out


def guide_row(spec: RunSpec) -> dict[str, Any]:
    """The ``guide`` row of a run: the run's guide (its variant's margin) tracked alone with
    its tracking settings; the same as the row :func:`run_spec` writes, without training.
    For the runs recorded before the guide had a row of its own."""
    from tcfpp_core.learning.pipeline import _prepare

    params = pipeline_params(spec)
    base = {
        "key": spec.key,
        "group": spec.group,
        "map": spec.map_name,
        "variant": spec.variant,
        "seed": spec.seed,
        "timesteps": spec.timesteps,
        "method": "guide",
    }
    try:
        problem = spec_problem(spec)
        prep = _prepare(problem, params)
        row = dict(base, scenario=problem.scenario)
        row.update(_metrics_row(problem, prep.guide, params.track_sim))
        return row
    except Exception as exc:
        return dict(base, error=f"{type(exc).__name__}: {exc}")


def run_spec(spec: RunSpec, out_dir: Path, policy_dir: Path) -> tuple[list[dict[str, Any]], dict]:
    """Run one spec; returns the CSV rows and the paths record (also written to
    ``out_dir/paths/<key>.json``). Errors become rows with ``error`` set, never raise."""
    from tcfpp_core.baselines.dijkstra import homotopic_dijkstra
    from tcfpp_core.baselines.voronoi import homotopic_voronoi
    from tcfpp_core.learning.pipeline import train_and_plan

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
        problem = spec_problem(spec)
        base["scenario"] = problem.scenario
        params = pipeline_params(spec)
        t0 = time.monotonic()
        plan = train_and_plan(
            problem,
            params,
            seed=spec.seed,
            out_path=policy_dir / f"{spec.key}.zip",
            progress_interval_s=5.0,
        )
        train_s = time.monotonic() - t0
        assert plan.progress is not None
        record["shortest_reference_path"] = [list(p) for p in plan.reference.reference_path or ()]
        record["reference_path"] = [list(p) for p in plan.training_path]
        record["reference_h_signature"] = list(plan.reference.h_signature or ())
        sig: HSignature
        if plan.reached_goal:
            sig, source = plan.plan_h_signature, "tcfpp"
        else:
            sig, source = tuple(plan.reference.h_signature or ()), "reference"
        learner = spec.learner
        paths: dict[str, Polyline] = {learner: plan.planned_path, "guide": plan.guide}
        errors: dict[str, str] = {}
        for name, fn in (("dijkstra", homotopic_dijkstra), ("voronoi", homotopic_voronoi)):
            try:
                paths[name] = fn(problem, sig)
            except Exception as exc:  # a baseline failure must not lose the TCFPP run
                errors[name] = f"{type(exc).__name__}: {exc}"
        for method in ("dijkstra", "voronoi", "guide", learner):
            row = dict(base, method=method, h_signature=json.dumps(list(sig)))
            row["signature_source"] = source
            if method == learner:
                row.update(
                    _row_of(plan.metrics),
                    plan_source=plan.plan_source,
                    final_reached_goal=plan.tried[0].reaches_goal,
                    train_s=round(train_s, 2),
                    steps_per_s=round(plan.progress.steps_per_s, 1),
                    train_episodes=plan.progress.episodes,
                    train_goal_rate=plan.progress.goal_reached_rate,
                    h_signature=json.dumps(list(plan.plan_h_signature)),
                )
                record["paths"][method] = [list(p) for p in paths[method]]
            elif method in paths:
                try:
                    row.update(_metrics_row(problem, paths[method], params.track_sim))
                except Exception as exc:
                    row["error"] = f"{type(exc).__name__}: {exc}"
                record["paths"][method] = [list(p) for p in paths[method]]
            else:
                row["error"] = errors[method]
            rows.append(row)
        record["signature"] = list(sig)
        record["signature_source"] = source
        record["plan_source"] = plan.plan_source
        record["tracking_reached_goal"] = plan.reached_goal
    except Exception as exc:
        detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        methods = ("dijkstra", "voronoi", "guide", spec.learner)
        rows = [dict(base, method=m, error=detail) for m in methods]
        record["error"] = detail
    (out_dir / "paths").mkdir(parents=True, exist_ok=True)
    (out_dir / "paths" / f"{spec.key}.json").write_text(
        json.dumps(record, indent=1) + "\n", encoding="utf-8"
    )
    return rows, record
