"""``tcfpp train PROBLEM.json [--timesteps N] [--seed S] [--out DIR]``.

Computes the reference path, trains a DQN policy (paper Table 1 defaults) with a progress
bar on stderr, rolls it out greedily and prints the result JSON: planned path,
reached_goal, pure-pursuit metrics, policy file and reference path.
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("problem", help="problem JSON file (- for stdin)")
    parser.add_argument("--timesteps", type=int, default=None, help="budget (default 300000)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", default="policies", help="directory for the policy zip")
    parser.add_argument(
        "--options",
        default=None,
        help="JSON object of DQN hyper-parameters, e.g. '{\"net_arch\": [64, 64]}'",
    )
    parser.add_argument("--no-reference", action="store_true", help="ablation: drop reward g")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Train, plan, evaluate, print JSON."""
    from pathlib import Path

    from cli._io import print_json, read_problem
    from tcfpp_core.exceptions import InfeasibleGoal, InvalidOption
    from tcfpp_core.homotopy.reference import compute_reference_path
    from tcfpp_core.learning.guide import guide_path
    from tcfpp_core.learning.params import DQNParams
    from tcfpp_core.learning.rollout import plan_with_policy
    from tcfpp_core.learning.train import TrainingProgress, problem_hash, train_policy
    from tcfpp_core.sim.evaluate import evaluate_path

    problem = read_problem(args.problem)
    options: dict[str, object] = {}
    if args.options:
        try:
            options = json.loads(args.options)
        except json.JSONDecodeError as exc:
            raise InvalidOption(f"not valid JSON: {exc.msg}", "options") from None
        if not isinstance(options, dict):
            raise InvalidOption("must be a JSON object", "options")
    if args.timesteps is not None:
        options["total_timesteps"] = args.timesteps
    params = DQNParams.from_dict(options)
    ref = compute_reference_path(problem)
    if not ref.feasible or ref.reference_path is None:
        raise InfeasibleGoal(ref.message or "the goal is unreachable with this cable", "goal")
    guide = guide_path(problem, ref.h_signature or (), ref.reference_path)
    out_dir = Path(args.out)
    policy_file = out_dir / f"policy-{problem_hash(problem)[:12]}-s{args.seed}.zip"

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=params.total_timesteps, unit="step", desc="training", leave=False)

    def on_progress(p: TrainingProgress) -> None:
        if bar is None:
            return
        bar.n = p.timesteps
        post: dict[str, object] = {"ep": p.episodes}
        if p.mean_episode_reward is not None:
            post["R"] = round(p.mean_episode_reward, 1)
        if p.goal_reached_rate is not None:
            post["goal"] = f"{100 * p.goal_reached_rate:.0f}%"
        bar.set_postfix(post, refresh=False)
        bar.refresh()

    try:
        outcome = train_policy(
            problem,
            guide,
            params,
            seed=args.seed,
            use_reference=not args.no_reference,
            out_path=policy_file,
            progress=on_progress,
            progress_interval_s=0.5,
        )
    finally:
        if bar is not None:
            bar.close()
    assert outcome.policy_path is not None
    planned = plan_with_policy(
        outcome.policy_path, problem, guide, use_reference=not args.no_reference
    )
    evaluation = evaluate_path(problem, planned.path)
    print_json(
        {
            **planned.to_dict(),
            "metrics": evaluation.metrics.to_dict(),
            "policy_file": str(outcome.policy_path),
            "metadata_file": str(outcome.metadata_path),
            "reference_path": [list(p) for p in ref.reference_path],
            "reference_h_signature": list(ref.h_signature or ()),
            "guide_path": [list(p) for p in guide],
            "training": outcome.progress.to_dict(),
        }
    )
    return 0
