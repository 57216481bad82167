"""Every bad input of the problem contract through the CLI, in subprocesses.

``tcfpp reference-path`` (and ``tcfpp render``, which validates the same problem first)
must exit with code 2, print exactly one line on stderr naming the field, nothing on
stdout, no traceback, and not hang (each run has a timeout).
"""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from tcfpp_core.problem import MAX_OBSTACLES

REPO = Path(__file__).resolve().parent.parent

CONTRACT: dict[str, Any] = {
    "map": {
        "width": 10.0,
        "height": 10.0,
        "obstacles": [
            {"type": "rectangle", "min": [4.0, 3.5], "max": [6.0, 6.0]},
            {"type": "polygon", "vertices": [[1, 7], [2.5, 7], [1.5, 8.5]]},
        ],
    },
    "robot": {"radius": 0.5},
    "start": {"x": 2.0, "y": 5.0, "theta": 0.0},
    "goal": {"x": 8.0, "y": 5.0},
    "cable": {"base": [1.0, 1.0], "length": 12.0, "nodes": [[1.0, 1.0], [2.0, 5.0]]},
}


def tcfpp(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cli.main", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        input=stdin,
        timeout=60,  # "no hang"
    )


def mutate(**changes: Any) -> str:
    """The contract problem with ``changes`` applied (``a__b__0`` = ``d[a][b][0]``)."""
    d = copy.deepcopy(CONTRACT)
    for path, value in changes.items():
        keys: list[Any] = [int(k) if k.isdigit() else k for k in path.split("__")]
        obj: Any = d
        for k in keys[:-1]:
            obj = obj[k]
        if value is _DELETE:
            del obj[keys[-1]]
        else:
            obj[keys[-1]] = value
    return json.dumps(d)  # NaN / Infinity written as the JSON extensions Python accepts


_DELETE = object()
_TINY = {"type": "rectangle", "min": [0.0, 0.0], "max": [0.1, 0.1]}

# (case id, problem file text, field named on stderr)
CASES: list[tuple[str, str, str]] = [
    ("start-in-obstacle", mutate(start={"x": 5.0, "y": 5.0}), "start"),
    ("start-disc-overlaps", mutate(start={"x": 3.7, "y": 5.0}), "start"),
    ("start-outside-map", mutate(start={"x": -1.0, "y": 5.0}), "start"),
    ("goal-in-obstacle", mutate(goal={"x": 1.6, "y": 7.5}), "goal"),
    ("goal-outside-map", mutate(goal={"x": 12.0, "y": 5.0}), "goal"),
    ("width-zero", mutate(map__width=0), "map.width"),
    ("height-negative", mutate(map__height=-10.0), "map.height"),
    ("radius-zero", mutate(robot__radius=0.0), "robot.radius"),
    ("cable-length-negative", mutate(cable__length=-1.0), "cable.length"),
    ("start-x-nan", mutate(start__x=math.nan), "start.x"),
    ("cable-length-inf", mutate(cable__length=math.inf), "cable.length"),
    (
        "vertex-inf",
        mutate(map__obstacles__1__vertices__2=[1.5, -math.inf]),
        "map.obstacles[1].vertices[2][1]",
    ),
    ("huge-integer", mutate(map__width=10**400), "map.width"),
    ("rect-min-ge-max", mutate(map__obstacles__0__max=[3.0, 6.0]), "map.obstacles[0].max"),
    ("rect-degenerate", mutate(map__obstacles__0__max=[6.0, 3.5]), "map.obstacles[0].max"),
    (
        "polygon-bow-tie",
        mutate(map__obstacles__1__vertices=[[1, 7], [2.5, 8.5], [2.5, 7], [1, 8.5]]),
        "map.obstacles[1].vertices",
    ),
    (
        "polygon-two-vertices",
        mutate(map__obstacles__1__vertices=[[1, 7], [2.5, 7]]),
        "map.obstacles[1].vertices",
    ),
    ("cable-not-at-base", mutate(cable__nodes=[[1.5, 1.0], [2.0, 5.0]]), "cable.nodes[0]"),
    ("cable-not-at-robot", mutate(cable__nodes=[[1.0, 1.0], [1.0, 4.0]]), "cable.nodes[1]"),
    (
        "cable-crosses-obstacle",
        mutate(cable__nodes=[[1.0, 1.0], [7.0, 1.0], [7.0, 5.0], [2.0, 5.0]]),
        "cable.nodes",
    ),
    (
        "scenario1-cable-crosses",
        mutate(cable={"base": [5.0, 1.0], "length": 12.0}, start={"x": 5.0, "y": 7.0}),
        "cable.base",
    ),
    ("cable-too-short", mutate(cable__length=3.0), "cable.length"),
    ("missing-map", mutate(map=_DELETE), "map"),
    ("missing-goal", mutate(goal=_DELETE), "goal"),
    ("missing-start-y", mutate(start__y=_DELETE), "start.y"),
    ("missing-cable-base", mutate(cable__base=_DELETE), "cable.base"),
    ("missing-obstacle-type", mutate(map__obstacles__0__type=_DELETE), "map.obstacles[0].type"),
    ("unknown-field", mutate(colour="red"), "colour"),
    ("string-number", mutate(goal__x="8"), "goal.x"),
    ("too-many-obstacles", mutate(map__obstacles=[_TINY] * (MAX_OBSTACLES + 1)), "map.obstacles"),
    ("not-an-object", "[1, 2, 3]", "problem"),
]

