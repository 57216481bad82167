"""``/v1/policies``: trained policies, their download and their replay."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body, Path, Query, Request, Response
from fastapi.concurrency import run_in_threadpool

from api.compute import planning_lanes, run_json
from api.deps import Ctx, Settings, Tenant, require_json
from api.links import with_policy_links
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import RolloutOut
from api.schemas import PolicyList, PolicyOut, RolloutIn
from services import limits, pictures, policies

router = APIRouter(prefix="/v1/policies", tags=["policies"])
PolicyId = Annotated[str, Path(description="the policy's id")]


@router.get(
    "",
    response_model=PolicyList,
    response_model_exclude_unset=True,
    operation_id="list_policies",
    summary="List policies",
)
def list_policies(
    ctx: Ctx,
    tenant: Tenant,
    limit: Annotated[int, Query(ge=1, le=100, description="policies per page")] = 20,
    page_token: Annotated[
        str | None, Query(max_length=200, description="next_page_token of the previous page")
    ] = None,
) -> dict[str, Any]:
    """The caller's stored policies, newest first; pass ``next_page_token`` back for the
    next page. A policy is listed until it is deleted or expires."""
    page = policies.list_policies(ctx, tenant=tenant, limit=limit, page_token=page_token)
    return {**page, "items": [with_policy_links(v) for v in page["items"]]}


@router.get(
    "/{policy_id}",
    response_model=PolicyOut,
    response_model_exclude_unset=True,
    operation_id="get_policy",
    summary="Describe a policy",
)
def get_policy(policy_id: PolicyId, ctx: Ctx, tenant: Tenant) -> dict[str, Any]:
    """Its sha256, size, training parameters and provenance."""
    return with_policy_links(policies.get_policy(ctx, tenant=tenant, policy_id=policy_id))


@router.delete(
    "/{policy_id}", status_code=204, operation_id="delete_policy", summary="Delete a policy"
)
def delete_policy(policy_id: PolicyId, ctx: Ctx, tenant: Tenant) -> Response:
    """Delete the stored policy; its bytes no longer count against the caller's quota."""
    policies.delete_policy(ctx, tenant=tenant, policy_id=policy_id)
    return Response(status_code=204)


@router.get(
    "/{policy_id}/download",
    response_class=Response,
    responses={
        200: {
            "content": {"application/zip": {"schema": {"type": "string", "format": "binary"}}},
            "description": "the stable-baselines3 zip",
        }
    },
    operation_id="download_policy",
    summary="Download a policy",
)
def download(policy_id: PolicyId, ctx: Ctx, tenant: Tenant) -> Response:
    """The stable-baselines3 zip; its sha256 is in the ``Digest``-style headers."""
    data, sha = policies.download_policy(ctx, tenant=tenant, policy_id=policy_id)
    return Response(
        content=data,
        media_type="application/zip",
        headers={
            "Content-Disposition": f'attachment; filename="{policy_id}.zip"',
            "X-Content-SHA256": sha,
            "ETag": f'"{sha}"',
        },
    )


@router.post(
    "/{policy_id}/rollout",
    response_model=RolloutOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="rollout_policy",
    summary="Replay a policy",
)
async def rollout(
    policy_id: PolicyId,
    request: Request,
    ctx: Ctx,
    settings: Settings,
    tenant: Tenant,
    body: Annotated[RolloutIn | None, Body()] = None,
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """Greedy rollout of the stored policy: planned path, reached_goal, tracking metrics;
    or its picture (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``)."""
    if body is not None:
        require_json(request)
    problem = body.problem.to_core() if body is not None and body.problem else None
    if problem is not None:
        limits.check_problem(problem, settings.planning_limits(), where="problem")
    fmt = wanted_picture(request, format)
    if fmt is not None:
        png = await pictures.rollout_picture(
            ctx,
            tenant=tenant,
            policy_id=policy_id,
            problem_data=problem,
            fmt=fmt,
            compute=planning_lanes(request, tenant),
        )
        return image_response(png, fmt)
    # The store is read in the thread pool (a Redis call); the replay, CPU work, runs in
    # the heavy lane.
    info, data = await run_in_threadpool(ctx.policies.data, policy_id, tenant)
    return await run_json(
        request,
        tenant,
        "heavy",
        policies.replay_json,
        info.id,
        data,
        problem,
        settings.max_obstacles,
    )
