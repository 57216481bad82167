"""``/v1/reference-paths``: the homotopy-aware reference path, computed in a planning lane."""

from __future__ import annotations

from functools import partial
from typing import Literal

from fastapi import APIRouter, Depends, Query, Request, Response

from api.compute import resolve_map_id, run_bytes, run_json
from api.deps import Ctx, Settings, Tenant, require_json
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import ReferencePathOut
from api.schemas import ProblemIn
from services import limits, pictures, planning
from services.compute import Lane
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/reference-paths", tags=["reference paths"])


# ``async``: the search runs in a worker process (services/compute.py); the event loop
# only validates, dispatches and forwards the answer's bytes.
@router.post(
    "",
    dependencies=[Depends(require_json)],
    response_model=ReferencePathOut,
    response_model_exclude_unset=True,
    operation_id="plan_reference_path",
    summary="Plan a reference path",
    responses={200: {"content": IMAGE_CONTENT}},
)
async def create_reference_path(
    problem: ProblemIn,
    request: Request,
    settings: Settings,
    tenant: Tenant,
    ctx: Ctx,
    method: Literal["default", "yen"] = Query("default", description="enumeration method"),
    k: int = Query(120, ge=1, le=500, description="Yen's k (method=yen only)"),
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Response:
    """Whether the goal is reachable with this cable and, if so, the reference path (and
    its guide), in the map's frame; or its picture (``Accept: image/png``,
    ``image/svg+xml`` or ``?format=png|svg``). ``map_id`` names a map stored with
    ``POST /v1/maps``."""
    if method == "yen" and not settings.allow_yen:
        raise InvalidOption("method=yen is disabled on this server (TCFPP_ALLOW_YEN)", "method")
    lim = settings.planning_limits()
    data = await resolve_map_id(ctx, tenant, problem.to_core())
    limits.check_problem(data, lim)
    limits.check_candidates(k, lim)
    fmt = wanted_picture(request, format)
    if fmt is not None:
        draw = partial(
            pictures.reference_path_picture,
            max_obstacles=settings.max_obstacles,
            method=method,
            k=k,
            limits=lim,
        )
        return image_response(await run_bytes(request, tenant, "heavy", draw, data, fmt), fmt)
    lane: Lane = "light" if limits.is_light(data, lim, method=method) else "heavy"
    return await run_json(
        request,
        tenant,
        lane,
        planning.reference_path_json,
        data,
        settings.max_obstacles,
        method,
        k,
        lim,
    )
