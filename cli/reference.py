"""``tcfpp reference-path PROBLEM.json [--map MAP.json] [--method default|yen] [--k 120]``.

``--map`` takes the output of ``tcfpp import-map`` (or a ``problem.map`` object) and plans
on it: PROBLEM.json then needs only the robot, start, goal and cable, in the map's frame.

Prints the response JSON of Algorithm 2 (see ``docs/homotopy.md``) on stdout. Exit code
0 with ``"feasible": false`` when the goal is unreachable with this cable; 2 (one line on
stderr, via ``cli.main``) for a bad problem, a bad option, or start and goal that are not
connected at all. Only the homotopy core is imported (no torch).
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's arguments."""
    parser.add_argument("problem", metavar="PROBLEM.json", help="problem JSON file ('-': stdin)")
    parser.add_argument(
        "--map",
        metavar="MAP.json",
        help="the map to plan on: the output of 'tcfpp import-map' (replaces problem.map)",
    )
    parser.add_argument(
        "--method",
        choices=("default", "yen"),
        default="default",
        help="class enumeration: complete visibility-graph search (default) or the "
        "paper's Yen k-shortest paths on a 0.2 m grid (slow)",
    )
    parser.add_argument(
        "--k", type=int, default=120, help="paths per Yen run (method yen; paper: 120)"
    )


def run(args: argparse.Namespace) -> int:
    """Compute and print the reference path; returns the exit code."""
    from cli._io import print_json, read_json, read_problem, read_problem_with_map
    from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path

    if args.map:
        problem = read_problem_with_map(args.problem, read_json(args.map, "map"))
    else:
        problem = read_problem(args.problem)
    params = HomotopyParams(method=args.method, k=args.k)
    result = compute_reference_path(problem, params)
    print_json(result.to_dict())
    return 0
