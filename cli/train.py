"""``tcfpp train PROBLEM.json [--preset fast|table1|paper] [--timesteps N] [--seed S] [--out DIR]``.

Runs the train-and-plan pipeline (the same one as a service job): reference path, guide,
training (the preset's: ``fast`` by default, see ``tcfpp_core.learning.presets``) with a
progress bar on stderr, the choice of the plan and its pure-pursuit tracking. Prints the
result JSON, whose first fields say what the plan is worth (``outcome``, ``summary``,
``reached_goal``, ``plan_source``).

Exit status: 0 when the planned path reaches the goal by tracking; 1 when it does not
(the result then names a fallback and advice, and one line on stderr says so); 2 for bad
input.
"""

from __future__ import annotations

import argparse
import json
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("problem", help="problem JSON file (- for stdin)")
    parser.add_argument(
        "--preset",
        default="fast",
        choices=["fast", "table1", "paper"],
        help="fast (default; a plan in seconds), table1 (Table 1 on the guide) or paper",
    )
    parser.add_argument(
        "--timesteps", type=int, default=None, help="budget (default: the preset's)"
    )
    parser.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    parser.add_argument("--out", default="policies", help="directory for the policy zip")
    parser.add_argument(
        "--options",
        default=None,
        help="JSON object of DQN hyper-parameters, e.g. '{\"net_arch\": [64, 64]}'",
    )
    parser.add_argument("--no-reference", action="store_true", help="ablation: drop reward g")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _options(text: str | None) -> dict[str, object]:
    from tcfpp_core.exceptions import InvalidOption

    if not text:
        return {}
    try:
        options = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidOption(f"not valid JSON: {exc.msg}", "options") from None
    if not isinstance(options, dict):
        raise InvalidOption("must be a JSON object", "options")
    return options


def run(args: argparse.Namespace) -> int:
    """Train, plan, evaluate, print JSON."""
    from dataclasses import replace
    from pathlib import Path

    from cli._io import print_json, read_problem
    from tcfpp_core.learning.pipeline import train_and_plan
    from tcfpp_core.learning.presets import preset_params
    from tcfpp_core.learning.train import TrainingProgress, metadata_path_for, problem_hash

    problem = read_problem(args.problem)
    options = _options(args.options)
    if args.timesteps is not None:
        options["total_timesteps"] = args.timesteps
    params = replace(preset_params(args.preset, options), use_reference=not args.no_reference)
    policy_file = Path(args.out) / f"policy-{problem_hash(problem)[:12]}-s{args.seed}.zip"

    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=params.dqn.total_timesteps, unit="step", desc="training", leave=False)

    def on_progress(p: TrainingProgress) -> None:
        if bar is None:
            return
        bar.set_description(p.stage, refresh=False)
        bar.n = p.timesteps
        post: dict[str, object] = {"ep": p.episodes}
        if p.mean_episode_reward is not None:
            post["R"] = round(p.mean_episode_reward, 1)
        if p.goal_reached_rate is not None:
            post["goal"] = f"{100 * p.goal_reached_rate:.0f}%"
        bar.set_postfix(post, refresh=False)
        bar.refresh()

    try:
        plan = train_and_plan(
            problem,
            params,
            seed=args.seed,
            out_path=policy_file,
            progress=on_progress,
            progress_interval_s=0.5,
        )
    finally:
        if bar is not None:
            bar.close()
    print_json(
        {
            **plan.to_dict(),
            "policy_file": str(plan.policy_path),
            "metadata_file": str(metadata_path_for(Path(str(plan.policy_path)))),
        }
    )
    if not plan.reached_goal:
        print(f"tcfpp train: {plan.summary}", file=sys.stderr)
        return 1
    return 0
