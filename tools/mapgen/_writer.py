"""Writing generated problem files (the bundled maps and the Scenario 2 problems).

Both generators (:mod:`tools.mapgen.scenario1` and :mod:`tools.mapgen.scenario2`) write
their problems the same way, and both can instead check that the committed files are
current.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import tcfpp_core.maps

__all__ = ["BUNDLED_DATA", "dump_problem_json", "write_or_check"]

BUNDLED_DATA = Path(tcfpp_core.maps.__file__).resolve().parent / "data"
"""The package-data folder the generators write to (``tcfpp_core/maps/data``; the source
tree itself, as the package is installed in editable mode for development)."""

_NUMBER_PAIR = re.compile(r"\[\s*(-?[\d.e+-]+),\s*(-?[\d.e+-]+)\s*\]")


def dump_problem_json(data: dict[str, Any]) -> str:
    """Indented JSON with every ``[x, y]`` pair kept on one line (reviewable diffs)."""
    return _NUMBER_PAIR.sub(r"[\1, \2]", json.dumps(data, indent=2)) + "\n"


def write_or_check(problems: Iterable[dict[str, Any]], folder: Path, *, check: bool) -> list[str]:
    """Write each problem to ``folder/<name>.json``, or with ``check`` only compare.

    Returns:
        The file names that are missing or differ (always empty when writing).
    """
    stale: list[str] = []
    if not check:
        folder.mkdir(parents=True, exist_ok=True)
    for data in problems:
        path = folder / f"{data['name']}.json"
        text = dump_problem_json(data)
        if check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(path.name)
        else:
            path.write_text(text, encoding="utf-8")
    return stale
