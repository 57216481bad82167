"""``/v1/reference-paths``: the homotopy-aware reference path, synchronously."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Depends, Query, Request

from api.deps import Settings, require_json
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import ReferencePathOut
from api.schemas import ProblemIn
from services import pictures, planning
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/reference-paths", tags=["reference paths"])


# A plain ``def``: FastAPI runs it in its thread pool, so the CPU-bound search never
# blocks the event loop.
@router.post(
    "",
    dependencies=[Depends(require_json)],
    response_model=ReferencePathOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="plan_reference_path",
    summary="Plan a reference path",
)
def create_reference_path(
    problem: ProblemIn,
    request: Request,
    settings: Settings,
    method: Literal["default", "yen"] = Query("default", description="enumeration method"),
    k: int = Query(120, ge=1, le=500, description="Yen's k (method=yen only)"),
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """Whether the goal is reachable with this cable and, if so, the reference path; or
    its picture (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``)."""
    if method == "yen" and not settings.allow_yen:
        raise InvalidOption("method=yen is disabled on this server (TCFPP_ALLOW_YEN)", "method")
    fmt = wanted_picture(request, format)
    if fmt is not None:
        png = pictures.reference_path_picture(
            problem.to_core(), fmt, max_obstacles=settings.max_obstacles, method=method, k=k
        )
        return image_response(png, fmt)
    return planning.reference_path(
        problem.to_core(), max_obstacles=settings.max_obstacles, method=method, k=k
    )
