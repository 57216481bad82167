"""``tcfpp render PROBLEM.json [--path PATH.json] [--trace TRACE.json] --out fig.png``.

Draws the map, the obstacles with their ids and h-signature rays, start, goal, base and
the current cable; with ``--path`` a path file: ``{"path": [[x, y], ...]}``, or any answer
of the service or the CLI that carries a path (a reference path, a training job or its
result, a rollout: :func:`tcfpp_core.sim.paths.path_from_document`); repeat ``--path`` to
compare several, as the paper's Fig. 5 D; with ``--trace`` the tracked path and robot +
cable snapshots from ``tcfpp simulate --trace`` (or an evaluation answer with its
trace). ``PROBLEM`` may also be the name of a bundled map (``tcfpp render dots-1 --out
dots-1.png``). Prints ``{"out": ..., "width": ..., "height": ...}`` on success.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the problem model imports shapely; keep it off the parser's path
    from tcfpp_core._types import Polyline
    from tcfpp_core.problem import Problem
    from tcfpp_core.viz import TraceView

__all__ = ["add_arguments", "run"]


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"(\d{1,5})x(\d{1,5})", text)
    if m is None:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT in pixels, got {text!r}")
    return int(m[1]), int(m[2])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's arguments."""
    parser.add_argument("problem", help="problem JSON file ('-' for stdin) or a bundled map name")
    parser.add_argument(
        "--path",
        action="append",
        default=[],
        help='path JSON file {"path": [[x, y], ...]} (or a reference path, job or rollout '
        "answer); repeat to "
        "compare paths (first red, then green, blue, ...; legend from the file's "
        '"label" or "method", else its name)',
    )
    parser.add_argument("--trace", help="trace JSON file written by tcfpp simulate --trace")
    parser.add_argument("--out", required=True, help="PNG file to write")
    parser.add_argument(
        "--size", type=_size, default=(800, 800), help="image size WIDTHxHEIGHT [px] (800x800)"
    )
    parser.add_argument(
        "--snapshots", type=int, default=3, help="robot + cable snapshots from the trace (3)"
    )
    parser.add_argument("--no-rays", action="store_true", help="omit rays and obstacle ids")
    parser.add_argument("--title", help="figure title (default: name, scenario, cable)")


def _read_path(file: str, problem: Problem) -> tuple[str, Polyline]:
    """The label and path of a path file (any document the service returns with a path)."""
    from cli._io import read_json
    from tcfpp_core.sim.paths import path_from_document

    name = Path(file).stem if file != "-" else "path"
    return path_from_document(read_json(file, "path"), problem.map, name=name)


def _read_trace(file: str, problem: Problem) -> TraceView:
    """A trace file (``tcfpp simulate --trace``), or an evaluation answer with its trace;
    either is in the problem's map frame."""
    from cli._io import read_json
    from tcfpp_core.viz import trace_from_dict

    data = read_json(file, "trace")
    fr = problem.map.frame
    if isinstance(data, dict) and isinstance(data.get("trace"), dict) and "metrics" in data:
        return trace_from_dict(data["trace"], frame=fr)
    return trace_from_dict(data, frame=fr)


def run(args: argparse.Namespace) -> int:
    """Render the picture; returns the exit code."""
    from cli._io import print_json, read_problem
    from tcfpp_core.maps import list_maps, load_problem
    from tcfpp_core.viz import RenderOptions, render_png

    names = {m.name for m in list_maps()}
    if args.problem in names and not Path(args.problem).exists():
        problem = load_problem(args.problem)
    else:
        problem = read_problem(args.problem)
    options = RenderOptions(
        width=args.size[0],
        height=args.size[1],
        snapshots=args.snapshots,
        rays=not args.no_rays,
        title=args.title,
    )
    paths = [_read_path(f, problem) for f in args.path]
    trace = _read_trace(args.trace, problem) if args.trace else None
    out = Path(args.out)
    if out.parent and not out.parent.is_dir():
        raise FileNotFoundError(2, "No such directory", str(out.parent))
    render_png(problem, out, paths=paths, trace=trace, options=options)
    print_json({"out": str(out), "width": options.width, "height": options.height})
    return 0
