"""The renderer: PNG size, what is drawn, trace parsing."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Pose
from tcfpp_core.viz import RenderOptions, TraceView, render_png, trace_from_dict
from tcfpp_core.viz.render import _snapshot_indices

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) from the IHDR chunk, which the PNG format puts first."""
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC
    assert head[12:16] == b"IHDR"
    w, h = struct.unpack(">II", head[16:24])
    return int(w), int(h)


def pixels(path: Path) -> np.ndarray:
    from matplotlib.image import imread

    return np.asarray(imread(str(path)))[..., :3]


def count_colour(img: np.ndarray, rgb: tuple[float, float, float], tol: float = 0.08) -> int:
    return int(np.all(np.abs(img - np.asarray(rgb)) < tol, axis=-1).sum())


RED = (1.0, 0.0, 0.0)
ORANGE = (1.0, 0x7F / 255, 0x0E / 255)  # "tab:orange", cable–obstacle contacts


@pytest.mark.parametrize(("w", "h"), [(800, 800), (640, 480), (300, 500)])
def test_png_has_the_requested_size(tmp_path: Path, w: int, h: int) -> None:
    out = render_png(load_problem("dots-1"), tmp_path / "f.png", options=RenderOptions(w, h))
    assert out == tmp_path / "f.png"
    assert png_size(out) == (w, h)


def test_path_is_drawn_in_red(tmp_path: Path) -> None:
    p = load_problem("dots-1")
    bare = render_png(p, tmp_path / "bare.png")
    with_path = render_png(p, tmp_path / "path.png", path=[(1.0, 5.0), (1.0, 9.0), (9.0, 9.0)])
    # the goal flag is red in both; the 12 m path adds many red pixels
    n_bare, n_path = count_colour(pixels(bare), RED), count_colour(pixels(with_path), RED)
    assert n_path > n_bare + 500


def test_rays_can_be_switched_off(tmp_path: Path) -> None:
    p = load_problem("dots-2")
    on = render_png(p, tmp_path / "on.png")
    off = render_png(p, tmp_path / "off.png", options=RenderOptions(rays=False))

    # dashed, thin, anti-aliased: count cyan-ish pixels (green and blue well above red,
    # green close to blue) rather than the exact colour
    def cyanish(img: np.ndarray) -> int:
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        return int(((g - r > 0.2) & (b - r > 0.2) & (np.abs(g - b) < 0.12)).sum())

    assert cyanish(pixels(on)) > cyanish(pixels(off)) + 500


def test_trace_snapshots_and_contacts(tmp_path: Path) -> None:
    p = load_problem("dots-1")
    n = 50
    poses = tuple(Pose(1.0 + 0.15 * i, 4.0, 0.0) for i in range(n))
    cables = tuple(((0.5, 3.5), (pose.x - 0.5, pose.y)) for pose in poses)
    flags = {"cable_obstacle": tuple(i % 5 == 0 for i in range(n))}
    trace = TraceView(poses, cables, flags)
    no_contacts = TraceView(poses, cables, {"cable_obstacle": (False,) * n})
    a = render_png(p, tmp_path / "a.png", trace=trace)
    b = render_png(p, tmp_path / "b.png", trace=no_contacts)
    assert png_size(a) == (800, 800)
    assert count_colour(pixels(a), ORANGE) > count_colour(pixels(b), ORANGE) + 20


def test_snapshot_indices() -> None:
    assert _snapshot_indices(101, 3) == [0, 50, 100]
    assert _snapshot_indices(10, 1) == [9]
    assert _snapshot_indices(10, 0) == []
    assert _snapshot_indices(2, 5) == [0, 1]
    assert _snapshot_indices(0, 3) == []


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"width": 10}, "width"),
        ({"height": 10_000}, "height"),
        ({"dpi": 1}, "dpi"),
        ({"snapshots": -1}, "snapshots"),
    ],
)
def test_render_options_are_checked(kwargs: dict[str, int], field: str) -> None:
    with pytest.raises(InvalidOption) as info:
        RenderOptions(**kwargs)  # type: ignore[arg-type]
    assert info.value.field == field


