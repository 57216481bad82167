"""``tcfpp mission new|leg|progress|show`` on a local mission file, in subprocesses: the
same semantics as the service (the three-leg mission, the advice), and bad input exits 2
with one line on stderr."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tcfpp_core.maps import load_problem
from tests.mission_helpers import (
    FAR_GOAL,
    LOOP_ROUND_6,
    THREE_GOALS,
    class_and_taut,
    poses_along,
)

REPO = Path(__file__).resolve().parent.parent


def tcfpp(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cli.main", "mission", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )


def ok(*args: str) -> dict:
    r = tcfpp(*args)
    assert r.returncode == 0 and not r.stderr.strip(), r.stderr
    return json.loads(r.stdout)


def test_a_mission_in_a_file(tmp_path: Path) -> None:
    f = str(tmp_path / "m.json")
    ok("new", f, "--map", "dots-1", "--planner", '{"max_candidates": 10}')
    tracks = []
    for goal in THREE_GOALS:
        leg = ok("leg", f, "--goal", str(goal[0]), str(goal[1]))
        assert leg["feasible"] and leg["leg"] == len(tracks)
        tracks.append(poses_along(leg["guide"]))
        poses = tmp_path / "poses.json"
        poses.write_text(json.dumps({"poses": tracks[-1]}))
        out = ok("progress", f, "--poses", str(poses))
    p = load_problem("dots-1")
    h, taut = class_and_taut(p.map, p.cable.base, [p.cable.base, p.start.xy], tracks)
    assert out["state"]["cable"]["h_signature"] == list(h)
    assert out["state"]["cable"]["taut_length"] == pytest.approx(taut, abs=1e-9)
    loop = tmp_path / "loop.json"
    loop.write_text(json.dumps(poses_along(LOOP_ROUND_6)))  # a bare list works too
    ok("progress", f, "--poses", str(loop))
    refused = ok("leg", f, "--goal", str(FAR_GOAL[0]), str(FAR_GOAL[1]))
    assert refused["leg"] is None and refused["advice"]["kind"] == "via_point"
    via = refused["advice"]["via_point"]
    back = ok(
        "leg",
        f,
        "--goal",
        str(via[0]),
        str(via[1]),
        "--h-signature",
        json.dumps(refused["advice"]["h_signature"]),
    )
    assert back["feasible"]
    ok("progress", f, "--planned")  # the robot drove the return leg's plan
    assert ok("leg", f, "--goal", str(FAR_GOAL[0]), str(FAR_GOAL[1]))["feasible"]
    shown = ok("show", f)
    assert shown["format"] == "tcfpp-mission/1" and len(shown["legs"]) == 6
    assert shown["legs"][4]["reports"][0]["source"] == "assumed"
    png = tmp_path / "m.png"
    assert ok("show", f, "--png", str(png))["out"] == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["leg", "{f}", "--goal", "3.75", "3.75"], "goal:"),
        (["leg", "{f}", "--goal", "5", "9", "--h-signature", "[42]"], "h_signature[0]"),
        (["leg", "{f}", "--goal", "5", "9", "--h-signature", "[oops"], "h_signature"),
        (["progress", "{f}", "--poses", "{bad}"], "poses[0]"),
        (["progress", "{f}", "--planned"], "planned"),
        (["new", "{f}", "--map", "dots-1"], "exists"),
        (["show", "{other}"], "format"),
        (["leg", "{f}"], "--goal"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path: Path, args: list[str], needle: str) -> None:
    f = tmp_path / "m.json"
    ok("new", str(f), "--map", "dots-1")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"poses": [[9.0, 9.0, 0.0]]}))
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"map": {}}))
    subs = {"{f}": str(f), "{bad}": str(bad), "{other}": str(other)}
    r = tcfpp(*[subs.get(a, a) for a in args])
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], r.stderr
