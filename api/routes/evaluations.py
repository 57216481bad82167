"""``/v1/evaluations``: track a path in the simulator and return its metrics."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Depends, Request

from api.deps import Settings, require_json
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import EvaluationOut
from api.schemas import EvaluationIn
from services import pictures, planning

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post(
    "",
    dependencies=[Depends(require_json)],
    response_model=EvaluationOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="evaluate_path",
    summary="Evaluate a path",
)
def create_evaluation(
    body: EvaluationIn,
    request: Request,
    settings: Settings,
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """Pure-pursuit tracking of ``path``: length, contacts per minute, goal reached, ...;
    or its picture: the path, the tracked path with its contacts, robot + cable snapshots
    (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``)."""
    fmt = wanted_picture(request, format)
    if fmt is not None:
        png = pictures.evaluation_picture(
            body.problem.to_core(),
            [list(p) for p in body.path],
            fmt,
            max_obstacles=settings.max_obstacles,
            max_path_points=settings.max_path_points,
        )
        return image_response(png, fmt)
    return planning.evaluate(
        body.problem.to_core(),
        [list(p) for p in body.path],
        max_obstacles=settings.max_obstacles,
        max_path_points=settings.max_path_points,
        record_trace=body.record_trace,
    )
