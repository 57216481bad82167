"""A picture of a whole mission: every leg's plan and driven track, and the cable's class
and length before and after.

The map, the obstacles with their ids and rays, and the frame are drawn as in
:func:`~tcfpp_core.viz.render.render_png`. On top: the initial cable (light grey, dashed),
each leg's guide (dotted) and driven track (solid) in the leg's colour with its goal
numbered, the current cable (dark grey) and the robot at its current pose; the title
gives the number of legs and the current class and taut length. matplotlib is imported
only inside :func:`render_mission_png`, on an Agg canvas (thread-safe, headless).
"""

from __future__ import annotations

import io
import math

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.mission.mission import Mission
from tcfpp_core.mission.state import state_problem
from tcfpp_core.viz.render import (
    _PATH_COLOURS,
    IMAGE_FORMATS,
    RenderOptions,
    _draw_map,
    _font_size,
    _frame_axes,
    _new_figure,
)

__all__ = ["render_mission_png"]


def render_mission_png(
    mission: Mission, options: RenderOptions | None = None, fmt: str = "png"
) -> bytes:
    """The mission drawn as a PNG image (``options.width`` x ``options.height`` pixels;
    default :class:`~tcfpp_core.viz.render.RenderOptions`), or as SVG (``fmt="svg"``).

    Raises:
        InvalidOption: an unknown ``fmt`` (field ``format``).
    """
    options = options or RenderOptions()
    if fmt not in IMAGE_FORMATS:
        raise InvalidOption(f"must be one of {sorted(IMAGE_FORMATS)}, got {fmt!r}", "format")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    first, now = mission.states[0], mission.state
    problem = state_problem(first, first.pose, mission.map, mission.robot)
    fig, ax = _new_figure(options)
    fs = _font_size(options)
    _draw_map(ax, problem, options.rays, fs)
    ax.plot(*zip(*first.nodes, strict=True), color="0.75", lw=1.4, ls="--", zorder=3)
    handles = [
        Line2D([], [], marker="o", ls="", color="tab:green", label="cable base"),
        Line2D([], [], color="0.75", lw=1.4, ls="--", label="initial cable"),
        Line2D([], [], color="0.3", lw=2.0, label="current cable"),
    ]
    for leg in mission.legs:
        colour = _PATH_COLOURS[leg.index % len(_PATH_COLOURS)]
        if leg.guide:
            ax.plot(*zip(*leg.guide, strict=True), ":", color=colour, lw=1.4, zorder=5)
        for report in leg.reports:
            xs, ys = [q[0] for q in report.track], [q[1] for q in report.track]
            if xs:
                ax.plot(xs, ys, "-", color=colour, lw=1.8, zorder=6)
        if leg.goal is not None:
            ax.plot(*leg.goal.xy, "o", color=colour, ms=6, mec="black", zorder=7)
            ax.annotate(
                str(leg.index + 1),
                leg.goal.xy,
                xytext=(4, 4),
                textcoords="offset points",
                fontsize=fs,
                color=colour,
                fontweight="bold",
                zorder=8,
            )
        label = f"leg {leg.index + 1}" + ("" if leg.goal is not None else " (reported move)")
        handles.append(Line2D([], [], color=colour, lw=1.8, label=label))
    ax.plot(*zip(*now.nodes, strict=True), color="0.3", lw=2.0, zorder=4)
    ax.plot(*first.base, "o", color="tab:green", ms=7, mec="darkgreen", zorder=7)
    r = mission.robot.radius
    p = now.pose
    ax.add_patch(Circle(p.xy, r, fill=False, ec="navy", lw=1.4, zorder=7))
    ax.plot([p.x, p.x + r * math.cos(p.theta)], [p.y, p.y + r * math.sin(p.theta)], color="navy")
    title = (
        f"mission: {len(mission.legs)} legs; cable {list(now.h_signature)}, taut "
        f"{now.taut_length:.2f} of {now.length:g} m"
    )
    _frame_axes(ax, problem, options.title or title, fs)
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=3,
        fontsize=fs * 0.85,
        frameon=False,
    )
    fig.subplots_adjust(left=0.09, right=0.98, top=0.94, bottom=0.2)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=options.dpi, metadata={"Date": None} if fmt == "svg" else {})
    return buf.getvalue()
