"""Simulator speed: environment steps per second, and the time of one tracking simulation.

Prints, measured in one run on one core:

* steps/s of ``TetheredRobotEnv`` with uniformly random actions on the bundled ``dots-1``
  map (15 m cable), episodes reset as they end (raw env, and through ``gymnasium.make``'s
  wrappers), and on ``dots-1-s2`` (Scenario 2, deployed cable);
* the wall time of a pure-pursuit tracking simulation (``evaluate_path``) of a ~20 m path
  on ``dots-1`` with a 25 m cable (so that the full path can be driven), with and without
  the trace.

Targets: ≥ 10,000 env steps/s; a 25 s tracking simulation in < 50 ms.

Usage: ``.venv/bin/python benchmarks/env_step.py [--steps N]``
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import gymnasium as gym
import numpy as np

from tcfpp_core.env import ENV_ID, TetheredRobotEnv
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Cable
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.paths import path_length

# A 20 m lawn-mower path through the free lanes of dots-1 (obstacle rows at 3.15–4.35,
# 6.9–8.1, 10.65–11.85 m): 1.875 + 12 + 3.75 + 2.4 = 20.025 m.
PATH_20M = [(1.5, 7.5), (1.5, 5.625), (13.5, 5.625), (13.5, 9.375), (11.1, 9.375)]

CABLE_M = 15.0
"""Cable length of the step-rate measurement [m] (the target names a Dots map, 15 m cable)."""


def _reference(problem: object) -> list[tuple[float, float]]:
    try:
        from tcfpp_core.homotopy.reference import compute_reference_path

        ref = compute_reference_path(problem).reference_path  # type: ignore[arg-type]
        if ref is not None:
            return list(ref)
    except ImportError:  # pragma: no cover
        pass
    p = problem
    return [p.start.xy, p.goal.xy]  # type: ignore[attr-defined]


def _env_rate(env: gym.Env, steps: int, seed: int = 0) -> tuple[float, int]:
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, 3, size=steps)
    env.reset(seed=seed)
    episodes = 1
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(int(a))
        if terminated or truncated:
            env.reset()
            episodes += 1
    return steps / (time.perf_counter() - t0), episodes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()

    base = load_problem("dots-1")
    problem = dataclasses.replace(base, cable=Cable(base.cable.base, CABLE_M, None))
    ref = _reference(base)
    env = TetheredRobotEnv(problem, ref)
    _env_rate(env, 2000)  # warm-up (numba cache load / compile)
    rate, episodes = _env_rate(env, args.steps)
    wrapped = gym.make(ENV_ID, problem=problem, reference_path=ref)
    _env_rate(wrapped, 2000)
    rate_w, _ = _env_rate(wrapped, args.steps)
    print(f"env: dots-1, cable {problem.cable.length:g} m, random actions, {args.steps} steps")
    print(f"  raw TetheredRobotEnv : {rate:10,.0f} steps/s ({episodes} episodes)")
    print(f"  gymnasium.make(...)  : {rate_w:10,.0f} steps/s")
    p2 = load_problem("dots-1-s2")
    env2 = TetheredRobotEnv(p2, _reference(p2))
    _env_rate(env2, 2000)
    rate2, episodes2 = _env_rate(env2, args.steps)
    n2 = len(p2.cable.nodes or ())
    print(
        f"  dots-1-s2 (deployed cable, {n2} nodes): {rate2:10,.0f} steps/s ({episodes2} episodes)"
    )

    long = dataclasses.replace(problem, cable=Cable(problem.cable.base, 25.0, None))
    evaluate_path(long, PATH_20M)  # warm-up
    times, times_tr = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ev = evaluate_path(long, PATH_20M)
        times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        evaluate_path(long, PATH_20M, record_trace=True)
        times_tr.append(time.perf_counter() - t0)
    m = ev.metrics
    print(
        f"tracking: dots-1, path {path_length(PATH_20M):.2f} m, cable 25 m: "
        f"{m.time_s:.1f} s simulated ({m.steps} steps), termination {m.termination}"
    )
    print(f"  evaluate_path              : median {statistics.median(times) * 1e3:6.2f} ms")
    print(f"  evaluate_path(record_trace): median {statistics.median(times_tr) * 1e3:6.2f} ms")
    per25 = statistics.median(times) / m.time_s * 25.0
    print(f"  scaled to a 25 s simulation: {per25 * 1e3:6.2f} ms (target < 50 ms)")


if __name__ == "__main__":
    main()
