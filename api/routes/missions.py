"""``/v1/missions``: a robot's sequence of goals, the cable state carried from leg to leg."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Path, Request, Response

from api.compute import in_lanes, planning_lanes
from api.deps import Ctx, Dispatch, Settings, Tenant, require_json
from api.links import with_mission_links
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.schemas import LegAnswerOut, LegIn, MissionIn, MissionOut, ProgressIn
from services import missions
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/missions", tags=["missions"])
MissionId = Annotated[str, Path(description="the mission's id")]


@router.post(
    "",
    status_code=201,
    dependencies=[Depends(require_json)],
    response_model=MissionOut,
    response_model_exclude_unset=True,
    operation_id="create_mission",
    summary="Start a mission",
)
async def create_mission(
    body: MissionIn,
    request: Request,
    response: Response,
    ctx: Ctx,
    settings: Settings,
    tenant: Tenant,
) -> dict[str, Any]:
    """201 and the mission: its first state (the cable's class and taut length at the start)."""
    if body.planner is not None and body.planner.method == "yen" and not settings.allow_yen:
        raise InvalidOption(
            "method=yen is disabled on this server (TCFPP_ALLOW_YEN)", "planner.method"
        )
    created = await missions.create_mission(
        ctx,
        tenant=tenant,
        body=body.to_core(),
        planning_limits=settings.planning_limits(),
        compute=planning_lanes(request, tenant),
    )
    view = with_mission_links(created)
    response.headers["Location"] = view["links"]["self"]
    return view


@router.get(
    "/{mission_id}",
    response_model=MissionOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="get_mission",
    summary="Get a mission (JSON, or its picture)",
)
def get_mission(
    mission_id: MissionId,
    request: Request,
    ctx: Ctx,
    tenant: Tenant,
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """Legs, every state, the cable's class and length over time; or the picture of the
    whole mission (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``), drawn
    in the heavy planning lane."""
    fmt = wanted_picture(request, format)
    if fmt is not None:
        picture = in_lanes(
            request,
            tenant,
            missions.mission_picture,
            ctx=ctx,
            tenant=tenant,
            mission_id=mission_id,
            fmt=fmt,
        )
        return image_response(picture, fmt)
    return with_mission_links(missions.get_mission(ctx, tenant=tenant, mission_id=mission_id))


@router.post(
    "/{mission_id}/legs",
    dependencies=[Depends(require_json)],
    status_code=201,
    response_model=LegAnswerOut,
    response_model_exclude_unset=True,
    responses={
        201: {"description": "the leg was added"},
        200: {"model": LegAnswerOut, "description": "refused: feasible false and the advice"},
    },
    operation_id="plan_mission_leg",
    summary="Plan the next leg",
)
async def plan_leg(
    mission_id: MissionId,
    body: LegIn,
    request: Request,
    response: Response,
    ctx: Ctx,
    dispatcher: Dispatch,
    settings: Settings,
    tenant: Tenant,
) -> dict[str, Any]:
    """Synchronous: feasibility, reference path and guide, the cable's class after the leg,
    required and remaining length. 201 when the leg is added; 200 with ``feasible: false``
    and the unwinding advice when refused. The open leg, if not reported, is taken as
    driven first."""
    answer, created = await missions.plan_leg(
        ctx,
        dispatcher,
        tenant=tenant,
        mission_id=mission_id,
        body=body.to_core(),
        max_active=settings.max_active_jobs_per_tenant,
        planning_limits=settings.planning_limits(),
        compute=planning_lanes(request, tenant),
    )
    response.status_code = 201 if created else 200
    job = answer.get("training_job")
    if job and job.get("id"):
        answer["training_job"] = {**job, "links": {"self": f"/v1/training-jobs/{job['id']}"}}
    return answer


@router.post(
    "/{mission_id}/progress",
    dependencies=[Depends(require_json)],
    response_model=MissionOut,
    response_model_exclude_unset=True,
    operation_id="report_mission_progress",
    summary="Report the robot's progress",
)
async def report_progress(
    mission_id: MissionId,
    body: ProgressIn,
    request: Request,
    ctx: Ctx,
    settings: Settings,
    tenant: Tenant,
) -> dict[str, Any]:
    """The driven poses (optionally a measured cable) advance the cable state; or
    ``planned: true``: the robot drove the open leg's plan. Returns the mission."""
    view = await missions.report(
        ctx,
        tenant=tenant,
        mission_id=mission_id,
        body=body.to_core(),
        planning_limits=settings.planning_limits(),
        compute=planning_lanes(request, tenant),
    )
    return with_mission_links(view)