MALFORMED: list[tuple[str, str]] = [
    ("truncated", json.dumps(CONTRACT)[:-5]),
    ("empty", ""),
    ("trailing-comma", '{"map": {"width": 10,}}'),
    ("not-json", "map: 10x10"),
    ("deep-nesting", "[" * 100_000 + "]" * 100_000),
    ("too-many-digits", '{"map": {"width": 1' + "0" * 5000 + "}}"),
]


def assert_one_line_exit_2(r: subprocess.CompletedProcess[str], *needles: str) -> str:
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _has_reference() -> bool:
    return (REPO / "cli" / "reference.py").exists()


requires_reference = pytest.mark.skipif(not _has_reference(), reason="cli/reference.py missing")


@requires_reference
@pytest.mark.parametrize(("text", "field"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_reference_path_rejects_bad_problem(tmp_path: Path, text: str, field: str) -> None:
    f = tmp_path / "problem.json"
    f.write_text(text, encoding="utf-8")
    line = assert_one_line_exit_2(tcfpp("reference-path", str(f)))
    assert line.startswith(f"error: {field}: "), line


@requires_reference
@pytest.mark.parametrize("text", [m[1] for m in MALFORMED], ids=[m[0] for m in MALFORMED])
def test_reference_path_rejects_malformed_json(tmp_path: Path, text: str) -> None:
    f = tmp_path / "problem.json"
    f.write_text(text, encoding="utf-8")
    assert_one_line_exit_2(tcfpp("reference-path", str(f)), "malformed JSON", str(f))


@requires_reference
def test_reference_path_reads_stdin_and_rejects_bad_problem() -> None:
    line = assert_one_line_exit_2(tcfpp("reference-path", "-", stdin=mutate(map__width=-1)))
    assert line.startswith("error: map.width: ")


@requires_reference
def test_reference_path_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.json"
    assert_one_line_exit_2(tcfpp("reference-path", str(missing)), str(missing))


@requires_reference
@pytest.mark.parametrize(
    ("args", "needle"),
    [(("--method", "astar"), "--method"), (("--k", "abc"), "--k"), (("--k", "0"), "k")],
)
def test_reference_path_bad_options(tmp_path: Path, args: tuple[str, ...], needle: str) -> None:
    f = tmp_path / "problem.json"
    f.write_text(json.dumps(CONTRACT), encoding="utf-8")
    assert_one_line_exit_2(tcfpp("reference-path", str(f), *args), needle)


@requires_reference
def test_reference_path_accepts_the_contract_example(tmp_path: Path) -> None:
    # the control case: the same harness on a valid problem gives exit 0 and JSON
    f = tmp_path / "problem.json"
    f.write_text(json.dumps(CONTRACT), encoding="utf-8")
    r = tcfpp("reference-path", str(f))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["feasible"] is True
    assert out["reference_path"][0] == [2.0, 5.0]
    assert out["reference_path"][-1] == [8.0, 5.0]


# A sample of the same inputs through ``tcfpp render`` (validation is shared).
RENDER_SAMPLE = [
    c
    for c in CASES
    if c[0] in {"start-in-obstacle", "polygon-bow-tie", "cable-not-at-robot", "too-many-obstacles"}
]


@pytest.mark.parametrize(
    ("text", "field"), [c[1:] for c in RENDER_SAMPLE], ids=[c[0] for c in RENDER_SAMPLE]
)
def test_render_rejects_bad_problem(tmp_path: Path, text: str, field: str) -> None:
    f = tmp_path / "problem.json"
    f.write_text(text, encoding="utf-8")
    out = tmp_path / "fig.png"
    line = assert_one_line_exit_2(tcfpp("render", str(f), "--out", str(out)))
    assert line.startswith(f"error: {field}: "), line
    assert not out.exists()