def test_trace_from_simulator_output() -> None:
    from tcfpp_core.sim.evaluate import evaluate_path

    p = load_problem("two-bars-1")
    ev = evaluate_path(p, [(2.0, 2.0), (4.0, 2.0)], record_trace=True)
    assert ev.trace is not None
    view = trace_from_dict(ev.trace)
    steps = ev.trace["steps"]
    assert len(view.poses) == len(steps) == len(view.cables)
    assert view.poses[0] == Pose(*steps[0]["pose"])
    assert view.cables[-1][0] == pytest.approx(p.cable.base)
    assert set(view.flags) == {"cable_obstacle", "cable_robot", "robot_obstacle", "tether_limit"}
    assert view.flags["cable_obstacle"] == tuple(s["cable_obstacle"] for s in steps)


def test_trace_columnar_form() -> None:
    view = trace_from_dict(
        {
            "poses": [[1, 1, 0], {"x": 2, "y": 1}],
            "cables": [[[0, 0], [1, 1]], [[0, 0], [2, 1]]],
            "cable_robot": [False, True],
        }
    )
    assert view.poses == (Pose(1.0, 1.0, 0.0), Pose(2.0, 1.0, 0.0))
    assert view.cables[1] == ((0.0, 0.0), (2.0, 1.0))
    assert view.flags == {"cable_robot": (False, True)}


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ([1, 2], "trace"),
        ({}, "trace.steps"),
        ({"steps": []}, "trace.steps"),
        ({"steps": "abc"}, "trace.steps"),
        ({"steps": [{"pose": [1, 2, 3]}, 7]}, "trace.steps[1]"),
        ({"steps": [{"pose": [1, float("nan"), 0]}]}, "trace.steps[0].pose[1]"),
        ({"steps": [{"pose": "1,2"}]}, "trace.steps[0].pose"),
        ({"steps": [{"pose": [1, 2], "cable": [[0, 0], [1]]}]}, "trace.steps[0].cable[1]"),
        ({"steps": [{"pose": [1, 2], "cable": [[0, 0]]}, {"pose": [1, 2]}]}, "trace.steps"),
        ({"poses": [[1, 2]], "cable_robot": [True, False]}, "trace.cable_robot"),
        ({"poses": [[1, 2]], "cables": []}, "trace.cables"),
    ],
)
def test_bad_traces(data: object, field: str) -> None:
    with pytest.raises(InvalidPath) as info:
        trace_from_dict(data)
    assert info.value.field == field


