"""``tcfpp maps [NAME]``: list the bundled maps, or print one as a problem JSON.

Without ``NAME`` it prints one JSON object per line (JSON lines), one per map, with the
fields ``name``, ``family``, ``scenario`` and ``description``; ``--table`` prints an
aligned text table instead. With ``NAME`` it prints that map as an indented problem JSON,
ready for ``tcfpp reference-path``. An unknown name exits with code 2 and one line on
stderr.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's arguments."""
    parser.add_argument("name", nargs="?", help="a map name (e.g. dots-1); omit to list them")
    parser.add_argument(
        "--table", action="store_true", help="list as an aligned table instead of JSON lines"
    )


def run(args: argparse.Namespace) -> int:
    """List the maps or print one; returns the exit code."""
    from cli._io import print_json
    from tcfpp_core.maps import list_maps, load_map_dict

    if args.name is not None:
        print_json(load_map_dict(args.name))
        return 0
    infos = list_maps()
    if args.table:
        width = max((len(i.name) for i in infos), default=4)
        fam = max((len(i.family) for i in infos), default=6)
        lines = [f"{'name':<{width}}  {'family':<{fam}}  scenario  description"]
        lines += [
            f"{i.name:<{width}}  {i.family:<{fam}}  {i.scenario:<8}  {i.description}" for i in infos
        ]
        sys.stdout.write("\n".join(lines) + "\n")
        return 0
    for info in infos:
        sys.stdout.write(json.dumps(info.to_dict()) + "\n")
    return 0
