"""``tcfpp render`` in subprocesses: a PNG of the right size, and bad inputs → exit 2."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tcfpp_core.maps import load_map_dict, load_problem
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.viz import RenderOptions, render_png, trace_from_dict

REPO = Path(__file__).resolve().parent.parent


def tcfpp(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cli.main", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


def png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    w, h = struct.unpack(">II", head[16:24])
    return int(w), int(h)


def same_pixels(a: Path, b: Path) -> bool:
    """Whether two PNGs decode to the same pixels."""
    from matplotlib.image import imread

    return bool(np.array_equal(imread(str(a)), imread(str(b))))


def one_line_exit_2(r: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stdout == ""
    assert "Traceback" not in r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    """dots-1 as a file, a path along the free row y = 4 (between rows 1 and 2), its trace."""
    problem = tmp_path / "problem.json"
    problem.write_text(json.dumps(load_map_dict("dots-1")), encoding="utf-8")
    pts = [[1.0, 5.0], [1.8, 3.8], [8.2, 3.8], [9.0, 5.0]]
    path = tmp_path / "path.json"
    path.write_text(json.dumps({"path": pts}), encoding="utf-8")
    ev = evaluate_path(load_problem("dots-1"), [(x, y) for x, y in pts], record_trace=True)
    trace = tmp_path / "trace.json"
    trace.write_text(json.dumps(ev.trace), encoding="utf-8")
    return {"problem": problem, "path": path, "trace": trace}


def test_render_problem_path_and_trace(tmp_path: Path, files: dict[str, Path]) -> None:
    out = tmp_path / "fig.png"
    r = tcfpp(
        "render",
        str(files["problem"]),
        "--path",
        str(files["path"]),
        "--trace",
        str(files["trace"]),
        "--out",
        str(out),
        "--size",
        "640x480",
        "--snapshots",
        "4",
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {"out": str(out), "width": 640, "height": 480}
    assert png_size(out) == (640, 480)
    # the command drew what the library draws from the same path, trace and options
    pts = tuple(tuple(q) for q in json.loads(files["path"].read_text())["path"])
    trace = trace_from_dict(json.loads(files["trace"].read_text()))
    expected = render_png(
        load_problem("dots-1"),
        tmp_path / "expected.png",
        paths=[("path", pts)],
        trace=trace,
        options=RenderOptions(640, 480, snapshots=4),
    )
    assert same_pixels(out, expected)


def test_render_bundled_map_by_name_default_size(tmp_path: Path) -> None:
    out = tmp_path / "c.png"
    r = tcfpp("render", "complex-2", "--out", str(out), "--no-rays", "--title", "x")
    assert r.returncode == 0, r.stderr
    assert png_size(out) == (800, 800)
    options = RenderOptions(rays=False, title="x")
    expected = render_png(load_problem("complex-2"), tmp_path / "expected.png", options=options)
    assert same_pixels(out, expected)
    assert not same_pixels(out, render_png(load_problem("complex-2"), tmp_path / "rays.png"))


def test_render_accepts_reference_path_output(tmp_path: Path, files: dict[str, Path]) -> None:
    ref = tmp_path / "ref.json"
    ref.write_text(
        json.dumps({"feasible": True, "reference_path": [[1.0, 5.0], [9.0, 5.0]]}),
        encoding="utf-8",
    )
    out = tmp_path / "r.png"
    r = tcfpp("render", str(files["problem"]), "--path", str(ref), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert png_size(out) == (800, 800)
    expected = render_png(
        load_problem("dots-1"),
        tmp_path / "expected.png",
        paths=[("reference path", ((1.0, 5.0), (9.0, 5.0)))],
    )
    assert same_pixels(out, expected)


def test_render_compares_several_paths(tmp_path: Path, files: dict[str, Path]) -> None:
    other = tmp_path / "dijkstra.json"
    other.write_text(
        json.dumps({"method": "dijkstra", "path": [[1.0, 5.0], [1.0, 1.0], [9.0, 5.0]]}),
        encoding="utf-8",
    )
    out = tmp_path / "cmp.png"
    r = tcfpp(
        "render",
        str(files["problem"]),
        "--path",
        str(files["path"]),
        "--path",
        str(other),
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    assert png_size(out) == (800, 800)
    pts = tuple(tuple(q) for q in json.loads(files["path"].read_text())["path"])
    expected = render_png(
        load_problem("dots-1"),
        tmp_path / "expected.png",
        paths=[("path", pts), ("dijkstra", ((1.0, 5.0), (1.0, 1.0), (9.0, 5.0)))],
    )
    assert same_pixels(out, expected)
    # a bad second path is still caught, naming the field
    other.write_text('{"path": [[1, 5]]}', encoding="utf-8")
    one_line_exit_2(
        tcfpp(
            "render",
            str(files["problem"]),
            "--path",
            str(files["path"]),
            "--path",
            str(other),
            "--out",
            str(tmp_path / "x.png"),
        ),
        "path",
    )


BAD_PATHS = [
    ("outside-map", '{"path": [[1, 5], [17, 5]]}', "path[1]"),
    ("one-point", '{"path": [[1, 5]]}', "path"),
    ("not-a-pair", '{"path": [[1, 5], [2]]}', "path[1]"),
    ("nan", '{"path": [[1, 5], [NaN, 5]]}', "path[1]"),
    ("no-path-key", '{"waypoints": [[1, 5], [2, 5]]}', "path"),
    ("not-an-object", "[[1, 5], [2, 5]]", "path"),
    ("infeasible-reference", '{"feasible": false, "reference_path": null}', "reference_path"),
    ("malformed", '{"path": [[1, 5], ', "malformed JSON"),
]


@pytest.mark.parametrize(
    ("text", "needle"), [b[1:] for b in BAD_PATHS], ids=[b[0] for b in BAD_PATHS]
)
def test_bad_path_file(tmp_path: Path, files: dict[str, Path], text: str, needle: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(text, encoding="utf-8")
    out = tmp_path / "x.png"
    one_line_exit_2(
        tcfpp("render", str(files["problem"]), "--path", str(bad), "--out", str(out)), needle
    )
    assert not out.exists()


BAD_TRACES = [
    ("empty-object", "{}", "trace.steps"),
    ("bad-pose", '{"steps": [{"pose": [1, "a", 0]}]}', "trace.steps[0].pose[1]"),
    ("malformed", '{"steps": [', "malformed JSON"),
]


@pytest.mark.parametrize(
    ("text", "needle"), [b[1:] for b in BAD_TRACES], ids=[b[0] for b in BAD_TRACES]
)
def test_bad_trace_file(tmp_path: Path, files: dict[str, Path], text: str, needle: str) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text(text, encoding="utf-8")
    one_line_exit_2(
        tcfpp(
            "render", str(files["problem"]), "--trace", str(bad), "--out", str(tmp_path / "x.png")
        ),
        needle,
    )


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--size", "big"], "--size"),
        (["--size", "10x10"], "width"),
        (["--snapshots", "-2"], "snapshots"),
        (["--out", "/nonexistent-dir/x.png"], "nonexistent-dir"),
    ],
)
def test_bad_options(files: dict[str, Path], extra: list[str], needle: str, tmp_path: Path) -> None:
    args = ["render", str(files["problem"])]
    if "--out" not in extra:
        args += ["--out", str(tmp_path / "x.png")]
    one_line_exit_2(tcfpp(*args, *extra), needle)


def test_missing_files(tmp_path: Path, files: dict[str, Path]) -> None:
    nope = tmp_path / "nope.json"
    one_line_exit_2(tcfpp("render", str(nope), "--out", str(tmp_path / "x.png")), str(nope))
    one_line_exit_2(
        tcfpp(
            "render", str(files["problem"]), "--path", str(nope), "--out", str(tmp_path / "x.png")
        ),
        str(nope),
    )
    one_line_exit_2(tcfpp("render", str(files["problem"])), "--out")


@pytest.mark.parametrize(
    ("content", "label"),
    [
        ({"path": [[1, 5], [9, 5]]}, "mypath"),
        ({"path": [[1, 5], [9, 5]], "label": "TCFPP"}, "TCFPP"),
        ({"method": "voronoi", "path": [[1, 5], [9, 5]]}, "voronoi"),
        ({"method": "yen", "reference_path": [[1, 5], [9, 5]]}, "reference path (yen)"),
    ],
)
def test_path_file_labels(tmp_path: Path, content: dict[str, object], label: str) -> None:
    from cli.render import _read_path

    f = tmp_path / "mypath.json"
    f.write_text(json.dumps(content), encoding="utf-8")
    got_label, pts = _read_path(str(f), load_problem("dots-1"))
    assert got_label == label
    assert pts == ((1.0, 5.0), (9.0, 5.0))
