"""``tcfpp maps`` in a subprocess: listing, printing one map, unknown names."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tcfpp_core.maps import list_maps, load_map_dict
from tcfpp_core.problem import problem_from_dict

REPO = Path(__file__).resolve().parent.parent


def tcfpp(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cli.main", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )


def test_list_is_json_lines_one_per_map() -> None:
    r = tcfpp("maps")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert rows == [i.to_dict() for i in list_maps()]
    names = [row["name"] for row in rows]
    assert names[:3] == ["dots-1", "dots-2", "dots-3"]
    assert {"two-bars-5", "complex-5"} <= set(names)
    assert all(set(row) == {"name", "family", "scenario", "description"} for row in rows)


def test_list_as_table() -> None:
    r = tcfpp("maps", "--table")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].split()[:3] == ["name", "family", "scenario"]
    assert lines[1].split()[:3] == ["dots-1", "dots", "1"]
    assert len(lines) == 1 + len(list_maps())


def test_print_one_map_as_problem_json() -> None:
    r = tcfpp("maps", "two-bars-3")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data == load_map_dict("two-bars-3")
    p = problem_from_dict(data)
    assert p.name == "two-bars-3"
    assert len(p.map.obstacles) == 2


def test_unknown_map_exits_2_with_one_line() -> None:
    r = tcfpp("maps", "dots-99")
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.splitlines()
    assert len(lines) == 1
    assert "name" in lines[0] and "dots-99" in lines[0]
    assert "Traceback" not in r.stderr


def test_bad_option_exits_2_with_one_line() -> None:
    r = tcfpp("maps", "--colour")
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.splitlines()) == 1


@pytest.mark.parametrize("args", [("maps",), ("maps", "dots-1"), ("maps", "--table")])
def test_a_reader_closing_stdout_early_ends_the_command_quietly(args: tuple[str, ...]) -> None:
    # ``tcfpp maps | head``: the reader is gone before the first write (its end of the pipe
    # is closed before the command starts), so every write meets a broken pipe.
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        r = subprocess.run(
            [sys.executable, "-m", "cli.main", *args],
            cwd=REPO,
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=60,
        )
    finally:
        os.close(write_end)
    assert r.stderr == ""
    assert r.returncode == 141  # 128 + SIGPIPE, as a shell reports for `yes | head`
