"""Path helpers: validation of input paths; their length (L_path, §6.2) and dense
resampling, from :mod:`tcfpp_core.geometry.polyline`."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidPath
from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.problem import WorldMap

__all__ = ["path_length", "resample_polyline", "validate_path"]


def validate_path(path: object, wmap: WorldMap, field: str = "path") -> Polyline:
    """Check a path given as input and return it as a tuple of float pairs.

    Raises:
        InvalidPath: fewer than two points (``field``), a point that is not a pair of
            finite numbers or lies outside the map (``field[i]``).
    """
    if isinstance(path, str | bytes) or not isinstance(path, Sequence | np.ndarray):
        raise InvalidPath("must be a list of [x, y] points", field)
    if len(path) < 2:
        raise InvalidPath(f"must have at least two points, got {len(path)}", field)
    out: list[Point] = []
    for i, p in enumerate(path):
        where = f"{field}[{i}]"
        if isinstance(p, str | bytes) or not isinstance(p, Sequence | np.ndarray) or len(p) != 2:
            raise InvalidPath("must be a pair [x, y] of numbers", where)
        xy: list[float] = []
        for c in p:
            if isinstance(c, bool) or not isinstance(c, int | float | np.floating | np.integer):
                raise InvalidPath("must be a pair [x, y] of numbers", where)
            v = float(c)
            if not math.isfinite(v):
                raise InvalidPath("coordinates must be finite numbers", where)
            xy.append(v)
        x, y = xy
        if not (0.0 <= x <= wmap.width and 0.0 <= y <= wmap.height):
            raise InvalidPath(
                f"point ({x:g}, {y:g}) lies outside the map [0, {wmap.width:g}] x "
                f"[0, {wmap.height:g}]",
                where,
            )
        out.append((x, y))
    return tuple(out)
