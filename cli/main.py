"""Entry point of the ``tcfpp`` console script.

Each sub-command lives in its own module under ``cli/`` exposing ``add_arguments(parser)``
and ``run(args) -> int``. Modules are imported only when their command runs (and, for the
parser, keep their heavy imports inside ``run``), so ``tcfpp reference-path`` never
imports torch.

Errors: every :class:`~tcfpp_core.exceptions.TcfppError`, unreadable file, malformed JSON
or bad argument ends the process with exit code 2 and exactly one line on stderr; nothing
is printed on stdout. A reader that closes stdout early (``tcfpp maps | head``) ends the
command quietly with exit code 141, what a shell reports for a writer stopped by SIGPIPE.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import signal
import sys
from collections.abc import Sequence
from typing import NoReturn

from tcfpp_core.exceptions import TcfppError

# command name -> (module, one-line help). Order is the order shown in --help.
COMMANDS: dict[str, tuple[str, str]] = {
    "reference-path": ("cli.reference", "compute the homotopy-aware reference path"),
    "maps": ("cli.maps", "list the bundled maps, or print one as a problem"),
    "import-map": ("cli.import_map", "import a map_server, OccupancyGrid or GeoJSON map"),
    "simulate": ("cli.simulate", "track a path with pure pursuit and print its metrics"),
    "render": ("cli.render", "draw a problem, paths and a trace to a PNG"),
    "train": ("cli.train", "train a TCFPP policy with DQN and print the planned path"),
    "baseline": ("cli.baseline", "plan with a homotopic baseline (dijkstra, voronoi)"),
    "mission": ("cli.mission", "a mission in a local file: new, leg, progress, show"),
    "serve": ("cli.serve", "run the HTTP API (with an embedded Redis and worker by default)"),
    "worker": ("cli.worker", "run a Celery training worker"),
}


class UsageError(Exception):
    """A command-line usage error (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    """The full parser (imports every command module, which must be light)."""
    parser = _Parser(prog="tcfpp", description="TCFPP planning for tethered mobile robots")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        importlib.import_module(module).add_arguments(p)
    return parser


def _fail(message: str) -> int:
    print(message.replace("\n", " "), file=sys.stderr)
    return 2


def _run(args_list: list[str]) -> int:
    # Only the chosen command's module is imported on the normal path.
    if args_list and args_list[0] in COMMANDS:
        name = args_list[0]
        sub = _Parser(prog=f"tcfpp {name}", description=COMMANDS[name][1])
        module = importlib.import_module(COMMANDS[name][0])
        module.add_arguments(sub)
        return int(module.run(sub.parse_args(args_list[1:])))
    parser = build_parser()
    args = parser.parse_args(args_list)
    if args.command is None:
        parser.print_help()
        return 0
    return 2  # pragma: no cover - a known command is handled above


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 command failed, 2 bad input,
    141 stdout closed by the reader)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        code = _run(args_list)
        sys.stdout.flush()  # a closed stdout raises here, inside the handlers below
        return code
    except BrokenPipeError:
        # As the Python docs advise (signal module, "Note on SIGPIPE"): point stdout at
        # devnull, so that the interpreter's flush at exit does not raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except UsageError as exc:
        return _fail(str(exc))
    except TcfppError as exc:
        return _fail(f"error: {exc}")
    except json.JSONDecodeError as exc:
        return _fail(f"error: malformed JSON: {exc}")
    except OSError as exc:
        return _fail(f"error: {exc.filename or ''}: {exc.strerror or exc}")
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
