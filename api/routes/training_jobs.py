"""``/v1/training-jobs``: submit, watch, list and cancel DQN training jobs."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Header, Query, Response

from api.deps import Ctx, Dispatch, Settings, Tenant, require_json
from api.links import with_job_links
from api.schemas import TrainingJobIn, TrainingJobList, TrainingJobOut
from services import jobs, maps

router = APIRouter(prefix="/v1/training-jobs", tags=["training jobs"])

Status = Literal["queued", "running", "succeeded", "failed", "cancelled"]


@router.post(
    "",
    status_code=202,
    dependencies=[Depends(require_json)],
    response_model=TrainingJobOut,
    summary="Submit a training job",
)
def submit(
    body: TrainingJobIn,
    response: Response,
    ctx: Ctx,
    dispatcher: Dispatch,
    settings: Settings,
    tenant: Tenant,
    idempotency_key: Annotated[str | None, Header(max_length=200)] = None,
) -> dict[str, Any]:
    """202 and the queued job; the same ``Idempotency-Key`` and body return the same job."""
    data = body.to_core()
    data["problem"] = maps.resolve_map_id(ctx, tenant=tenant, problem=data["problem"])
    view, created = jobs.submit_job(
        ctx,
        dispatcher,
        tenant=tenant,
        body=data,
        idempotency_key=idempotency_key,
        max_active=settings.max_active_jobs_per_tenant,
    )
    view = with_job_links(view)
    response.headers["Location"] = view["links"]["self"]
    if not created:
        response.headers["Idempotent-Replayed"] = "true"
    return view


@router.get("", response_model=TrainingJobList, summary="List training jobs")
def list_jobs(
    ctx: Ctx,
    tenant: Tenant,
    status: Status | None = None,
    limit: Annotated[int, Query(ge=1, le=100)] = 20,
    page_token: Annotated[str | None, Query(max_length=200)] = None,
) -> dict[str, Any]:
    """The caller's jobs, newest first; pass ``next_page_token`` back for the next page."""
    page = jobs.list_jobs(ctx, tenant=tenant, status=status, limit=limit, page_token=page_token)
    return {**page, "items": [with_job_links(v) for v in page["items"]]}


@router.get("/{job_id}", response_model=TrainingJobOut, summary="Get a training job")
def get_job(job_id: str, ctx: Ctx, tenant: Tenant) -> dict[str, Any]:
    """Status, progress, reference path, and the result or error once finished."""
    return with_job_links(jobs.get_job(ctx, tenant=tenant, job_id=job_id))


@router.delete("/{job_id}", response_model=TrainingJobOut, summary="Cancel a training job")
def cancel_job(job_id: str, ctx: Ctx, tenant: Tenant) -> dict[str, Any]:
    """A queued job ends cancelled at once; a running one stops at its next progress check."""
    return with_job_links(jobs.cancel_job(ctx, tenant=tenant, job_id=job_id))
