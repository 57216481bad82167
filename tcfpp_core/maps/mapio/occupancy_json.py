"""nav_msgs/OccupancyGrid as JSON (the message's fields, as ``ros2 topic echo --json``).

``{"header": {"frame_id": "map"}, "info": {"resolution": 0.05, "width": W, "height": H,
"origin": {"position": {"x", "y", "z"}, "orientation": {"x", "y", "z", "w"}}},
"data": [...]}``: ``data`` is row-major from the origin (the first ``W`` values are the
bottom row), -1 unknown, 0–100 occupancy. The yaw is taken from the orientation
quaternion (a rotation about z).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.maps.mapio.grid import MAX_CELLS, OccupancyGrid
from tcfpp_core.problem import Frame

__all__ = ["read_occupancy_grid"]


def _obj(v: object, where: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise InvalidProblem("must be an object", where)
    return v


def _num(obj: Mapping[str, Any], key: str, where: str, default: float | None = None) -> float:
    if key not in obj:
        if default is None:
            raise InvalidProblem("missing required field", f"{where}.{key}")
        return default
    v = obj[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InvalidProblem("must be a finite number", f"{where}.{key}")
    return float(v)


def _count(obj: Mapping[str, Any], key: str) -> int:
    v = obj.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
        raise InvalidProblem("must be a positive integer", f"info.{key}")
    return v


def read_occupancy_grid(doc: object) -> OccupancyGrid:
    """The grid of a decoded OccupancyGrid JSON object.

    Raises:
        InvalidProblem: naming the field (``info.resolution``, ``data``, ...).
    """
    msg = _obj(doc, "grid")
    info = _obj(msg.get("info"), "info")
    res = _num(info, "resolution", "info")
    if res <= 0:
        raise InvalidProblem("must be positive", "info.resolution")
    w, h = _count(info, "width"), _count(info, "height")
    if w * h > MAX_CELLS:
        raise InvalidProblem(f"grid too large: {w * h} cells, the limit is {MAX_CELLS}", "info")
    origin = _obj(info.get("origin", {}), "info.origin")
    pos = _obj(origin.get("position", {}), "info.origin.position")
    ori = _obj(origin.get("orientation", {}), "info.origin.orientation")
    x = _num(pos, "x", "info.origin.position", 0.0)
    y = _num(pos, "y", "info.origin.position", 0.0)
    qx, qy, qz, qw = (
        _num(ori, k, "info.origin.orientation", 1.0 if k == "w" else 0.0) for k in "xyzw"
    )
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    header = msg.get("header", {})
    fid = header.get("frame_id", "map") if isinstance(header, Mapping) else "map"
    if not isinstance(fid, str) or not fid:
        fid = "map"
    data = msg.get("data")
    if isinstance(data, str | bytes) or not isinstance(data, Sequence):
        raise InvalidProblem("must be a list of integers", "data")
    if len(data) != w * h:
        raise InvalidProblem(
            f"has {len(data)} values, info.width x info.height = {w} x {h} = {w * h}", "data"
        )
    try:
        arr = np.asarray(data, dtype=np.int64)
    except (TypeError, ValueError, OverflowError):
        raise InvalidProblem("must be a list of integers", "data") from None
    if arr.ndim != 1:
        raise InvalidProblem("must be a flat list of integers", "data")
    bad = np.flatnonzero((arr < -1) | (arr > 100))
    if bad.size:
        raise InvalidProblem("must be -1 (unknown) or 0..100", f"data[{int(bad[0])}]")
    return OccupancyGrid(arr.astype(np.int8).reshape(h, w), res, Frame(fid, x, y, yaw))
