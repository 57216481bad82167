"""Path helpers: validation of input paths, the one path file format, their length
(L_path, §6.2) and dense resampling, from :mod:`tcfpp_core.geometry.polyline`.

The path file format is whatever document carries a path, as the service returns it or
takes it: ``{"path": [[x, y], ...]}`` (the body of an evaluation, a plain path file) or
``{"path": {"frame_id": ..., "poses": [{"x", "y", "yaw"}, ...]}}`` (nav_msgs/Path style),
the answer of a reference path (``path``, else ``reference_path``), the result of a
training job or of a policy's rollout (``planned_path``), or a whole training job (its
``result``). Points are in the map's frame, as every answer gives them. The CLI's
``simulate`` and ``render`` read it with :func:`path_from_document`, so anything the API
returns can be fed back to them as it is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidPath
from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.problem import WorldMap

__all__ = [
    "PATH_KEYS",
    "path_from_document",
    "path_length",
    "resample_polyline",
    "validate_path",
]

PATH_KEYS = ("path", "planned_path", "reference_path")
"""The keys a path document may carry its path under, in order of preference (a job's
result carries both ``planned_path`` and ``reference_path``: the plan is meant)."""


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
            mx, my = wmap.frame.to_map((x, y))  # where the caller gave it
            box = f"[0, {wmap.width:g}] x [0, {wmap.height:g}]"
            if not wmap.frame.is_identity:
                box += " of the grid frame (map.frame)"
            raise InvalidPath(f"point ({mx:g}, {my:g}) lies outside the map {box}", where)
        out.append((x, y))
    return tuple(out)


def path_from_document(
    data: object, wmap: WorldMap, where: str = "path", name: str = "path"
) -> tuple[str, Polyline]:
    """The label and the path of a path document (module docstring), validated.

    The label is the document's ``label``; else the reference path's method
    (``"reference path (default)"``), the plan's source (``"planned path (final)"``), the
    document's ``method``, else ``name``.

    Raises:
        InvalidPath: naming the field (``where`` for the document itself, else the key:
            ``reference_path``, ``result.planned_path[3]``): not an object, no path key, a
            null path (an infeasible reference path, an unfinished job), or a bad point.
    """
    if not isinstance(data, Mapping):
        raise InvalidPath('must be a JSON object {"path": [[x, y], ...]}', where)
    doc: Mapping[str, object] = data
    prefix = ""
    if not any(k in doc for k in PATH_KEYS) and isinstance(doc.get("result"), Mapping):
        doc, prefix = doc["result"], "result."  # type: ignore[assignment]
    key = next((k for k in PATH_KEYS if k in doc), None)
    if key is None:
        if "result" in data and data["result"] is None:
            raise InvalidPath("the job has no result (it has not succeeded)", "result")
        raise InvalidPath(f"missing required field (one of {list(PATH_KEYS)})", where)
    field = prefix + key
    if doc[key] is None:
        raise InvalidPath("is null (no feasible path to draw)", field)
    label = doc.get("label")
    if not isinstance(label, str) or not label:
        # named by what the document is, not by the key read: a reference-path answer
        # carries its path under both reference_path and path (its poses)
        method, source = doc.get("method"), doc.get("plan_source")
        if key == "planned_path":
            label = f"planned path ({source})" if isinstance(source, str) else "planned path"
        elif "reference_path" in doc:
            label = f"reference path ({method})" if isinstance(method, str) else "reference path"
        else:
            label = method if isinstance(method, str) and method else name
    value = doc[key]
    if isinstance(value, Mapping):
        value = _pose_points(value, field)
    path = validate_path(_to_grid(value, wmap), wmap, field)
    return label, path


def _pose_points(value: Mapping[str, object], field: str) -> list[object]:
    """The ``[x, y]`` points of a nav_msgs/Path-style ``{"frame_id", "poses": [{x, y,
    yaw}]}`` (how answers carry ``path`` and ``guide``)."""
    poses = value.get("poses")
    if isinstance(poses, str | bytes) or not isinstance(poses, Sequence):
        raise InvalidPath("must be a list of [x, y] points or {frame_id, poses}", field)
    out: list[object] = []
    for i, pose in enumerate(poses):
        if not isinstance(pose, Mapping) or "x" not in pose or "y" not in pose:
            raise InvalidPath("must be a pose {x, y, yaw}", f"{field}.poses[{i}]")
        out.append([pose["x"], pose["y"]])
    return out


def _to_grid(value: object, wmap: WorldMap) -> object:
    """Points given in the map frame (as every answer gives them), in the grid frame; left
    as they are when the frames coincide or the value is not a list of pairs."""
    if wmap.frame.is_identity or not isinstance(value, Sequence) or isinstance(value, str):
        return value
    out: list[object] = []
    for p in value:
        ok = isinstance(p, Sequence) and not isinstance(p, str) and len(p) == 2
        if ok and all(isinstance(c, int | float) and not isinstance(c, bool) for c in p):
            out.append(list(wmap.frame.to_grid((float(p[0]), float(p[1])))))
        else:
            out.append(p)
    return out
