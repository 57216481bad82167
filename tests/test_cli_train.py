"""``tcfpp train`` in a subprocess: the label of the plan, the exit status, the files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

ROOM = {
    "map": {"width": 4, "height": 3, "obstacles": []},
    "start": {"x": 1, "y": 1.5, "theta": 0},
    "goal": {"x": 3, "y": 1.5},
    "cable": {"base": [0.5, 1.5], "length": 10},
}
DETOUR = {
    "map": {
        "width": 6,
        "height": 4,
        "obstacles": [{"type": "rectangle", "min": [2.8, 0.0], "max": [3.2, 3.0]}],
    },
    "robot": {"radius": 0.3},
    "start": {"x": 1, "y": 1, "theta": 0},
    "goal": {"x": 5, "y": 1},
    "cable": {"base": [0.2, 1.0], "length": 20},
}


def train(
    tmp_path: Path, problem: dict, timesteps: int, options: dict
) -> subprocess.CompletedProcess[str]:
    f = tmp_path / "problem.json"
    f.write_text(json.dumps(problem))
    return subprocess.run(
        [
            sys.executable, "-m", "cli.main", "train", str(f), "--quiet", "--preset", "table1",
            "--timesteps", str(timesteps), "--options", json.dumps(options),
            "--out", str(tmp_path / "pol"),
        ],
        cwd=REPO, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_a_plan_that_reaches_the_goal_exits_0(tmp_path: Path) -> None:
    opts = {"learning_starts": 200, "buffer_size": 1000, "net_arch": [8]}
    r = train(tmp_path, ROOM, 2000, {**opts, "exploration_fraction": 0.5})
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["outcome"] == "reached_goal" and out["plan_source"] == "final"
    assert out["planned_path"][-1] == [3.0, 1.5]
    assert Path(out["policy_file"]).is_file() and Path(out["metadata_file"]).is_file()
    meta = json.loads(Path(out["metadata_file"]).read_text())
    assert meta["pipeline"]["dqn"]["total_timesteps"] == 2000
    assert r.stderr == ""


def test_a_plan_that_misses_the_goal_exits_1_with_one_line(tmp_path: Path) -> None:
    r = train(tmp_path, DETOUR, 64, {"learning_starts": 64, "net_arch": [8]})
    assert r.returncode == 1
    out = json.loads(r.stdout)
    assert out["outcome"] == "goal_not_reached" and out["plan_source"] == "none"
    assert out["reached_goal"] is False and out["fallback"]["kind"] == "guide"
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tcfpp train: No trained policy's plan")
