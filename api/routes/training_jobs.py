"""``/v1/training-jobs``: submit, watch, list and cancel DQN training jobs."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Header, Path, Query, Request, Response
from sse_starlette import EventSourceResponse, ServerSentEvent

from api.compute import in_lanes, planning_lanes, resolve_map_id
from api.deps import Ctx, Dispatch, Settings, Tenant, require_json
from api.links import with_job_links
from api.openapi import event_stream_content
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.schemas import JOB_EVENTS, TrainingJobIn, TrainingJobList, TrainingJobOut
from services import jobs, pictures
from services.job_events import JobEvent, async_redis, job_events
from services.keys import Keys

router = APIRouter(prefix="/v1/training-jobs", tags=["training jobs"])

Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]
JobId = Annotated[str, Path(description="the job's id (job_<32 hex>)")]


@router.post(
    "",
    status_code=202,
    dependencies=[Depends(require_json)],
    response_model=TrainingJobOut,
    response_model_exclude_unset=True,
    operation_id="submit_training_job",
    summary="Submit a training job",
)
async def submit(
    body: TrainingJobIn,
    request: Request,
    response: Response,
    ctx: Ctx,
    dispatcher: Dispatch,
    settings: Settings,
    tenant: Tenant,
    idempotency_key: Annotated[
        str | None,
        Header(
            max_length=200,
            description="the same key and body return the same job instead of a new one",
        ),
    ] = None,
) -> dict[str, Any]:
    """202 and the queued job; the same ``Idempotency-Key`` and body return the same job.
    The job's reference path is planned first, in a planning lane, as
    ``POST /v1/reference-paths`` plans it; a goal the cable cannot reach is refused."""
    data = body.to_core()
    data["problem"] = await resolve_map_id(ctx, tenant, data["problem"])
    view, created = await jobs.submit_planned(
        ctx,
        dispatcher,
        tenant=tenant,
        body=data,
        idempotency_key=idempotency_key,
        max_active=settings.max_active_jobs_per_tenant,
        limits=settings.planning_limits(),
        compute=planning_lanes(request, tenant),
    )
    view = with_job_links(view)
    response.headers["Location"] = view["links"]["self"]
    if not created:
        response.headers["Idempotent-Replayed"] = "true"
    return view


@router.get(
    "",
    response_model=TrainingJobList,
    response_model_exclude_unset=True,
    operation_id="list_training_jobs",
    summary="List training jobs",
)
def list_jobs(
    ctx: Ctx,
    tenant: Tenant,
    status: Annotated[Status | None, Query(description="only the jobs in this state")] = None,
    limit: Annotated[int, Query(ge=1, le=100, description="jobs per page")] = 20,
    page_token: Annotated[
        str | None, Query(max_length=200, description="next_page_token of the previous page")
    ] = None,
) -> dict[str, Any]:
    """The caller's jobs, newest first; pass ``next_page_token`` back for the next page."""
    page = jobs.list_jobs(ctx, tenant=tenant, status=status, limit=limit, page_token=page_token)
    return {**page, "items": [with_job_links(v) for v in page["items"]]}


@router.get(
    "/{job_id}",
    response_model=TrainingJobOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="get_training_job",
    summary="Get a training job",
)
def get_job(
    job_id: JobId,
    request: Request,
    ctx: Ctx,
    tenant: Tenant,
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """Status, progress, reference path, and the result or error once finished; or its
    picture: the reference path, and the planned path and guide once it succeeded
    (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``), drawn in the heavy
    planning lane."""
    fmt = wanted_picture(request, format)
    if fmt is not None:
        picture = in_lanes(
            request, tenant, pictures.job_picture, ctx=ctx, tenant=tenant, job_id=job_id, fmt=fmt
        )
        return image_response(picture, fmt)
    return with_job_links(jobs.get_job(ctx, tenant=tenant, job_id=job_id))


@router.delete(
    "/{job_id}",
    response_model=TrainingJobOut,
    response_model_exclude_unset=True,
    operation_id="cancel_training_job",
    summary="Cancel a training job",
)
def cancel_job(job_id: JobId, ctx: Ctx, tenant: Tenant) -> dict[str, Any]:
    """A queued job ends cancelled at once; a running one stops at its next progress check."""
    return with_job_links(jobs.cancel_job(ctx, tenant=tenant, job_id=job_id))


_EVENTS_DOC = """Server-Sent Events (``text/event-stream``) of one job until it finishes.

Events: ``state`` (``{id, status, attempts, cancel_requested}``, on every status change),
``progress`` (the job's ``progress`` object: ``timesteps``, ``episodes``,
``goal_reached_rate``, ``eta_s``, ``stage``, ...), and last ``result``: the whole job, as
``GET /v1/training-jobs/{id}`` returns it; then the stream ends. ``gone`` ends it if the
record expires. A comment line is sent every 15 s to keep proxies from closing an idle
stream. 404 (problem+json) for an unknown job, before the stream starts."""


def _sse(ev: JobEvent, seq: int) -> ServerSentEvent:
    data = with_job_links(ev.data) if ev.event == "result" else ev.data
    return ServerSentEvent(data=json.dumps(data, allow_nan=False), event=ev.event, id=str(seq))


@router.get(
    "/{job_id}/events",
    response_class=EventSourceResponse,
    responses={
        200: {
            "content": event_stream_content(
                JOB_EVENTS,
                description="Server-Sent Events: state, progress, then result (or gone)",
                example=(
                    "state",
                    {
                        "id": "job_...",
                        "status": "running",
                        "attempts": 1,
                        "cancel_requested": False,
                    },
                ),
            ),
            "description": "the event stream",
        }
    },
    operation_id="stream_training_job_events",
    summary="Stream a training job's progress",
    description=_EVENTS_DOC,
)
async def stream_job_events(job_id: JobId, ctx: Ctx, tenant: Tenant) -> EventSourceResponse:
    # An async route: a watcher is a coroutine polling Redis with an asyncio client (its
    # own connection, closed with the stream), never a thread held for the stream's life.
    client = async_redis(ctx.settings.redis_url or "")
    events = job_events(client, Keys(ctx.settings.key_prefix), tenant=tenant, job_id=job_id)
    try:
        first = await anext(events)  # NotFound here is still an ordinary 404
    except BaseException:
        await client.aclose()
        raise

    async def stream() -> AsyncIterator[ServerSentEvent]:
        try:
            seq = 0
            yield _sse(first, seq)
            async for ev in events:
                seq += 1
                yield _sse(ev, seq)
        finally:
            await events.aclose()
            await client.aclose()

    return EventSourceResponse(stream(), ping=15)
