"""Pictures of the resources that carry paths: a map, a reference path, an evaluation, a
training job and a policy's rollout, as PNG or SVG (:data:`~tcfpp_core.viz.IMAGE_FORMATS`).

Each use case computes (or reads) the same answer its JSON form gives, through the same
service function, then reads the paths out of that answer with the one path-document
reader of the CLI (:func:`~tcfpp_core.sim.paths.path_from_document`), and draws them with
:func:`~tcfpp_core.viz.render_image`. So a picture shows exactly what the JSON says, and
``tcfpp render --path answer.json`` draws the same.

Drawing is CPU work (and a rollout's replay far more), so none of it runs in the process
that answers requests. A picture of a computed answer is one pure function of the
request (``reference_path_picture``, ``evaluation_picture``, ``map_picture``) that the
API runs in its heavy planning lane. A picture of a stored resource (a stored map, a
training job, a policy's rollout) is a use case that reads the store in a thread, then
draws through the caller's ``compute`` (:data:`~services.compute.Compute`, the heavy
lane) with a pure function of what it read (``*_task``). Where a drawing still runs in a
process that serves requests (the command line), it holds
:data:`~services.planning.CPU_SLOT` as the searches do.
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping, Sequence
from typing import Any

from services import planning, policies
from services.compute import Compute
from services.context import ServiceContext
from services.limits import PlanningLimits
from services.planning import CPU_SLOT, parse_problem
from tcfpp_core._types import Polyline
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.problem import Problem
from tcfpp_core.sim.paths import path_from_document
from tcfpp_core.viz import (
    IMAGE_FORMATS,
    RenderOptions,
    TraceView,
    render_image,
    render_map_image,
    trace_from_dict,
)

__all__ = [
    "IMAGE_FORMATS",
    "evaluation_picture",
    "job_picture",
    "job_picture_task",
    "map_picture",
    "reference_path_picture",
    "rollout_picture",
    "rollout_picture_task",
    "stored_map_picture",
    "stored_map_picture_task",
]


def _check(fmt: str) -> None:
    if fmt not in IMAGE_FORMATS:
        raise InvalidOption(f"must be one of {sorted(IMAGE_FORMATS)}, got {fmt!r}", "format")


def _draw(
    problem: Problem,
    paths: Sequence[tuple[str, Polyline]],
    fmt: str,
    *,
    trace: TraceView | None = None,
    title: str | None = None,
) -> bytes:
    with CPU_SLOT:
        return render_image(
            problem, paths=paths, trace=trace, options=RenderOptions(title=title), fmt=fmt
        )


def _paths(problem: Problem, *docs: tuple[str, Mapping[str, Any]]) -> list[tuple[str, Polyline]]:
    """The drawable paths of ``docs`` (``(label, document)``; a label "" keeps the
    document's own); documents without a path are left out."""
    out = []
    for label, doc in docs:
        if not any(doc.get(k) for k in ("path", "planned_path", "reference_path")):
            continue
        own, pts = path_from_document(doc, problem.map)
        out.append((label or own, pts))
    return out


def map_picture(name: str, fmt: str) -> bytes:
    """``GET /v1/maps/{name}`` as a picture: the problem, its cable, start and goal."""
    _check(fmt)
    data = planning.get_map(name)
    return _draw(parse_problem(data, max_obstacles=10**6), [], fmt)


async def stored_map_picture(
    ctx: ServiceContext, *, tenant: str, map_id: str, fmt: str, compute: Compute
) -> bytes:
    """``GET /v1/maps/{map_id}`` of an imported map as a picture: its walls, obstacles,
    ids and rays (it has no robot, cable or goal); ``NotFound`` (field ``map_id``)."""
    _check(fmt)
    rec = await asyncio.to_thread(ctx.maps.get, map_id, tenant)
    return bytes(
        await compute(False, stored_map_picture_task, rec.doc["map"], rec.name or rec.id, fmt)
    )


def stored_map_picture_task(map_doc: dict[str, Any], name: str, fmt: str) -> bytes:
    """:func:`stored_map_picture`'s drawing, of the stored map's JSON."""
    from tcfpp_core.problem import map_from_dict

    wmap = map_from_dict(map_doc, max_obstacles=10**6)
    title = f"{name} ({len(wmap.obstacles)} obstacles)"
    with CPU_SLOT:
        return render_map_image(wmap, title=title, options=RenderOptions(), fmt=fmt)


def reference_path_picture(
    data: dict[str, Any],
    fmt: str,
    *,
    max_obstacles: int,
    method: str = "default",
    k: int = 120,
    limits: PlanningLimits | None = None,
) -> bytes:
    """``POST /v1/reference-paths`` as a picture: the reference path in red; when none is
    feasible, the problem alone, titled with the advice."""
    _check(fmt)
    problem = parse_problem(data, max_obstacles=max_obstacles)
    answer = planning.reference_path(
        data, max_obstacles=max_obstacles, method=method, k=k, limits=limits
    )
    title = None
    if not answer["feasible"]:
        title = "infeasible: " + str(answer.get("message") or "no class fits the cable")
        if len(title) > 90:
            title = title[:87] + "..."
    return _draw(problem, _paths(problem, ("", answer)), fmt, title=title)


def evaluation_picture(
    data: dict[str, Any],
    path: list[list[float]],
    fmt: str,
    *,
    max_obstacles: int,
    max_path_points: int,
) -> bytes:
    """``POST /v1/evaluations`` as a picture: the given path, the tracked path with its
    contacts, and robot + cable snapshots."""
    _check(fmt)
    answer = planning.evaluate(
        data,
        path,
        max_obstacles=max_obstacles,
        max_path_points=max_path_points,
        record_trace=True,
    )
    problem = parse_problem(data, max_obstacles=max_obstacles, where="problem")
    fr = problem.map.frame  # the answer's trace is in the map frame, as the problem
    trace = trace_from_dict(answer["trace"], frame=fr) if answer.get("trace") else None
    return _draw(problem, _paths(problem, ("path", {"path": path})), fmt, trace=trace)


async def job_picture(
    ctx: ServiceContext, *, tenant: str, job_id: str, fmt: str, compute: Compute
) -> bytes:
    """``GET /v1/training-jobs/{id}`` as a picture: the reference path, and once the job
    succeeded its planned path and guide."""
    from services.jobs import get_job

    _check(fmt)
    job = await asyncio.to_thread(get_job, ctx, tenant=tenant, job_id=job_id)
    return bytes(await compute(False, job_picture_task, job, fmt))


def job_picture_task(job: dict[str, Any], fmt: str) -> bytes:
    """:func:`job_picture`'s drawing, of the job's view (``GET`` of one job)."""
    problem = parse_problem(job["problem"], max_obstacles=10**6)
    result = job.get("result") or {}
    docs: list[tuple[str, Mapping[str, Any]]] = [("", result)] if result else []
    if result.get("guide_path"):
        docs.append(("guide", {"path": result["guide_path"]}))
    docs.append(("", job.get("reference_path") or {}))
    title = f"training job {job['status']}" + (
        f": {result.get('outcome')}" if result.get("outcome") else ""
    )
    return _draw(problem, _paths(problem, *docs), fmt, title=title)


async def rollout_picture(
    ctx: ServiceContext,
    *,
    tenant: str,
    policy_id: str,
    problem_data: dict[str, Any] | None,
    fmt: str,
    compute: Compute,
) -> bytes:
    """``POST /v1/policies/{id}/rollout`` as a picture: the planned path and the guide on
    the replayed problem (the policy's own when none is given)."""
    _check(fmt)
    info, data = await asyncio.to_thread(ctx.policies.data, policy_id, tenant)
    drawn = problem_data if problem_data is not None else info.metadata["problem"]
    return bytes(
        await compute(
            False,
            rollout_picture_task,
            info.id,
            data,
            problem_data,
            drawn,
            ctx.settings.max_obstacles,
            fmt,
        )
    )


def rollout_picture_task(
    policy_id: str,
    data: bytes,
    problem_data: dict[str, Any] | None,
    drawn: dict[str, Any],
    max_obstacles: int,
    fmt: str,
) -> bytes:
    """:func:`rollout_picture`'s replay (:func:`~services.policies.replay`, as the JSON
    answer's) and drawing, on ``drawn`` (the given problem, or the policy's own)."""
    answer = policies.replay(policy_id, data, problem_data, max_obstacles)
    problem = parse_problem(drawn, max_obstacles=10**6, where="problem")
    docs = [("", answer), ("guide", {"path": answer.get("guide_path")})]
    return _draw(problem, _paths(problem, *docs), fmt, title=f"rollout: {answer['outcome']}")
