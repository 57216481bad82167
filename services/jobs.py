"""Training-job use cases: submit, get, list and cancel (the API's side).

The worker's side, running a job, is :mod:`services.training`.
"""

from __future__ import annotations

import asyncio
import base64
import binascii
import hashlib
import json
import re
from datetime import UTC, datetime
from typing import Any

from services.compute import Compute
from services.context import ServiceContext
from services.dispatch import Dispatcher
from services.errors import IdempotencyMismatch, Unavailable
from services.job_store import JOB_STATES, JobRecord
from services.limits import PlanningLimits, check_problem, is_light
from services.planning import parse_problem, reference_path_result
from tcfpp_core.exceptions import InfeasibleGoal, InvalidOption, InvalidProblem
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.learning.presets import DEFAULT_PRESET, preset_params

__all__ = [
    "body_hash",
    "cancel_job",
    "decode_page_token",
    "encode_page_token",
    "estimated_policy_bytes",
    "get_job",
    "job_view",
    "list_jobs",
    "submit_job",
    "submit_planned",
    "validate_training",
]

_MEMBER_RE = re.compile(r"^\d{17}:job_[0-9a-f]{32}$")

# Hyper-parameters a caller may not choose: the worker decides threads and device.
_WORKER_OWNED = ("torch_threads", "device")


def body_hash(body: dict[str, Any]) -> str:
    """SHA-256 of the body's canonical JSON (sorted keys): the Idempotency-Key's fingerprint."""
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _key_hash(key: str) -> str:
    return hashlib.sha256(key.encode("utf-8")).hexdigest()


def validate_training(ctx: ServiceContext, training: dict[str, Any]) -> tuple[DQNParams, int]:
    """The DQN parameters (the preset's, ``training.preset``, with the request's
    overrides) and seed of a request, within the service's limits.

    Raises:
        InvalidOption: naming ``training.<field>``.
    """
    s = ctx.settings
    for name in _WORKER_OWNED:
        if name in training:
            raise InvalidOption("is chosen by the worker, not the caller", f"training.{name}")
    seed = training.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise InvalidOption("must be an integer in [0, 2**32)", "training.seed")
    options = {k: v for k, v in training.items() if k != "preset"}
    params = preset_params(training.get("preset", DEFAULT_PRESET), options, ignore=("seed",)).dqn
    if params.total_timesteps > s.max_timesteps:
        raise InvalidOption(
            f"at most {s.max_timesteps} timesteps are accepted by this service",
            "training.total_timesteps",
        )
    if params.buffer_size > s.max_buffer_size:
        raise InvalidOption(f"at most {s.max_buffer_size}", "training.buffer_size")
    for i, w in enumerate(params.net_arch):
        if w > s.max_net_width:
            raise InvalidOption(f"at most {s.max_net_width} units", f"training.net_arch[{i}]")
    n_params = params.q_network_parameters()
    if n_params > s.max_network_params:
        raise InvalidOption(
            f"this network has {n_params} parameters; at most {s.max_network_params} "
            "are accepted by this service",
            "training.net_arch",
        )
    if params.batch_size > s.max_batch_size:
        raise InvalidOption(f"at most {s.max_batch_size}", "training.batch_size")
    if params.gradient_steps > s.max_gradient_steps:
        raise InvalidOption(f"at most {s.max_gradient_steps}", "training.gradient_steps")
    # Checked when the caller sets them: the paper's default learning_starts (5,000) with a
    # smaller budget only means a run without gradient steps, which costs nothing.
    for name in ("learning_starts", "train_freq"):
        if name in training and getattr(params, name) > params.total_timesteps:
            raise InvalidOption("must not exceed training.total_timesteps", f"training.{name}")
    updates = params.gradient_updates()
    if updates > s.max_gradient_updates:
        raise InvalidOption(
            f"these settings make {updates} gradient steps; at most "
            f"{s.max_gradient_updates} are accepted (raise train_freq or lower it)",
            "training.gradient_steps",
        )
    return params, seed


def estimated_policy_bytes(params: DQNParams) -> int:
    """Upper estimate of a trained policy's zip [bytes]: the online and target networks and
    Adam's two moments in float32, plus the zip's fixed part."""
    return 16 * params.q_network_parameters() + 64 * 1024


def _replay(
    ctx: ServiceContext, tenant: str, body: dict[str, Any], key_hash: str | None
) -> dict[str, Any] | None:
    """The job an Idempotency-Key already names (``None``: no key, or a new request); a
    replay needs no planning.

    Raises:
        IdempotencyMismatch: the key was used with another body.
    """
    if key_hash is None:
        return None
    existing = ctx.jobs.idempotency_lookup(tenant, key_hash)
    if not existing:
        return None
    stored_hash, job_id = existing
    if stored_hash != body_hash(body):
        raise IdempotencyMismatch(
            "this Idempotency-Key was already used with a different request body",
            "Idempotency-Key",
        )
    return job_view(ctx.jobs.get(job_id, tenant))


