"""``tcfpp simulate PROBLEM.json --path PATH.json [--trace TRACE.json]``.

Tracks the path with pure pursuit (paper §6.2) and prints the metrics JSON on stdout. A
path file is ``{"path": [[x, y], ...]}``. ``--trace`` also writes the per-step trace
(robot pose, cable nodes, contact flags; format in ``docs/simulation.md``). ``--params``
takes a JSON object of simulation parameter overrides (``SimParams`` field names); a
``link_length`` there that differs from the problem's own ``cable.link_length`` is refused
(the cable's would win).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("problem", metavar="PROBLEM.json", help="problem file ('-' = stdin)")
    parser.add_argument(
        "--path",
        required=True,
        metavar="PATH.json",
        help='path file {"path": [[x, y], ...]} or a reference path, job or rollout answer',
    )
    parser.add_argument("--trace", metavar="TRACE.json", help="also write the per-step trace")
    parser.add_argument(
        "--params", metavar="PARAMS.json", help="JSON object of SimParams overrides"
    )


def run(args: argparse.Namespace) -> int:
    """Run the simulation; 0 on success (errors are mapped to exit 2 by ``cli.main``)."""
    from cli._io import print_json, read_json, read_problem
    from tcfpp_core.exceptions import InvalidOption
    from tcfpp_core.sim.evaluate import evaluate_path
    from tcfpp_core.sim.params import sim_params_from_dict
    from tcfpp_core.sim.paths import path_from_document

    problem = read_problem(args.problem)
    _, path = path_from_document(read_json(args.path, "path"), problem.map)
    overrides = read_json(args.params, "params") if args.params else None
    params = sim_params_from_dict(overrides)
    own = problem.cable.link_length
    told = isinstance(overrides, dict) and "link_length" in overrides
    if told and own is not None and params.link_length != own:
        # the cable's own links would win; a silent override would mislead
        raise InvalidOption(
            f"the problem's cable has {own:g} m links (cable.link_length); give one, "
            "not two that differ",
            "link_length",
        )
    evaluation = evaluate_path(problem, path, params, record_trace=bool(args.trace))
    answer = evaluation.to_dict(problem.map.frame)  # in the map frame, as the path was
    if args.trace:
        Path(args.trace).write_text(json.dumps(answer["trace"], allow_nan=False), encoding="utf-8")
    print_json(answer["metrics"])
    return 0
