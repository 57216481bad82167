"""Mission use cases: create, plan a leg, report progress, read (JSON or a picture).

The semantics are the core's (:mod:`tcfpp_core.mission.mission`: when a planned leg is
taken as driven, what a report does); this module adds the tenant, the storage, the
planning limits and the training jobs:

* the CPU work of a change (the first state, a leg's Algorithm 2 and guide, a report's
  cable simulation) runs through the caller's ``compute`` (:data:`Compute`): the API
  passes its planning lanes, so a mission's planning runs in a worker process with the
  same kill timeout as a reference path, never in the process that answers requests.
  That work is a pure function of the stored JSON (:func:`_create_task`,
  :func:`_leg_task`, :func:`_report_task`), so it can run in another process;
* a new mission is held to the same planning limits as a reference path (vertices, cable
  nodes, grid cells: :func:`services.limits.check_problem`), and every leg's search to
  the same memory budget and deadline (``limits.max_search_bytes``, ``limits.deadline_s``;
  :class:`~tcfpp_core.exceptions.TooComplex` past them);
* every change is read–compute–write under the record's version
  (:class:`~services.mission_store.MissionStore`): a write that lost the race is computed
  again from the newer record, up to :data:`MAX_ATTEMPTS` times, then ``Conflict``;
* ``POST .../legs`` with ``train`` submits a training job for the leg's problem through
  :func:`services.jobs.submit_job` once the leg is stored, and records the job (or why it
  could not be submitted) on the leg;
* the map of a new mission comes from :func:`resolve_mission_map`, the one place a map
  source is resolved (inline, or a stored map by ``map_id``).
"""

from __future__ import annotations

import asyncio
import dataclasses
import random
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any

from services import limits
from services.compute import Compute
from services.context import ServiceContext
from services.dispatch import Dispatcher
from services.errors import Conflict, ServiceError
from services.jobs import submit_job, validate_training
from services.limits import PlanningLimits
from services.mission_store import MissionRecord
from services.planning import CPU_SLOT, reference_path_result
from tcfpp_core.exceptions import InvalidOption, InvalidProblem, LimitExceeded, TcfppError
from tcfpp_core.mission import (
    Mission,
    mission_from_dict,
    new_mission,
    report_progress,
    request_leg,
    state_problem,
)
from tcfpp_core.problem import problem_to_dict

__all__ = [
    "MAX_ATTEMPTS",
    "Compute",
    "create_mission",
    "get_mission",
    "mission_picture",
    "mission_view",
    "plan_leg",
    "report",
    "resolve_mission_map",
]

MAX_ATTEMPTS = 8
"""Writes of one request that may lose the compare-and-set before it gives up."""


def resolve_mission_map(ctx: ServiceContext, tenant: str, body: dict[str, Any]) -> dict[str, Any]:
    """The mission body with its map inline: the one place a map source is resolved.

    Raises:
        NotFound: ``map_id`` names no map of this tenant (field ``map_id``).
        InvalidProblem: neither ``map`` nor ``map_id``, or both.
    """
    from services.maps import resolve_map_id

    out = resolve_map_id(ctx, tenant=tenant, problem=dict(body))
    if out.get("map") is None:
        raise InvalidProblem("missing required field (or map_id)", "map")
    return out


def _iso(t: float) -> str:
    return datetime.fromtimestamp(t, UTC).isoformat()


def _parts(m: Mission) -> dict[str, Any]:
    """The mission's own part of its view, in the map frame (what :func:`mission_view`
    adds to the record's id, version, times and training jobs)."""
    fr = m.map.frame
    open_leg = m.open_leg
    return {
        "problem": dict(m.problem),
        "state": m.state.to_dict(fr),
        "open_leg": None if open_leg is None else open_leg.index,
        "legs": [leg.to_dict(fr) for leg in m.legs],
        "history": m.history(),
        "states": [s.to_dict(fr) for s in m.states],
    }


