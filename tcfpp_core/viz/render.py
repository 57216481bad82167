"""Draw a problem, a path and a tracking trace to a PNG, like the paper's Fig. 5.

The picture shows the map (its edges are walls), the obstacles with their 1-based ids
and their h-signature rays (dashed, from the anchor straight up to the top edge, the
convention of ``docs/homotopy.md``), the start (blue dot, with the robot disc and its
heading), the goal (red flag), the cable base (green dot), the current cable (grey), a
given or reference path (red), and from a trace the tracked path (blue) and a few
snapshots of the robot and its cable (as Fig. 5 A–C). Steps with a contact are marked on
the tracked path: cable–obstacle (Eq. 8) orange, cable–robot (Eq. 9) purple.

matplotlib is imported only inside the drawing functions (never when this module is
imported), and drawn through its object-oriented API on an Agg canvas (no pyplot, no
global backend switch), so :func:`render_png` is safe in a headless worker and in threads.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.problem import Frame, Pose, Problem, Rectangle, WorldMap

if TYPE_CHECKING:  # pragma: no cover - annotations only; matplotlib is imported lazily
    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "IMAGE_FORMATS",
    "RenderOptions",
    "TraceView",
    "render_image",
    "render_map_image",
    "render_png",
    "trace_from_dict",
]

_PATH_COLOURS = ("red", "tab:green", "royalblue", "darkorange", "darkviolet", "saddlebrown")
"""Colours of the drawn paths: the first (``path``) red like the paper's TCFPP path."""

_CONTACT_KEYS = ("cable_obstacle", "cable_robot", "robot_obstacle", "tether_limit")


@dataclass(frozen=True, slots=True)
class TraceView:
    """The parts of a tracking trace that the picture uses.

    Attributes:
        poses: the robot pose at each recorded step, first to last [m, rad].
        cables: the cable nodes (base first) at each recorded step [m]; may be empty if
            the trace does not record the cable, else as long as ``poses``.
        flags: per contact kind (``cable_obstacle``, ``cable_robot``, ``robot_obstacle``,
            ``tether_limit``), one bool per step; kinds absent from the trace are absent.
    """

    poses: tuple[Pose, ...]
    cables: tuple[Polyline, ...] = ()
    flags: Mapping[str, tuple[bool, ...]] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class RenderOptions:
    """How to draw.

    Attributes:
        width: image width [px].
        height: image height [px].
        dpi: dots per inch (fixes the font and line sizes relative to the pixels).
        snapshots: how many robot + cable snapshots to draw from a trace (evenly spaced
            over the steps, first and last included); 0 draws none.
        rays: draw the h-signature rays and the obstacle ids.
        title: the title; ``None`` uses the problem's name and scenario.
    """

    width: int = 800
    height: int = 800
    dpi: int = 100
    snapshots: int = 3
    rays: bool = True
    title: str | None = None

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not 64 <= v <= 8000:
                raise InvalidOption(f"must be between 64 and 8000 pixels, got {v}", name)
        if not 10 <= self.dpi <= 1000:
            raise InvalidOption(f"must be between 10 and 1000, got {self.dpi}", "dpi")
        if not 0 <= self.snapshots <= 50:
            raise InvalidOption(f"must be between 0 and 50, got {self.snapshots}", "snapshots")


# ---------------------------------------------------------------------------------------
# Trace parsing
# ---------------------------------------------------------------------------------------


