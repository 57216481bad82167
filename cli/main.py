"""Entry point of the ``tcfpp`` console script.

Each sub-command lives in its own module under ``cli/`` exposing ``add_arguments(parser)``
and ``run(args) -> int``. Modules are imported only when their command runs (and, for the
parser, keep their heavy imports inside ``run``), so ``tcfpp reference-path`` never
imports torch.

Errors: every :class:`~tcfpp_core.exceptions.TcfppError`, unreadable file, malformed JSON
or bad argument ends the process with exit code 2 and exactly one line on stderr; nothing
is printed on stdout.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import sys
from collections.abc import Sequence
from typing import NoReturn

from tcfpp_core.exceptions import TcfppError

# command name -> (module, one-line help). Order is the order shown in --help.
COMMANDS: dict[str, tuple[str, str]] = {
    "reference-path": ("cli.reference", "compute the homotopy-aware reference path"),
    "maps": ("cli.maps", "list the bundled maps, or print one as a problem"),
    "simulate": ("cli.simulate", "track a path with pure pursuit and print its metrics"),
    "render": ("cli.render", "draw a problem, paths and a trace to a PNG"),
    "train": ("cli.train", "train a TCFPP policy with DQN and print the planned path"),
    "baseline": ("cli.baseline", "plan with a homotopic baseline (dijkstra, voronoi)"),
    "experiment": ("cli.experiment", "run the paper's experiment (Table 2)"),
    "serve": ("cli.serve", "run the HTTP API (with an embedded Redis and worker by default)"),
    "worker": ("cli.worker", "run a Celery training worker"),
}


class UsageError(Exception):
    """A command-line usage error (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr and exit code 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def _available(name: str) -> bool:
    """Whether the command's module can be imported (a command whose module is missing is
    left out of the parser)."""
    try:
        return importlib.util.find_spec(COMMANDS[name][0]) is not None
    except ModuleNotFoundError:
        return False


def build_parser() -> argparse.ArgumentParser:
    """The full parser (imports every command module, which must be light)."""
    parser = _Parser(prog="tcfpp", description="TCFPP planning for tethered mobile robots")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_) in COMMANDS.items():
        if not _available(name):
            continue
        p = sub.add_parser(name, help=help_, description=help_)
        importlib.import_module(module).add_arguments(p)
    return parser


def _fail(message: str) -> int:
    print(message.replace("\n", " "), file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 ok, 1 command failed, 2 bad input)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        # Only the chosen command's module is imported on the normal path.
        if args_list and args_list[0] in COMMANDS and _available(args_list[0]):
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