def mission_view(rec: MissionRecord, parts: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON form of a mission record (the API's ``Mission``; the API adds ``links``).

    Args:
        rec: the record.
        parts: its mission's :func:`_parts`, when already computed (else from ``rec``).
    """
    p = parts if parts is not None else _parts(mission_from_dict(rec.doc))
    legs = [{**leg, "training_job": rec.jobs.get(leg["index"])} for leg in p["legs"]]
    return {
        "id": rec.id,
        "version": rec.version,
        "created_at": _iso(rec.created_at),
        "updated_at": _iso(rec.updated_at),
        "problem": p["problem"],
        "planner": rec.doc.get("planner"),
        "state": p["state"],
        "open_leg": p["open_leg"],
        "legs": legs,
        "history": p["history"],
        "states": p["states"],
    }


# -- the CPU work, a pure function of JSON (run in a planning lane's process) ---------------


def _budgeted(m: Mission, lim: PlanningLimits) -> Mission:
    """``m`` with the service's search budget (memory and deadline) on its planner."""
    planner = dataclasses.replace(
        m.planner, max_search_bytes=lim.max_search_bytes, deadline_s=lim.deadline_s
    )
    return dataclasses.replace(m, planner=planner)


def _create_task(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A new mission: its stored JSON and its view's parts."""
    m = new_mission(data)
    return m.to_dict(), _parts(m)


def _leg_task(
    doc: dict[str, Any],
    lim: PlanningLimits,
    goal: Any,
    h: Any,
    want_job: bool,
) -> tuple[dict[str, Any] | None, tuple[dict[str, Any], int | None, Any]]:
    """:func:`~tcfpp_core.mission.request_leg` on the stored mission, its searches held to
    the service's budget. Returns the new stored JSON (``None``: unchanged), and the
    plan's JSON, the new leg's index (``None``: refused) and, if ``want_job``, the leg's
    problem JSON with its reference path (for its training job; planned here too)."""
    before = mission_from_dict(doc)
    budgeted = _budgeted(before, lim)
    after, plan, leg = request_leg(budgeted, goal, h_signature=h)
    job = None
    if leg is not None and want_job:
        assert leg.goal is not None
        state = after.states[leg.start_state]
        problem = state_problem(
            state, leg.goal, after.map, after.robot, link_length=after.link_length
        )
        job = (problem_to_dict(problem), reference_path_result(problem, limits=lim))
    answer = (plan.to_dict(), None if leg is None else leg.index, job)
    if after is budgeted:  # refused, and no open leg was closed: nothing to write
        return None, answer
    # the budget is the service's, not the mission's: it is not stored
    return dataclasses.replace(after, planner=before.planner).to_dict(), answer


def _report_task(
    doc: dict[str, Any], lim: PlanningLimits, body: dict[str, Any]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """:func:`~tcfpp_core.mission.report_progress` on the stored mission: the new stored
    JSON and its view's parts."""
    before = mission_from_dict(doc)
    after = report_progress(
        _budgeted(before, lim),
        body.get("poses"),
        measured_cable=body.get("measured_cable"),
        done=bool(body.get("done", True)),
        planned=bool(body.get("planned", False)),
    )
    after = dataclasses.replace(after, planner=before.planner)
    return after.to_dict(), _parts(after)


def _light(problem: dict[str, Any], planner: Any, lim: PlanningLimits) -> bool:
    """Whether a mission of this size (the map, and the cable of ``problem``: the creation
    body, or the current state's) and planner plans in the light lane."""
    method = planner.get("method") if isinstance(planner, dict) else None
    return limits.is_light(problem, lim, method=method or "default")


def _doc_light(doc: dict[str, Any], lim: PlanningLimits) -> bool:
    """:func:`_light` of a stored mission: its map and its current cable."""
    states = doc.get("states") or [{}]
    size = {
        "map": (doc.get("problem") or {}).get("map"),
        "cable": {"nodes": (states[-1].get("cable") or {}).get("nodes")},
    }
    return _light(size, doc.get("planner"), lim)


# -- the use cases ---------------------------------------------------------------------------


async def create_mission(
    ctx: ServiceContext,
    *,
    tenant: str,
    body: dict[str, Any],
    planning_limits: PlanningLimits,
    compute: Compute,
) -> dict[str, Any]:
    """``POST /v1/missions``: validate, compute the first state, store.

    Raises:
        InvalidProblem, InvalidOption: naming the field.
        LimitExceeded: the map or cable is past ``planning_limits`` (naming the field).
    """
    data = await asyncio.to_thread(resolve_mission_map, ctx, tenant, body)
    obstacles = (data.get("map") or {}).get("obstacles") or []
    if isinstance(obstacles, list) and len(obstacles) > ctx.settings.max_obstacles:
        raise InvalidProblem(
            f"at most {ctx.settings.max_obstacles} obstacles are accepted", "map.obstacles"
        )
    limits.check_problem(data, planning_limits)
    light = _light(data, data.get("planner"), planning_limits)
    doc, parts = await compute(light, _create_task, data)
    rec = await asyncio.to_thread(ctx.missions.create, tenant=tenant, doc=doc)
    return mission_view(rec, parts)


def get_mission(ctx: ServiceContext, *, tenant: str, mission_id: str) -> dict[str, Any]:
    """``GET /v1/missions/{id}``; ``NotFound`` for an unknown id or another tenant's."""
    return mission_view(ctx.missions.get(mission_id, tenant))


async def mission_picture(
    ctx: ServiceContext, *, tenant: str, mission_id: str, fmt: str, compute: Compute
) -> bytes:
    """``GET /v1/missions/{id}?format=png|svg``: the picture of the whole mission, drawn
    through ``compute`` (the heavy lane) from the stored JSON."""
    rec = await asyncio.to_thread(ctx.missions.get, mission_id, tenant)
    return bytes(await compute(False, _picture_task, rec.doc, fmt))


def _picture_task(doc: dict[str, Any], fmt: str) -> bytes:
    """:func:`mission_picture`'s drawing, of the stored mission."""
    from tcfpp_core.viz.mission import render_mission_png

    mission = mission_from_dict(doc)
    with CPU_SLOT:
        return render_mission_png(mission, fmt=fmt)


async def _update(
    ctx: ServiceContext,
    tenant: str,
    mission_id: str,
    planning_limits: PlanningLimits,
    compute: Compute,
    task: Callable[..., tuple[dict[str, Any] | None, Any]],
    *args: Any,
) -> tuple[MissionRecord, Any]:
    """Run ``task(doc, planning_limits, *args)`` on the stored mission under compare-and-set (see
    the module doc); the record after the write (or as read, when nothing changed) and
    the task's result."""
    for attempt in range(MAX_ATTEMPTS):
        rec = await asyncio.to_thread(ctx.missions.get, mission_id, tenant)
        light = _doc_light(rec.doc, planning_limits)
        doc, result = await compute(light, task, rec.doc, planning_limits, *args)
        if doc is None:
            return rec, result
        version = await asyncio.to_thread(
            ctx.missions.replace, mission_id, tenant, expected_version=rec.version, doc=doc
        )
        if version is not None:
            return await asyncio.to_thread(ctx.missions.get, mission_id, tenant), result
        # Another write won; start again from it, after a short random pause so that
        # several losers do not collide again in step.
        await asyncio.sleep(random.uniform(0.0, 0.02 * (attempt + 1)))
    raise Conflict(
        f"the mission changed {MAX_ATTEMPTS} times while this request was computed; retry",
        "id",
    )


async def plan_leg(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    *,
    tenant: str,
    mission_id: str,
    body: dict[str, Any],
    max_active: int,
    planning_limits: PlanningLimits,
    compute: Compute,
) -> tuple[dict[str, Any], bool]:
    """``POST /v1/missions/{id}/legs``: close the open leg, plan the goal, store the leg.

    Returns:
        ``(answer, created)``: the plan (feasibility, reference path, guide, the cable's
        class after the leg, required and remaining length, the advice when refused) with
        the leg's index and training job; ``created`` is false for a refused leg.

    Raises:
        InvalidProblem, InvalidOption, NoPath: naming the field (``goal``, ``h_signature``,
        ``train.<field>``).
        TooComplex: the leg's search passed the memory budget or the deadline.
    """
    train = body.get("train")
    h = body.get("h_signature")
    if train is not None:
        if h is not None:
            raise InvalidOption(
                "training follows Algorithm 2's class; a leg with a requested h_signature "
                "cannot be trained",
                "train",
            )
        try:
            validate_training(ctx, dict(train))
        except TcfppError as exc:
            field = (exc.field or "training").replace("training", "train", 1)
            raise type(exc)(exc.message, field) from None
    rec, (plan, index, job) = await _update(
        ctx,
        tenant,
        mission_id,
        planning_limits,
        compute,
        _leg_task,
        body.get("goal"),
        h,
        train is not None,
    )
    answer: dict[str, Any] = {
        "mission_id": rec.id,
        "version": rec.version,
        "leg": index,
        **plan,
        "training_job": None,
    }
    if index is not None and train is not None:
        answer["training_job"] = await asyncio.to_thread(
            _submit_training,
            ctx,
            dispatcher,
            tenant,
            rec.id,
            index,
            job,
            dict(train),
            max_active,
        )
    return answer, index is not None


def _submit_training(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    tenant: str,
    mission_id: str,
    index: int,
    job: tuple[dict[str, Any], Any],
    train: dict[str, Any],
    max_active: int,
) -> dict[str, Any]:
    """Submit the leg's training job (idempotent per leg) and record it, or why it could not
    be submitted, on the leg. ``job``: the leg's problem JSON and its reference path, both
    computed in the planning lane."""
    problem, reference = job
    try:
        view, _ = submit_job(
            ctx,
            dispatcher,
            tenant=tenant,
            body={"problem": problem, "training": train},
            idempotency_key=f"mission:{mission_id}:leg:{index}",
            max_active=max_active,
            reference=reference,
        )
        entry: dict[str, Any] = {"id": view["id"]}
    except (ServiceError, TcfppError) as exc:
        view = None
        entry = {"error": {"type": type(exc).__name__, "message": str(exc)}}
    ctx.missions.set_job(mission_id, tenant, index, entry)
    return {**entry, "job": view}


async def report(
    ctx: ServiceContext,
    *,
    tenant: str,
    mission_id: str,
    body: dict[str, Any],
    planning_limits: PlanningLimits,
    compute: Compute,
) -> dict[str, Any]:
    """``POST /v1/missions/{id}/progress``: the driven poses (and a measured cable) advance
    the mission; returns the mission.

    Raises:
        InvalidPath, InvalidOption: naming the field (``poses[i]``, ``measured_cable[i]``).
    """
    cable = body.get("measured_cable")
    if isinstance(cable, list) and len(cable) > planning_limits.max_cable_nodes:
        raise LimitExceeded(
            f"the measured cable has {len(cable)} points; at most "
            f"{planning_limits.max_cable_nodes} are accepted (limit max_cable_nodes)",
            "measured_cable",
            limit="max_cable_nodes",
        )
    rec, parts = await _update(
        ctx, tenant, mission_id, planning_limits, compute, _report_task, body
    )
    return mission_view(rec, parts)
