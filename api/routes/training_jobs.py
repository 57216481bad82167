"""``/v1/training-jobs``: submit, watch, list and cancel DQN training jobs."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Header, Path, Query, Request, Response

from api.deps import Ctx, Dispatch, Settings, Tenant, require_json
from api.links import with_job_links
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.schemas import TrainingJobIn, TrainingJobList, TrainingJobOut
from services import jobs, pictures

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
def submit(
    body: TrainingJobIn,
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
    """202 and the queued job; the same ``Idempotency-Key`` and body return the same job."""
    view, created = jobs.submit_job(
        ctx,
        dispatcher,
        tenant=tenant,
        body=body.to_core(),
        idempotency_key=idempotency_key,
        max_active=settings.max_active_jobs_per_tenant,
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
    (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``)."""
    fmt = wanted_picture(request, format)
    if fmt is not None:
        return image_response(pictures.job_picture(ctx, tenant=tenant, job_id=job_id, fmt=fmt), fmt)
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