def test_importing_viz_does_not_import_matplotlib() -> None:
    code = (
        "import sys, tcfpp_core.viz, tcfpp_core.maps; "
        "sys.exit(1 if any(m.startswith('matplotlib') for m in sys.modules) else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0


def test_compared_paths_get_their_own_colours(tmp_path: Path) -> None:
    p = load_problem("dots-1")
    green = (0x2C / 255, 0xA0 / 255, 0x2C / 255)  # "tab:green", the second path
    one = render_png(p, tmp_path / "one.png", path=[(1.0, 5.0), (1.0, 9.0), (9.0, 9.0)])
    two = render_png(
        p,
        tmp_path / "two.png",
        path=[(1.0, 5.0), (1.0, 9.0), (9.0, 9.0)],
        paths=[("dijkstra", [(1.0, 5.0), (1.0, 1.0), (9.0, 1.0), (9.0, 5.0)])],
    )
    # the cable base is tab:green too; the 16 m second path adds many more
    assert count_colour(pixels(two), green) > count_colour(pixels(one), green) + 500
    assert count_colour(pixels(two), RED) > 500


def test_a_shifted_and_turned_map_is_drawn_in_its_own_frame() -> None:
    # A SLAM map's grid frame lies shifted and turned in the map frame; every answer gives
    # map coordinates, so the picture's axes must read them too.
    import dataclasses
    import math

    from tcfpp_core.problem import Frame
    from tcfpp_core.viz.render import RenderOptions as Opts
    from tcfpp_core.viz.render import _frame_world, _new_figure

    wmap = load_problem("dots-1").map
    frame = Frame(x=3.0, y=-2.0, yaw=0.6)
    turned = dataclasses.replace(wmap, frame=frame)
    fig, ax = _new_figure(Opts(400, 400))
    (line,) = ax.plot([1.0, 9.0], [1.0, 9.0], "-o")  # grid-frame points
    text = ax.text(5.0, 5.0, "id")
    note = ax.annotate("leg", (9.0, 1.0), xytext=(4, 4), textcoords="offset points")
    arrow = ax.annotate("to", (1.0, 9.0), xytext=(2.0, 8.0))  # its text in data coordinates
    corner = ax.text(0.02, 0.02, "corner", transform=ax.transAxes)  # not in data coordinates
    _frame_world(ax, turned, "t", 9.0)
    fig.canvas.draw()

    def shown(artist_transform: object, p: tuple[float, float]) -> np.ndarray:
        return np.asarray(artist_transform.transform([p]))[0]  # type: ignore[attr-defined]

    for p in [(1.0, 1.0), (9.0, 9.0)]:
        # the grid point is drawn where its map-frame coordinates are on the axes
        assert np.allclose(shown(line.get_transform(), p), shown(ax.transData, frame.to_map(p)))
    assert np.allclose(
        shown(text.get_transform(), (5.0, 5.0)), shown(ax.transData, frame.to_map((5.0, 5.0)))
    )
    assert np.allclose(
        note.get_window_extent().p0,
        shown(ax.transData, frame.to_map((9.0, 1.0))) + np.asarray([4, 4]) * fig.dpi / 72,
        atol=5.0,  # the extent starts at the text's descent, below its anchor
    )
    assert np.allclose(
        arrow.get_window_extent().p0, shown(ax.transData, frame.to_map((2.0, 8.0))), atol=5.0
    )
    assert corner.get_transform() is ax.transAxes
    # the view holds the world box's four corners in the map frame, and little more
    corners = [
        frame.to_map(c)
        for c in [(0, 0), (wmap.width, 0), (0, wmap.height), (wmap.width, wmap.height)]
    ]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    xs, ys = [c[0] for c in corners], [c[1] for c in corners]
    assert x0 < min(xs) and max(xs) < x1 and y0 < min(ys) and max(ys) < y1
    assert x1 - x0 < 1.1 * (max(xs) - min(xs)) or y1 - y0 < 1.1 * (max(ys) - min(ys))
    assert ax.get_xlabel() == "x [m] (frame map)"
    # an identity frame draws as before: plain data coordinates
    _, ax2 = _new_figure(Opts(400, 400))
    (plain,) = ax2.plot([1.0], [1.0], "o")
    _frame_world(ax2, wmap, "p", 9.0)
    assert plain.get_transform() is ax2.transData
    assert (ax2.get_xlabel(), math.isclose(ax2.get_xlim()[0], -0.02 * wmap.width)) == (
        "x [m]",
        True,
    )


@pytest.mark.parametrize("yaw", [0.0, 0.6, -2.5])
def test_the_goal_flag_stands_upright_on_a_turned_map(yaw: float) -> None:
    # The picture shows the map frame, so the goal's flag stands up and flies to the right
    # in it, however the grid frame is turned.
    import dataclasses

    from matplotlib.patches import Polygon as MplPolygon

    from tcfpp_core.problem import Frame
    from tcfpp_core.viz.render import RenderOptions as Opts
    from tcfpp_core.viz.render import _draw_cable_start_goal, _frame_world, _new_figure

    problem = load_problem("dots-1")
    turned = dataclasses.replace(problem.map, frame=Frame(x=3.0, y=-2.0, yaw=yaw))
    problem = dataclasses.replace(problem, map=turned)
    fig, ax = _new_figure(Opts(400, 400))
    _draw_cable_start_goal(ax, problem)
    _frame_world(ax, turned, "t", 9.0)
    fig.canvas.draw()
    (pole,) = [ln for ln in ax.lines if ln.get_color() == "darkred"]
    foot, top = pole.get_transform().transform(np.column_stack(pole.get_data()))
    goal = ax.transData.transform([turned.frame.to_map(problem.goal.xy)])[0]
    assert np.allclose(foot, goal)
    assert abs(top[0] - foot[0]) < 1e-6 and top[1] - foot[1] > 5  # straight up on screen
    (flag,) = [p for p in ax.patches if isinstance(p, MplPolygon)]
    corners = flag.get_transform().transform(flag.get_xy())
    assert max(corners[:, 0]) - foot[0] > 3  # it flies to the right
    assert np.allclose(corners[:, 0].min(), foot[0])