def _num(v: object, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise InvalidPath("must be a finite number", where)
    return float(v)


def _pose(v: object, where: str) -> Pose:
    if isinstance(v, Mapping):
        for k in ("x", "y"):
            if k not in v:
                raise InvalidPath("missing required field", f"{where}.{k}")
        th = _num(v["theta"], f"{where}.theta") if "theta" in v else 0.0
        return Pose(_num(v["x"], f"{where}.x"), _num(v["y"], f"{where}.y"), th)
    if isinstance(v, Sequence) and not isinstance(v, str | bytes) and len(v) in (2, 3):
        vals = [_num(c, f"{where}[{i}]") for i, c in enumerate(v)]
        return Pose(vals[0], vals[1], vals[2] if len(vals) == 3 else 0.0)
    raise InvalidPath("must be [x, y, theta] or {x, y, theta}", where)


def _polyline(v: object, where: str) -> Polyline:
    if isinstance(v, str | bytes) or not isinstance(v, Sequence):
        raise InvalidPath("must be a list of [x, y] points", where)
    out = []
    for i, p in enumerate(v):
        if isinstance(p, str | bytes) or not isinstance(p, Sequence) or len(p) != 2:
            raise InvalidPath("must be a pair [x, y] of numbers", f"{where}[{i}]")
        out.append((_num(p[0], f"{where}[{i}][0]"), _num(p[1], f"{where}[{i}][1]")))
    return tuple(out)


def _first(obj: Mapping[str, Any], keys: Sequence[str]) -> str | None:
    return next((k for k in keys if k in obj), None)


_Columns = tuple[list[Pose], list[Polyline], dict[str, list[bool]]]
"""Poses, cables and contact flags read from a trace, before the common checks."""


def trace_from_dict(data: object, where: str = "trace", frame: Frame | None = None) -> TraceView:
    """Read the picture's view of a trace JSON (``tcfpp simulate --trace``, an
    evaluation's ``trace``), its poses and cables given in ``frame``'s map frame (as every
    trace the service and the command line write) and returned in the grid frame the
    picture is drawn in (``None``: given in the grid frame).

    Accepted shapes: ``{"steps": [{"pose": [x, y, θ], "cable": [[x, y], ...],
    "cable_obstacle": b, ...}, ...]}`` (contact flags at the step's top level or under
    ``"contacts"``/``"flags"``; the pose also as ``{"x", "y", "theta"}`` or as top-level
    ``x``, ``y``, ``theta``), or the same fields as parallel lists at the top level
    (``{"poses": [...], "cables": [...], "cable_obstacle": [...]}``).

    Raises:
        InvalidPath: naming the offending field (``trace.steps[3].pose``).
    """
    if not isinstance(data, Mapping):
        raise InvalidPath("the trace must be a JSON object", where)
    if "steps" in data:
        poses, cables, flags = _read_steps(data["steps"], f"{where}.steps")
    else:
        poses, cables, flags = _read_columns(data, where)
    for key, col in flags.items():
        if len(col) != len(poses):
            raise InvalidPath("must have one flag per step", f"{where}.{key}")
    if not poses:
        raise InvalidPath("the trace has no steps", f"{where}.steps")
    if frame is not None and not frame.is_identity:
        poses = [Pose(*frame.to_grid(p.xy), frame.heading_to_grid(p.theta)) for p in poses]
        cables = [tuple(frame.to_grid(q) for q in c) for c in cables]
    return TraceView(
        poses=tuple(poses),
        cables=tuple(cables),
        flags={k: tuple(v) for k, v in flags.items()},
    )


def _read_steps(steps: object, where: str) -> _Columns:
    """The ``{"steps": [{...}, ...]}`` shape; ``where`` names the steps list."""
    if isinstance(steps, str | bytes) or not isinstance(steps, Sequence):
        raise InvalidPath("must be a list of steps", where)
    poses: list[Pose] = []
    cables: list[Polyline] = []
    flags: dict[str, list[bool]] = {}
    for i, step in enumerate(steps):
        sw = f"{where}[{i}]"
        if not isinstance(step, Mapping):
            raise InvalidPath("must be an object", sw)
        pk = _first(step, ("pose", "robot"))
        poses.append(_pose(step[pk] if pk else step, f"{sw}.{pk}" if pk else sw))
        ck = _first(step, ("cable", "cable_nodes", "nodes"))
        if ck is not None:
            cables.append(_polyline(step[ck], f"{sw}.{ck}"))
        fk = _first(step, ("contacts", "flags"))
        fobj = step[fk] if fk is not None and isinstance(step[fk], Mapping) else step
        for key in _CONTACT_KEYS:
            if key in fobj:
                flags.setdefault(key, []).append(bool(fobj[key]))
    if cables and len(cables) != len(poses):
        raise InvalidPath("every step must record the cable, or none", where)
    return poses, cables, flags


def _read_columns(data: Mapping[str, Any], where: str) -> _Columns:
    """The parallel-lists shape ``{"poses": [...], "cables": [...], "<flag>": [...]}``."""
    pk = _first(data, ("poses", "pose", "robot"))
    if pk is None:
        raise InvalidPath("missing required field 'steps' (or 'poses')", f"{where}.steps")
    raw = data[pk]
    if isinstance(raw, str | bytes) or not isinstance(raw, Sequence):
        raise InvalidPath("must be a list of poses", f"{where}.{pk}")
    poses = [_pose(p, f"{where}.{pk}[{i}]") for i, p in enumerate(raw)]
    ck = _first(data, ("cables", "cable", "cable_nodes", "nodes"))
    cables: list[Polyline] = []
    if ck is not None:
        rawc = data[ck]
        if isinstance(rawc, str | bytes) or not isinstance(rawc, Sequence):
            raise InvalidPath("must be a list of cables", f"{where}.{ck}")
        cables = [_polyline(c, f"{where}.{ck}[{i}]") for i, c in enumerate(rawc)]
        if len(cables) != len(poses):
            raise InvalidPath("must have one cable per pose", f"{where}.{ck}")
    fk = _first(data, ("contacts", "flags"))
    fobj = data[fk] if fk is not None and isinstance(data[fk], Mapping) else data
    flags: dict[str, list[bool]] = {}
    for key in _CONTACT_KEYS:
        if key in fobj:
            col = fobj[key]
            if isinstance(col, str | bytes) or not isinstance(col, Sequence):
                raise InvalidPath("must be a list of booleans", f"{where}.{key}")
            flags[key] = [bool(b) for b in col]
    return poses, cables, flags


# ---------------------------------------------------------------------------------------
# Drawing
# ---------------------------------------------------------------------------------------


def _snapshot_indices(n_steps: int, k: int) -> list[int]:
    """``k`` step indices evenly spread over ``n_steps``, first and last included."""
    if k <= 0 or n_steps == 0:
        return []
    if k == 1:
        return [n_steps - 1]
    return sorted({round(i * (n_steps - 1) / (k - 1)) for i in range(k)})


IMAGE_FORMATS = {"png": "image/png", "svg": "image/svg+xml"}
"""The picture formats and their media types."""


def render_png(
    problem: Problem,
    out: str | Path,
    *,
    path: Sequence[Point] | None = None,
    paths: Sequence[tuple[str, Sequence[Point]]] = (),
    trace: TraceView | None = None,
    options: RenderOptions = RenderOptions(),
) -> Path:
    """Draw ``problem`` (and ``path``, ``trace``) to the PNG file ``out``.

    Args:
        problem: the validated problem.
        out: the PNG file to write (its folder must exist).
        path: a given or reference path, start to goal [m], drawn in red.
        paths: more ``(label, path)`` pairs to compare (as the paper's Fig. 5 D), drawn in
            green, blue, orange, purple, ... (the paper: Dijkstra green, Voronoi blue).
        trace: a tracking trace (:func:`trace_from_dict`): tracked path and snapshots.
        options: image size and what to draw.

    Returns:
        The path of the written file. The image is exactly ``options.width`` x
        ``options.height`` pixels.
    """
    target = Path(out)
    target.write_bytes(render_image(problem, path=path, paths=paths, trace=trace, options=options))
    return target


def render_image(
    problem: Problem,
    *,
    path: Sequence[Point] | None = None,
    paths: Sequence[tuple[str, Sequence[Point]]] = (),
    trace: TraceView | None = None,
    options: RenderOptions = RenderOptions(),
    fmt: str = "png",
) -> bytes:
    """The picture of :func:`render_png` as bytes, in ``fmt`` (a key of
    :data:`IMAGE_FORMATS`: ``"png"`` or ``"svg"``).

    Raises:
        InvalidOption: an unknown ``fmt`` (field ``format``).
    """
    if fmt not in IMAGE_FORMATS:
        raise InvalidOption(f"must be one of {sorted(IMAGE_FORMATS)}, got {fmt!r}", "format")
    fig, ax = _new_figure(options)
    fs = _font_size(options)
    # Artists of equal zorder are drawn in the order they are added: keep this order.
    _draw_map(ax, problem, options.rays, fs)
    _draw_cable_start_goal(ax, problem)
    handles = _problem_handles(problem, options.rays)
    drawn = ([("path", path)] if path is not None else []) + list(paths)
    handles += _draw_paths(ax, drawn)
    if trace is not None:
        handles += _draw_tracked_path(ax, trace)
        handles += _draw_snapshots(ax, trace, problem.robot.radius, options.snapshots)
    _frame_axes(ax, problem, options.title, fs)
    return _legend_and_save(fig, ax, handles, fs, fmt, options.dpi)


def render_map_image(
    wmap: WorldMap, *, title: str, options: RenderOptions = RenderOptions(), fmt: str = "png"
) -> bytes:
    """A map alone (no robot, cable or goal: an imported map), as :func:`render_image`
    draws its map, in ``fmt`` (``"png"`` or ``"svg"``).

    Raises:
        InvalidOption: an unknown ``fmt`` (field ``format``).
    """
    from matplotlib.lines import Line2D

    if fmt not in IMAGE_FORMATS:
        raise InvalidOption(f"must be one of {sorted(IMAGE_FORMATS)}, got {fmt!r}", "format")
    fig, ax = _new_figure(options)
    fs = _font_size(options)
    _draw_world(ax, wmap, options.rays, fs)
    _frame_world(ax, wmap, options.title or title, fs)
    handles: list[Artist] = []
    if options.rays and wmap.obstacles:
        handles.append(Line2D([], [], color="tab:cyan", ls="--", lw=0.8, label="h-signature rays"))
    return _legend_and_save(fig, ax, handles, fs, fmt, options.dpi)


def _new_figure(o: RenderOptions) -> tuple[Figure, Axes]:
    """A figure of exactly ``o.width`` x ``o.height`` pixels on an Agg canvas, one axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(o.width / o.dpi, o.height / o.dpi), dpi=o.dpi)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def _font_size(o: RenderOptions) -> float:
    """Base font size [pt]: 9 pt on an 800 px image, scaled with it, within 6-11 pt."""
    return max(6.0, min(11.0, 9.0 * min(o.width, o.height) / 800.0))


def _draw_map(ax: Axes, problem: Problem, rays: bool, fs: float) -> None:
    """The problem's map: :func:`_draw_world`."""
    _draw_world(ax, problem.map, rays, fs)


def _draw_world(ax: Axes, wmap: WorldMap, rays: bool, fs: float) -> None:
    """The map edges (walls), the obstacles and, if ``rays``, their rays and 1-based ids."""
    from matplotlib.patches import Patch
    from matplotlib.patches import Polygon as MplPolygon
    from matplotlib.patches import Rectangle as MplRectangle
    from matplotlib.patheffects import withStroke

    w, h = wmap.width, wmap.height
    ax.add_patch(MplRectangle((0, 0), w, h, fill=False, lw=2.0, ec="black", zorder=5))
    for piece in wmap.wall_pieces:  # beyond the free-space boundary: wall
        coords = list(piece.exterior.coords)
        ax.add_patch(MplPolygon(coords, closed=True, fc="0.7", ec="none", zorder=2))
    if wmap.boundary:  # an imported map's outer wall, inside the world box
        wall = MplPolygon(wmap.boundary, closed=True, fill=False, lw=1.6, ec="black")
        wall.set_zorder(5)
        ax.add_patch(wall)
    for k, (ob, anchor) in enumerate(zip(wmap.obstacles, wmap.anchors, strict=True)):
        patch: Patch
        if isinstance(ob, Rectangle):
            patch = MplRectangle(
                ob.min, ob.max[0] - ob.min[0], ob.max[1] - ob.min[1], fc="0.45", ec="0.15"
            )
        else:
            patch = MplPolygon(ob.vertices, closed=True, fc="0.45", ec="0.15")
        patch.set_zorder(2)
        ax.add_patch(patch)
        if rays:
            ax.plot(
                [anchor[0], anchor[0]],
                [anchor[1], min(h, getattr(anchor, "top", h))],
                ls="--",
                lw=0.8,
                color="tab:cyan",
                alpha=0.9,
                zorder=1,
            )
            # the id sits on the anchor, white with a dark outline: readable on the
            # obstacle and, for obstacles smaller than the label, on the background
            ax.text(
                anchor[0],
                anchor[1],
                str(k + 1),
                ha="center",
                va="center",
                color="white",
                fontsize=fs * 0.85,
                fontweight="bold",
                zorder=8,
                path_effects=[withStroke(linewidth=2.0, foreground="black")],
            )


def _draw_cable_start_goal(ax: Axes, problem: Problem) -> None:
    """The problem's current cable, the start (robot disc and heading), the goal flag and
    the cable base."""
    from matplotlib.patches import Circle
    from matplotlib.patches import Polygon as MplPolygon

    r = problem.robot.radius
    ax.plot(*zip(*problem.cable_polyline, strict=True), color="0.55", lw=1.6, zorder=3)
    s = problem.start
    ax.add_patch(Circle(s.xy, r, fill=False, ec="tab:blue", lw=1.2, zorder=4))
    ax.plot(
        [s.x, s.x + r * math.cos(s.theta)],
        [s.y, s.y + r * math.sin(s.theta)],
        color="tab:blue",
        lw=1.2,
        zorder=4,
    )
    ax.plot(*s.xy, "o", color="tab:blue", ms=6, zorder=7)
    g = problem.goal
    pole = 0.8 * max(r, 0.3)
    # The flag stands upright in the picture, which shows the map frame: its "up" and
    # "right", written in the grid frame everything is drawn in, are the map frame's +y
    # and +x turned back by the grid's yaw.
    yaw = problem.map.frame.yaw
    up = (math.sin(yaw), math.cos(yaw))
    right = (math.cos(yaw), -math.sin(yaw))

    def at(a: float, b: float) -> tuple[float, float]:
        """The goal plus ``a`` pole lengths rightwards and ``b`` upwards."""
        return (
            g.x + pole * (a * right[0] + b * up[0]),
            g.y + pole * (a * right[1] + b * up[1]),
        )

    top = at(0.0, 1.0)
    ax.plot([g.x, top[0]], [g.y, top[1]], color="darkred", lw=1.5, zorder=7)
    ax.add_patch(
        MplPolygon(
            [top, at(0.55, 0.78), at(0.0, 0.56)],
            closed=True,
            fc="red",
            ec="darkred",
            zorder=7,
        )
    )
    ax.plot(*g.xy, "o", color="red", ms=4, zorder=7)
    ax.plot(*problem.cable.base, "o", color="tab:green", ms=7, mec="darkgreen", zorder=7)


def _problem_handles(problem: Problem, rays: bool) -> list[Artist]:
    """Legend entries of :func:`_draw_cable_start_goal` and :func:`_draw_map`."""
    from matplotlib.lines import Line2D

    handles: list[Artist] = [
        Line2D([], [], marker="o", ls="", color="tab:blue", label="start"),
        Line2D([], [], marker=">", ls="", color="red", label="goal"),
        Line2D([], [], marker="o", ls="", color="tab:green", label="cable base"),
        Line2D([], [], color="0.55", lw=1.6, label="cable"),
    ]
    if rays and problem.map.obstacles:
        handles.append(Line2D([], [], color="tab:cyan", ls="--", lw=0.8, label="h-signature rays"))
    return handles


def _draw_paths(ax: Axes, drawn: Sequence[tuple[str, Sequence[Point]]]) -> list[Artist]:
    """Each ``(label, path)`` with its waypoints, in :data:`_PATH_COLOURS` order; returns
    their legend entries."""
    from matplotlib.lines import Line2D

    handles: list[Artist] = []
    for j, (label, pts) in enumerate(drawn):
        colour = _PATH_COLOURS[j % len(_PATH_COLOURS)]
        ax.plot(*zip(*pts, strict=True), "-o", color=colour, lw=1.8, ms=3, zorder=5)
        handles.append(Line2D([], [], color=colour, lw=1.8, marker="o", ms=3, label=label))
    return handles


def _draw_tracked_path(ax: Axes, trace: TraceView) -> list[Artist]:
    """The tracked path (blue, dashed) and its steps with a cable–obstacle (Eq. 8, orange)
    or cable–robot (Eq. 9, purple) contact; returns their legend entries."""
    from matplotlib.lines import Line2D

    xs = [p.x for p in trace.poses]
    ys = [p.y for p in trace.poses]
    # dashed, so that the given path stays visible underneath where they coincide
    ax.plot(xs, ys, color="tab:blue", lw=1.3, ls=(0, (4, 2)), zorder=6)
    handles: list[Artist] = [
        Line2D([], [], color="tab:blue", lw=1.3, ls=(0, (4, 2)), label="tracked path")
    ]
    for key, colour, label in (
        ("cable_obstacle", "tab:orange", "cable–obstacle contact"),
        ("cable_robot", "tab:purple", "cable–robot contact"),
    ):
        hits = [i for i, b in enumerate(trace.flags.get(key, ())) if b]
        if hits:
            ax.plot([xs[i] for i in hits], [ys[i] for i in hits], ".", color=colour, ms=4, zorder=6)
            handles.append(Line2D([], [], marker=".", ls="", color=colour, label=label))
    return handles


def _draw_snapshots(ax: Axes, trace: TraceView, r: float, k: int) -> list[Artist]:
    """``k`` robot (radius ``r`` [m]) + cable snapshots spread over the trace, the later
    ones darker (as the paper's Fig. 5 A–C); returns their legend entry."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    snaps = _snapshot_indices(len(trace.poses), k)
    for j, i in enumerate(snaps):
        alpha = 0.35 + 0.65 * (j + 1) / len(snaps)
        p = trace.poses[i]
        if trace.cables:
            ax.plot(
                *zip(*trace.cables[i], strict=True), color="0.35", lw=1.0, alpha=alpha, zorder=4
            )
        ax.add_patch(
            Circle(
                (p.x, p.y),
                r,
                fc=(0.12, 0.47, 0.71, 0.2 * alpha),
                ec=(0.0, 0.0, 0.5, alpha),
                lw=1.0,
                zorder=4,
            )
        )
        ax.plot(
            [p.x, p.x + r * math.cos(p.theta)],
            [p.y, p.y + r * math.sin(p.theta)],
            color="navy",
            lw=1.0,
            alpha=alpha,
            zorder=4,
        )
    if not snaps:
        return []
    label = "robot + cable snapshots"
    return [Line2D([], [], marker="o", ls="", color="tab:blue", alpha=0.4, ms=9, label=label)]


def _frame_axes(ax: Axes, problem: Problem, title: str | None, fs: float) -> None:
    """:func:`_frame_world` of the problem's map; the default title names the problem."""
    if title is None:
        name = problem.name or "problem"
        title = f"{name} (Scenario {problem.scenario}, cable {problem.cable.length:g} m)"
    _frame_world(ax, problem.map, title, fs)


def _frame_world(ax: Axes, wmap: WorldMap, title: str, fs: float) -> None:
    """Limits (the map, or its free-space boundary if any, with a 2 % border), equal
    aspect, labels [m], grid and title, in the map's own frame: everything is drawn in
    the grid frame, and on a map whose grid frame is shifted or turned in the map frame
    (a SLAM map's ``origin``) the drawing is placed there (:func:`_place_in_map_frame`),
    so the axes read map coordinates, as every answer gives them."""
    frame = wmap.frame
    if wmap.boundary_shape is not None:
        outline: Sequence[Point] = list(wmap.boundary_shape.exterior.coords)
    else:
        outline = [(0.0, 0.0), (wmap.width, 0.0), (wmap.width, wmap.height), (0.0, wmap.height)]
    if not frame.is_identity:
        _place_in_map_frame(ax, frame)
        outline = [frame.to_map(p) for p in outline]
    xs, ys = [p[0] for p in outline], [p[1] for p in outline]
    x0, y0, x1, y1 = min(xs), min(ys), max(xs), max(ys)
    dx, dy = 0.02 * (x1 - x0), 0.02 * (y1 - y0)
    ax.set_xlim(x0 - dx, x1 + dx)
    ax.set_ylim(y0 - dy, y1 + dy)
    ax.set_aspect("equal")
    unit = "[m]" if frame.is_identity else f"[m] (frame {frame.frame_id})"
    ax.set_xlabel(f"x {unit}", fontsize=fs)
    ax.set_ylabel(f"y {unit}", fontsize=fs)
    ax.tick_params(labelsize=fs * 0.9)
    ax.grid(alpha=0.2)
    ax.set_title(title, fontsize=fs * 1.1)


def _place_in_map_frame(ax: Axes, frame: Frame) -> None:
    """Move every line, patch and text already on ``ax`` in data coordinates (drawn in
    grid coordinates) to the map frame: their data transform becomes ``frame``'s
    grid-to-map rigid motion followed by the axes' own; one in axes or figure coordinates
    stays where it is. A rigid motion keeps circles round and lengths, so the
    robot discs and the cable are drawn true; the rays stay along the grid's +y axis,
    which is where the h-signature's rays are."""
    from matplotlib.text import Annotation
    from matplotlib.transforms import Affine2D

    data = ax.transData
    to_map = Affine2D().rotate(frame.yaw).translate(frame.x, frame.y) + data
    for artist in (*ax.lines, *ax.patches, *ax.texts):
        if isinstance(artist, Annotation):  # placed by its anchor's (and text's) coordinates
            if artist.xycoords == "data":
                artist.xycoords = to_map
            if artist.anncoords == "data":
                artist.anncoords = to_map
        elif artist.get_transform().contains_branch(data):  # drawn in data coordinates
            artist.set_transform(to_map)


def _legend_and_save(
    fig: Figure, ax: Axes, handles: list[Artist], fs: float, fmt: str, dpi: int
) -> bytes:
    """The legend below the axes, then the picture encoded as ``fmt`` (png or svg)."""
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=4,
        fontsize=fs * 0.85,
        frameon=False,
    )
    fig.subplots_adjust(left=0.09, right=0.98, top=0.94, bottom=0.2)
    buf = io.BytesIO()
    # metadata=None-valued keys: no creation date in the file, so a picture is a pure
    # function of its inputs (same bytes for the same plan)
    meta = {"Date": None} if fmt == "svg" else {}
    fig.savefig(buf, format=fmt, dpi=dpi, metadata=meta)
    return buf.getvalue()
