"""Mission use cases: create, plan a leg, report progress, read (JSON or a picture).

The semantics are the core's (:mod:`tcfpp_core.mission.mission`: when a planned leg is
taken as driven, what a report does); this module adds the tenant, the storage and the
training jobs:

* every change is read–compute–write under the record's version
  (:class:`~services.mission_store.MissionStore`): a write that lost the race is computed
  again from the newer record, up to :data:`MAX_ATTEMPTS` times, then ``Conflict``;
* ``POST .../legs`` with ``train`` submits a training job for the leg's problem through
  :func:`services.jobs.submit_job` once the leg is stored, and records the job (or why it
  could not be submitted) on the leg;
* the map of a new mission comes from :func:`resolve_mission_map`, the one place a map
  source is resolved (today: inline).
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from datetime import UTC, datetime
from typing import Any, TypeVar

from services.context import ServiceContext
from services.dispatch import Dispatcher
from services.errors import Conflict, ServiceError
from services.jobs import submit_job, validate_training
from services.mission_store import MissionRecord
from services.planning import CPU_SLOT
from tcfpp_core.exceptions import InvalidOption, InvalidProblem, TcfppError
from tcfpp_core.mission import (
    LegPlan,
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
    "create_mission",
    "get_mission",
    "mission_png",
    "mission_view",
    "plan_leg",
    "report",
    "resolve_mission_map",
]

MAX_ATTEMPTS = 8
"""Writes of one request that may lose the compare-and-set before it gives up."""

T = TypeVar("T")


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


def mission_view(rec: MissionRecord, mission: Mission | None = None) -> dict[str, Any]:
    """The JSON form of a mission record (the API's ``Mission``; the API adds ``links``)."""
    m = mission or mission_from_dict(rec.doc)
    legs = []
    for leg in m.legs:
        view = leg.to_dict(m.map.frame)
        view["training_job"] = rec.jobs.get(leg.index)
        legs.append(view)
    open_leg = m.open_leg
    return {
        "id": rec.id,
        "version": rec.version,
        "created_at": _iso(rec.created_at),
        "updated_at": _iso(rec.updated_at),
        "problem": dict(m.problem),
        "planner": rec.doc.get("planner"),
        "state": m.state.to_dict(m.map.frame),
        "open_leg": None if open_leg is None else open_leg.index,
        "legs": legs,
        "history": m.history(),
        "states": [s.to_dict(m.map.frame) for s in m.states],
    }


def create_mission(ctx: ServiceContext, *, tenant: str, body: dict[str, Any]) -> dict[str, Any]:
    """``POST /v1/missions``: validate, compute the first state, store.

    Raises:
        InvalidProblem, InvalidOption: naming the field.
    """
    data = resolve_mission_map(ctx, tenant, body)
    obstacles = (data.get("map") or {}).get("obstacles") or []
    if isinstance(obstacles, list) and len(obstacles) > ctx.settings.max_obstacles:
        raise InvalidProblem(
            f"at most {ctx.settings.max_obstacles} obstacles are accepted", "map.obstacles"
        )
    with CPU_SLOT:
        mission = new_mission(data)
    rec = ctx.missions.create(tenant=tenant, doc=mission.to_dict())
    return mission_view(rec, mission)


def get_mission(ctx: ServiceContext, *, tenant: str, mission_id: str) -> dict[str, Any]:
    """``GET /v1/missions/{id}``; ``NotFound`` for an unknown id or another tenant's."""
    return mission_view(ctx.missions.get(mission_id, tenant))


def mission_png(ctx: ServiceContext, *, tenant: str, mission_id: str, fmt: str = "png") -> bytes:
    """``GET /v1/missions/{id}?format=png|svg``: the picture of the whole mission."""
    from tcfpp_core.viz.mission import render_mission_png

    mission = mission_from_dict(ctx.missions.get(mission_id, tenant).doc)
    with CPU_SLOT:
        return render_mission_png(mission, fmt=fmt)


def _update(
    ctx: ServiceContext,
    tenant: str,
    mission_id: str,
    op: Callable[[Mission], tuple[Mission, T]],
) -> tuple[MissionRecord, Mission, T]:
    """Apply ``op`` to the stored mission under compare-and-set (see the module doc)."""
    for attempt in range(MAX_ATTEMPTS):
        rec = ctx.missions.get(mission_id, tenant)
        before = mission_from_dict(rec.doc)
        with CPU_SLOT:
            after, result = op(before)
        if after is before:
            return rec, after, result
        version = ctx.missions.replace(
            mission_id, tenant, expected_version=rec.version, doc=after.to_dict()
        )
        if version is not None:
            return ctx.missions.get(mission_id, tenant), after, result
        # Another write won; start again from it, after a short random pause so that
        # several losers do not collide again in step.
        time.sleep(random.uniform(0.0, 0.02 * (attempt + 1)))
    raise Conflict(
        f"the mission changed {MAX_ATTEMPTS} times while this request was computed; retry",
        "id",
    )


def plan_leg(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    *,
    tenant: str,
    mission_id: str,
    body: dict[str, Any],
    max_active: int,
) -> tuple[dict[str, Any], bool]:
    """``POST /v1/missions/{id}/legs``: close the open leg, plan the goal, store the leg.

    Returns:
        ``(answer, created)``: the plan (feasibility, reference path, guide, the cable's
        class after the leg, required and remaining length, the advice when refused) with
        the leg's index and training job; ``created`` is false for a refused leg.

    Raises:
        InvalidProblem, InvalidOption, NoPath: naming the field (``goal``, ``h_signature``,
        ``train.<field>``).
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
    goal = body.get("goal")

    def op(m: Mission) -> tuple[Mission, tuple[LegPlan, int | None]]:
        after, plan, leg = request_leg(m, goal, h_signature=h)
        return after, (plan, None if leg is None else leg.index)

    rec, mission, (plan, index) = _update(ctx, tenant, mission_id, op)
    answer: dict[str, Any] = {
        "mission_id": rec.id,
        "version": rec.version,
        "leg": index,
        **plan.to_dict(),
        "training_job": None,
    }
    if index is not None and train is not None:
        answer["training_job"] = _submit_training(
            ctx, dispatcher, tenant, rec.id, mission, index, dict(train), max_active
        )
    return answer, index is not None


def _submit_training(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    tenant: str,
    mission_id: str,
    mission: Mission,
    index: int,
    train: dict[str, Any],
    max_active: int,
) -> dict[str, Any]:
    """Submit the leg's training job (idempotent per leg) and record it, or why it could not
    be submitted, on the leg."""
    leg = mission.legs[index]
    assert leg.goal is not None
    problem = state_problem(mission.states[leg.start_state], leg.goal, mission.map, mission.robot)
    try:
        view, _ = submit_job(
            ctx,
            dispatcher,
            tenant=tenant,
            body={"problem": problem_to_dict(problem), "training": train},
            idempotency_key=f"mission:{mission_id}:leg:{index}",
            max_active=max_active,
        )
        entry: dict[str, Any] = {"id": view["id"]}
    except (ServiceError, TcfppError) as exc:
        view = None
        entry = {"error": {"type": type(exc).__name__, "message": str(exc)}}
    ctx.missions.set_job(mission_id, tenant, index, entry)
    return {**entry, "job": view}


def report(
    ctx: ServiceContext, *, tenant: str, mission_id: str, body: dict[str, Any]
) -> dict[str, Any]:
    """``POST /v1/missions/{id}/progress``: the driven poses (and a measured cable) advance
    the mission; returns the mission.

    Raises:
        InvalidPath, InvalidOption: naming the field (``poses[i]``, ``measured_cable[i]``).
    """

    def op(m: Mission) -> tuple[Mission, None]:
        return (
            report_progress(
                m,
                body.get("poses"),
                measured_cable=body.get("measured_cable"),
                done=bool(body.get("done", True)),
                planned=bool(body.get("planned", False)),
            ),
            None,
        )

    rec, mission, _ = _update(ctx, tenant, mission_id, op)
    return mission_view(rec, mission)