def _check_training(
    ctx: ServiceContext, tenant: str, body: dict[str, Any]
) -> tuple[DQNParams, int]:
    """:func:`validate_training` of the body, and the tenant's policy quota for its
    network."""
    params, seed = validate_training(ctx, dict(body.get("training") or {}))
    ctx.policies.check_quota(
        tenant, estimated_policy_bytes(params), ctx.settings.policy_quota_bytes
    )
    return params, seed


def _precheck(
    ctx: ServiceContext, tenant: str, body: dict[str, Any], max_active: int
) -> tuple[DQNParams, int]:
    """What :func:`submit_job` refuses, checked before the reference path is planned: the
    problem (parsed, naming the field), the training options, the policy quota and the
    tenant's room for one more job. Returns the training's parameters and seed."""
    parse_problem(
        body.get("problem"),  # type: ignore[arg-type]
        max_obstacles=ctx.settings.max_obstacles,
        where="problem",
    )
    checked = _check_training(ctx, tenant, body)
    ctx.jobs.check_room(tenant, max_active)
    return checked


def _reference_task(data: dict[str, Any], max_obstacles: int, limits: PlanningLimits) -> Any:
    """The submitted problem's ``ReferencePathResult``, its search held to ``limits``: what
    a planning lane's process runs for a submission."""
    problem = parse_problem(data, max_obstacles=max_obstacles, where="problem")
    return reference_path_result(problem, limits=limits)


async def submit_planned(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    *,
    tenant: str,
    body: dict[str, Any],
    idempotency_key: str | None,
    max_active: int,
    limits: PlanningLimits,
    compute: Compute,
) -> tuple[dict[str, Any], bool]:
    """``POST /v1/training-jobs``: :func:`submit_job`, its reference path planned through
    ``compute`` (the API's planning lanes: a worker process with the lanes' kill timeout,
    not the process that answers requests).

    What is cheap comes first, so a refused request plans nothing: an Idempotency-Key
    replay, the problem's size against ``limits``, the problem itself, the training
    options, the policy quota and the tenant's room for one more job. The Redis reads,
    the parsing and the job's creation run in a thread, off the event loop.

    Returns and raises as :func:`submit_job`; besides, ``TooComplex`` (the search's
    deadline or memory budget, or the lane's kill timeout) and the lanes' ``Overloaded``
    and ``RateLimited``.
    """
    key_hash = _key_hash(idempotency_key) if idempotency_key else None
    replayed = await asyncio.to_thread(_replay, ctx, tenant, body, key_hash)
    if replayed is not None:
        return replayed, False
    data = body.get("problem")
    if not isinstance(data, dict):
        raise InvalidProblem("must be an object", "problem")
    check_problem(data, limits, where="problem")
    params, seed = await asyncio.to_thread(_precheck, ctx, tenant, body, max_active)
    light = is_light(data, limits)
    ref = await compute(light, _reference_task, data, ctx.settings.max_obstacles, limits)
    return await asyncio.to_thread(
        _record_and_publish, ctx, dispatcher, tenant, body, key_hash, max_active, params, seed, ref
    )


def submit_job(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    *,
    tenant: str,
    body: dict[str, Any],
    idempotency_key: str | None,
    max_active: int,
    reference: Any | None = None,
) -> tuple[dict[str, Any], bool]:
    """Validate, plan the reference path, record the job and publish it.

    ``reference`` is the problem's ``ReferencePathResult`` when the caller has already
    computed it in a planning lane (a mission leg's), within the service's planning
    limits; else it is computed here, in this process and without a budget.

    Returns:
        ``(job view, created)``; ``created`` is false when an Idempotency-Key replays.

    Raises:
        InvalidProblem, InvalidOption: bad input, naming the field.
        InfeasibleGoal: the goal cannot be reached with this cable (field ``problem.goal``).
        IdempotencyMismatch, QueueFull, Unavailable.
    """
    key_hash = _key_hash(idempotency_key) if idempotency_key else None
    replayed = _replay(ctx, tenant, body, key_hash)
    if replayed is not None:
        return replayed, False
    problem = parse_problem(
        body.get("problem"),  # type: ignore[arg-type]
        max_obstacles=ctx.settings.max_obstacles,
        where="problem",
    )
    params, seed = _check_training(ctx, tenant, body)
    ref = reference if reference is not None else reference_path_result(problem)
    return _record_and_publish(
        ctx, dispatcher, tenant, body, key_hash, max_active, params, seed, ref
    )


