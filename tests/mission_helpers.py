"""Helpers shared by the mission tests (core, service, CLI): a bundled map's mission body,
the poses of a robot driving a path, the goals of the three-leg mission, and the
independent computation of the cable's class and taut length from the concatenated
tracks."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.homotopy.hsearch import shortest_path_in_class
from tcfpp_core.homotopy.signature import h_signature
from tcfpp_core.maps import load_map_dict
from tcfpp_core.problem import WorldMap

# dots-1: a 3 x 3 lattice of 1.2 m squares 3.75 m apart (obstacle k: row (k-1)//3 from the
# bottom, column (k-1)%3); the base (0.75, 5.25) at the left, the robot at (1.5, 7.5).
# The three goals lie in the lattice's gaps, so each leg passes above one square of the
# middle row and the cable winds along it: [1, 4], then [1, 4, 2, 5], then
# [1, 4, 2, 5, 3, 6].
THREE_GOALS = ((5.625, 9.375), (9.375, 5.625), (13.0, 9.375))

# A loop round square 6 from the third goal, clockwise (down its right, along its
# bottom, up its left, back along its top): it winds the cable once more round square 6.
LOOP_ROUND_6 = ((13.0, 9.375), (13.0, 5.625), (9.375, 5.625), (9.375, 9.375), (13.0, 9.375))

FAR_GOAL = (1.5, 13.5)  # top left, back past all the wound squares


def mission_body(name: str = "dots-1", **extra: Any) -> dict[str, Any]:
    """``POST /v1/missions`` body from a bundled problem (its map, robot, cable, start)."""
    d = load_map_dict(name)
    body = {k: d[k] for k in ("map", "robot", "cable", "start")}
    return {**body, **extra}


def poses_along(path: Sequence[Sequence[float]], spacing: float = 0.1) -> list[list[float]]:
    """The poses of a robot driving ``path``: a point every ``spacing`` m, heading along
    the path (the last pose keeps the last segment's heading)."""
    pts = resample_polyline([(float(p[0]), float(p[1])) for p in path], spacing)
    out = []
    for i in range(len(pts)):
        a, b = (pts[i], pts[i + 1]) if i + 1 < len(pts) else (pts[i - 1], pts[i])
        out.append([float(pts[i][0]), float(pts[i][1]), math.atan2(b[1] - a[1], b[0] - a[0])])
    return out


def class_and_taut(
    wmap: WorldMap,
    base: tuple[float, float],
    initial_cable: Sequence[Sequence[float]],
    tracks: Sequence[Sequence[Sequence[float]]],
) -> tuple[tuple[int, ...], float]:
    """The cable's class and taut length computed from scratch: the h-signature of the
    initial cable followed by every track as one polyline, and the shortest base→end path
    of that class on the raw obstacles."""
    line = [(float(p[0]), float(p[1])) for p in initial_cable]
    for t in tracks:
        line += [(float(p[0]), float(p[1])) for p in t]
    h = h_signature(line, wmap.anchors)
    taut = shortest_path_in_class(wmap, 0.0, base, line[-1], h)
    return h, path_length(taut)
