"""``/v1/evaluations``: track a given path with pure pursuit, in the heavy planning lane."""

from __future__ import annotations

from functools import partial
from typing import Literal

from fastapi import APIRouter, Depends, Request, Response

from api.compute import resolve_map_id, run_bytes, run_json
from api.deps import Ctx, Settings, Tenant, require_json
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import EvaluationOut
from api.schemas import EvaluationIn
from services import limits, pictures, planning

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post(
    "",
    dependencies=[Depends(require_json)],
    response_model=EvaluationOut,
    response_model_exclude_unset=True,
    operation_id="evaluate_path",
    summary="Evaluate a path",
    responses={200: {"content": IMAGE_CONTENT}},
)
async def create_evaluation(
    body: EvaluationIn,
    request: Request,
    settings: Settings,
    tenant: Tenant,
    ctx: Ctx,
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Response:
    """Pure-pursuit tracking of ``path`` (map frame): length, contacts per minute, goal
    reached, ...; or its picture: the path, the tracked path with its contacts, robot +
    cable snapshots (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``)."""
    data = await resolve_map_id(ctx, tenant, body.problem.to_core())
    limits.check_problem(data, settings.planning_limits(), where="problem")
    path = [list(p) for p in body.path]
    # The simulator's cost does not follow the problem's size: always the heavy lane.
    fmt = wanted_picture(request, format)
    if fmt is not None:
        draw = partial(
            pictures.evaluation_picture,
            max_obstacles=settings.max_obstacles,
            max_path_points=settings.max_path_points,
        )
        return image_response(await run_bytes(request, tenant, "heavy", draw, data, path, fmt), fmt)
    return await run_json(
        request,
        tenant,
        "heavy",
        planning.evaluate_json,
        data,
        path,
        settings.max_obstacles,
        settings.max_path_points,
        body.record_trace,
    )
