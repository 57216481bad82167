"""``tcfpp baseline {dijkstra,voronoi} PROBLEM.json --h-signature '[1,-2]'``.

Plans the homotopic baseline path of the given class (paper §6.3) and prints
``{"method", "path", "length", "h_signature", "metrics"}``; ``--no-metrics`` skips the
pure-pursuit tracking.
"""

from __future__ import annotations

import argparse
import json


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("method", choices=["dijkstra", "voronoi"], help="baseline planner")
    parser.add_argument("problem", help="problem JSON file (- for stdin)")
    parser.add_argument(
        "--h-signature",
        default=None,
        help="JSON list of signed obstacle ids (default: the reference path's class)",
    )
    parser.add_argument("--no-metrics", action="store_true", help="skip pure-pursuit metrics")


def run(args: argparse.Namespace) -> int:
    """Plan and print JSON."""
    from cli._io import print_json, read_problem
    from tcfpp_core.exceptions import InfeasibleGoal, InvalidOption
    from tcfpp_core.geometry.polyline import path_length

    problem = read_problem(args.problem)
    if args.h_signature is None:
        from tcfpp_core.homotopy.reference import compute_reference_path

        ref = compute_reference_path(problem)
        if not ref.feasible:
            raise InfeasibleGoal(ref.message or "the goal is unreachable", "goal")
        sig = list(ref.h_signature or ())
    else:
        try:
            sig = json.loads(args.h_signature)
        except json.JSONDecodeError as exc:
            raise InvalidOption(f"not valid JSON: {exc.msg}", "h_signature") from None
        if not isinstance(sig, list):
            raise InvalidOption("must be a JSON list of integers", "h_signature")
    if args.method == "dijkstra":
        from tcfpp_core.baselines.dijkstra import homotopic_dijkstra

        path = homotopic_dijkstra(problem, sig)
    else:
        from tcfpp_core.baselines.voronoi import homotopic_voronoi

        path = homotopic_voronoi(problem, sig)
    fr = problem.map.frame  # the answer speaks the map frame, as the problem
    out: dict[str, object] = {
        "method": args.method,
        "h_signature": sig,
        "path": fr.path_to_map(path),
        "length": path_length(path),
    }
    if not args.no_metrics:
        from tcfpp_core.sim.evaluate import evaluate_path

        out["metrics"] = evaluate_path(problem, path).to_dict(fr)["metrics"]
    print_json(out)
    return 0
