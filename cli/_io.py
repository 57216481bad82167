"""Shared helpers for CLI commands: reading JSON inputs and writing JSON outputs."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.problem import Problem, problem_from_dict


def read_json(path: str, what: str = "file") -> Any:
    """Decode a JSON file (``-`` is stdin); malformed JSON raises ``json.JSONDecodeError``."""
    try:
        text = sys.stdin.read() if path == "-" else Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise json.JSONDecodeError(f"{what} {path}: not UTF-8 text", "", 0) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise json.JSONDecodeError(f"{what} {path}: {exc.msg}", exc.doc, exc.pos) from None
    except (ValueError, RecursionError) as exc:
        # too deeply nested, or an integer with more digits than Python converts
        msg = "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
        raise json.JSONDecodeError(f"{what} {path}: {msg}", text, 0) from None


def read_problem(path: str) -> Problem:
    """Read and validate a problem JSON file."""
    data = read_json(path, "problem")
    if not isinstance(data, dict):
        raise InvalidProblem("the problem must be a JSON object", "problem")
    return problem_from_dict(data)


def read_problem_with_map(path: str, map_doc: Any) -> Problem:
    """Read a problem and plan it on ``map_doc``: ``tcfpp import-map``'s output (its
    ``map``) or a ``problem.map`` object, replacing the problem's own map if any."""
    data = read_json(path, "problem")
    if not isinstance(data, dict):
        raise InvalidProblem("the problem must be a JSON object", "problem")
    if isinstance(map_doc, dict) and isinstance(map_doc.get("map"), dict):
        map_doc = map_doc["map"]
    return problem_from_dict({**data, "map": map_doc})


def print_json(obj: Any) -> None:
    """Print ``obj`` as indented JSON on stdout."""
    sys.stdout.write(json.dumps(obj, indent=2, allow_nan=False) + "\n")