def _record_and_publish(
    ctx: ServiceContext,
    dispatcher: Dispatcher,
    tenant: str,
    body: dict[str, Any],
    key_hash: str | None,
    max_active: int,
    params: DQNParams,
    seed: int,
    ref: Any,
) -> tuple[dict[str, Any], bool]:
    """The last steps of a submission, once its body is checked and its reference path
    ``ref`` planned: refuse an unreachable goal, record the job (atomically with its
    Idempotency-Key and the tenant's job cap) and publish it."""
    if not ref.feasible or ref.reference_path is None:
        raise InfeasibleGoal(
            ref.to_dict().get("message")
            or "the goal is unreachable with this cable placement and length",
            "problem.goal",
        )
    # The preset travels with the job: the worker builds the same pipeline from it.
    preset = (body.get("training") or {}).get("preset", DEFAULT_PRESET)
    training = {**params.to_dict(), "seed": seed, "preset": preset}
    time_limit = ctx.settings.job_time_limit_s(params.total_timesteps)
    record, created = ctx.jobs.create(
        tenant=tenant,
        problem=body["problem"],
        training=training,
        reference=ref.to_dict(),
        time_limit_s=time_limit,
        idempotency_key_hash=key_hash,
        # the body's fingerprint is stored, and so needed, only beside an Idempotency-Key
        body_hash=body_hash(body) if key_hash else "",
        max_active=max_active,
    )
    if created:
        try:
            dispatcher.enqueue(
                record.id,
                soft_time_limit_s=time_limit,
                time_limit_s=time_limit + ctx.settings.hard_limit_margin_s,
            )
        except Exception as exc:
            ctx.jobs.fail_undispatched(
                record.id, tenant, f"the broker did not accept it: {exc}", key_hash
            )
            raise Unavailable("the job queue is unavailable; try again") from exc
        ctx.jobs.mark_dispatched(record.id)
    return job_view(ctx.jobs.get(record.id, tenant)), created


def get_job(ctx: ServiceContext, *, tenant: str, job_id: str) -> dict[str, Any]:
    """One job; ``NotFound`` for an unknown id or another tenant's job."""
    return job_view(ctx.jobs.get(job_id, tenant), include_problem=True)


def cancel_job(ctx: ServiceContext, *, tenant: str, job_id: str) -> dict[str, Any]:
    """Cancel: a queued job never runs; a running one stops at its next progress check."""
    return job_view(ctx.jobs.cancel(job_id, tenant))


def encode_page_token(member: str) -> str:
    """Opaque page token: the position of the last item returned (a job's index member,
    or a policy's ``<expiry>:<id>``)."""
    return base64.urlsafe_b64encode(member.encode("ascii")).decode("ascii").rstrip("=")


def decode_page_token(token: str, pattern: re.Pattern[str] = _MEMBER_RE) -> str:
    """Inverse of :func:`encode_page_token`, the position checked against ``pattern`` (a
    job's index member by default); ``InvalidOption(field="page_token")`` if bad."""
    try:
        pad = "=" * (-len(token) % 4)
        member = base64.urlsafe_b64decode(token + pad).decode("ascii")
    except (binascii.Error, UnicodeDecodeError, ValueError):
        member = ""
    if not pattern.match(member):
        raise InvalidOption("is not a page token returned by this API", "page_token")
    return member


def list_jobs(
    ctx: ServiceContext,
    *,
    tenant: str,
    status: str | None,
    limit: int,
    page_token: str | None,
) -> dict[str, Any]:
    """The tenant's jobs, newest first, ``limit`` per page, optionally of one status."""
    if status is not None and status not in JOB_STATES:
        raise InvalidOption(f"must be one of {list(JOB_STATES)}", "status")
    after = decode_page_token(page_token) if page_token else None
    records, next_member = ctx.jobs.page(tenant, status=status, limit=limit, after=after)
    return {
        "items": [job_view(r) for r in records],
        "next_page_token": encode_page_token(next_member) if next_member else None,
    }


def _iso(t: float | None) -> str | None:
    return datetime.fromtimestamp(t, UTC).isoformat() if t is not None else None


def job_view(rec: JobRecord, *, include_problem: bool = False) -> dict[str, Any]:
    """The JSON form of a job record (the API's ``TrainingJob``; the API adds its ``links``)."""
    total = int(rec.training.get("total_timesteps", 0))
    progress = rec.progress or {
        "timesteps": 0,
        "total_timesteps": total,
        "fraction": 0.0,
        "episodes": 0,
        "mean_episode_reward": None,
        "goal_reached_rate": None,
        "elapsed_s": 0.0,
        "steps_per_s": 0.0,
        "eta_s": None,
        "stage": "queued",
    }
    out: dict[str, Any] = {
        "id": rec.id,
        "status": rec.status,
        "created_at": _iso(rec.created_at),
        "updated_at": _iso(rec.updated_at),
        "started_at": _iso(rec.started_at),
        "finished_at": _iso(rec.finished_at),
        "attempts": rec.attempts,
        "redeliveries": rec.redeliveries,
        "handbacks": rec.handbacks,
        "cancel_requested": rec.cancel_requested,
        "heartbeat_at": _iso(rec.heartbeat_at),
        "time_limit_s": rec.time_limit_s,
        "training": rec.training,
        "progress": progress,
        "reference_path": rec.reference,
        "result": rec.result,
        "error": rec.error,
    }
    if include_problem:
        out["problem"] = rec.problem
    return out
