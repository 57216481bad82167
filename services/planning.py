"""Synchronous use cases: the reference path, a path's evaluation, the bundled maps.

Each takes decoded JSON (already shape-checked at the edge), builds the core's frozen
objects once through :func:`~tcfpp_core.problem.problem_from_dict` (which raises
``InvalidProblem`` naming the field), calls the core and returns the result's JSON form.
"""

from __future__ import annotations

import threading
from typing import Any

import orjson

from services.limits import PlanningLimits
from tcfpp_core.exceptions import InvalidOption, InvalidPath, TcfppError
from tcfpp_core.problem import Problem, parse_point, problem_from_dict

__all__ = [
    "CPU_SLOT",
    "dumps",
    "evaluate",
    "evaluate_json",
    "get_map",
    "list_maps",
    "parse_problem",
    "reference_path",
    "reference_path_json",
    "reference_path_result",
]


CPU_SLOT = threading.Lock()
"""One CPU-bound core call at a time per process.

FastAPI runs the synchronous routes in a pool of up to 40 threads. The searches are
pure-Python CPU work that hold the GIL most of the time, so letting 20 of them interleave
in one process only adds GIL hand-offs: measured with ``benchmarks/http_load.py``
(20 clients, 2 uvicorn processes, idle machine), the wrk closed loop gave 127 requests/s
without this lock and 149 with it. Parallelism comes from uvicorn processes, one per
core. (The core is thread-safe without it:
``tests/test_homotopy_concurrency.py``.)
"""


def parse_problem(data: dict[str, Any], *, max_obstacles: int, where: str = "") -> Problem:
    """Validate a problem; errors name the field (prefixed by ``where``, e.g. ``problem.``)."""
    try:
        return problem_from_dict(data, max_obstacles=max_obstacles)
    except TcfppError as exc:
        if not where:
            raise
        err = type(exc)(exc.message, _prefix(where, exc.field))
        err.__dict__.update({k: v for k, v in exc.__dict__.items() if k != "field"})
        raise err from None


def _prefix(where: str, field: str | None) -> str | None:
    if not where:
        return field
    return f"{where}.{field}" if field else where


def _default(obj: object) -> object:
    # numpy scalars and arrays, which the core's results may hold
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def dumps(value: object) -> bytes:
    """JSON bytes of a result (orjson: a few times faster than ``json`` on these)."""
    return orjson.dumps(value, default=_default, option=orjson.OPT_SERIALIZE_NUMPY)


def reference_path_result(
    problem: Problem,
    *,
    method: str = "default",
    k: int = 120,
    limits: PlanningLimits | None = None,
) -> Any:
    """The core's ``ReferencePathResult`` for a validated problem (Algorithms 1 and 2).

    ``limits`` gives the search its memory budget and deadline (none without).
    """
    from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path

    if method not in ("default", "yen"):
        raise InvalidOption(f"must be 'default' or 'yen', got {method!r}", "method")
    budget: dict[str, Any] = {}
    if limits is not None:
        budget = {"max_search_bytes": limits.max_search_bytes, "deadline_s": limits.deadline_s}
    params = HomotopyParams(method=method, k=k, **budget)
    with CPU_SLOT:
        return compute_reference_path(problem, params)


def reference_path(
    data: dict[str, Any],
    *,
    max_obstacles: int,
    method: str = "default",
    k: int = 120,
    limits: PlanningLimits | None = None,
) -> dict[str, Any]:
    """``POST /v1/reference-paths``: the reference-path response JSON (``docs/homotopy.md``)."""
    problem = parse_problem(data, max_obstacles=max_obstacles)
    result = reference_path_result(problem, method=method, k=k, limits=limits)
    out: dict[str, Any] = result.to_dict()
    return out


def reference_path_json(
    data: dict[str, Any], max_obstacles: int, method: str, k: int, limits: PlanningLimits
) -> bytes:
    """:func:`reference_path` as JSON bytes: what a planning worker process returns."""
    return dumps(
        reference_path(data, max_obstacles=max_obstacles, method=method, k=k, limits=limits)
    )


def evaluate(
    data: dict[str, Any],
    path: list[list[float]],
    *,
    max_obstacles: int,
    max_path_points: int,
    record_trace: bool = False,
) -> dict[str, Any]:
    """``POST /v1/evaluations``: track ``path`` with pure pursuit and return its metrics."""
    from tcfpp_core.sim.evaluate import evaluate_path

    problem = parse_problem(data, max_obstacles=max_obstacles, where="problem")
    if len(path) < 2:
        raise InvalidPath("a path needs at least two points", "path")
    if len(path) > max_path_points:
        raise InvalidPath(f"at most {max_path_points} points are accepted", "path")
    pts = []
    frame = problem.map.frame  # the path is in the map frame, the core's in the grid frame
    for i, p in enumerate(path):
        try:
            pts.append(frame.to_grid(parse_point(p, f"path[{i}]")))
        except Exception as exc:
            raise InvalidPath(getattr(exc, "message", str(exc)), f"path[{i}]") from None
    with CPU_SLOT:
        evaluation = evaluate_path(problem, pts, record_trace=record_trace)
    result: dict[str, Any] = evaluation.to_dict(problem.map.frame)
    return result


def evaluate_json(
    data: dict[str, Any],
    path: list[list[float]],
    max_obstacles: int,
    max_path_points: int,
    record_trace: bool,
) -> bytes:
    """:func:`evaluate` as JSON bytes: what a planning worker process returns."""
    return dumps(
        evaluate(
            data,
            path,
            max_obstacles=max_obstacles,
            max_path_points=max_path_points,
            record_trace=record_trace,
        )
    )


def list_maps() -> list[dict[str, Any]]:
    """``GET /v1/maps``: the bundled benchmark problems."""
    from tcfpp_core.maps import list_maps as core_list_maps

    return [
        {
            "name": m.name,
            "family": m.family,
            "scenario": m.scenario,
            "description": m.description,
        }
        for m in core_list_maps()
    ]


def get_map(name: str) -> dict[str, Any]:
    """``GET /v1/maps/{name}``: one bundled problem; ``InvalidOption(field="name")`` if unknown."""
    from tcfpp_core.maps import load_map_dict

    out: dict[str, Any] = load_map_dict(name)
    return out
