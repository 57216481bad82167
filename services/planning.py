"""Synchronous use cases: the reference path, a path's evaluation, the bundled maps.

Each takes decoded JSON (already shape-checked at the edge), builds the core's frozen
objects once through :func:`~tcfpp_core.problem.problem_from_dict` (which raises
``InvalidProblem`` naming the field), calls the core and returns the result's JSON form.
"""

from __future__ import annotations

import threading
from typing import Any

from tcfpp_core.exceptions import InvalidOption, InvalidPath, TcfppError
from tcfpp_core.problem import Problem, parse_point, problem_from_dict

__all__ = [
    "CPU_SLOT",
    "evaluate",
    "get_map",
    "list_maps",
    "parse_problem",
    "reference_path",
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
        raise type(exc)(exc.message, _prefix(where, exc.field)) from None


def _prefix(where: str, field: str | None) -> str | None:
    if not where:
        return field
    return f"{where}.{field}" if field else where


def reference_path_result(problem: Problem, *, method: str = "default", k: int = 120) -> Any:
    """The core's ``ReferencePathResult`` for a validated problem (Algorithms 1 and 2)."""
    from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path

    if method not in ("default", "yen"):
        raise InvalidOption(f"must be 'default' or 'yen', got {method!r}", "method")
    params = HomotopyParams(method=method, k=k)
    with CPU_SLOT:
        return compute_reference_path(problem, params)


def reference_path(
    data: dict[str, Any], *, max_obstacles: int, method: str = "default", k: int = 120
) -> dict[str, Any]:
    """``POST /v1/reference-paths``: the reference-path response JSON (``docs/homotopy.md``)."""
    problem = parse_problem(data, max_obstacles=max_obstacles)
    out: dict[str, Any] = reference_path_result(problem, method=method, k=k).to_dict()
    return out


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
    result: dict[str, Any] = evaluation.to_dict()
    return result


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
