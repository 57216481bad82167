"""``/v1/maps``: the bundled benchmark problems."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Path, Request

from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import MapSummaryOut
from api.schemas import ProblemOut
from services import pictures, planning
from services.errors import NotFound
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/maps", tags=["maps"])


@router.get(
    "", response_model=list[MapSummaryOut], operation_id="list_maps", summary="List the maps"
)
def list_maps() -> list[dict[str, Any]]:
    """Name, family, scenario and description of every bundled problem."""
    return planning.list_maps()


@router.get(
    "/{name}",
    response_model=ProblemOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="get_map",
    summary="One bundled map, as a problem",
)
def get_map(
    request: Request,
    name: str = Path(max_length=100, description="the map's name (GET /v1/maps lists them)"),
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """The problem JSON, ready for ``POST /v1/reference-paths``; or its picture
    (``Accept: image/png``, ``image/svg+xml`` or ``?format=png|svg``); 404 for an
    unknown name."""
    try:
        fmt = wanted_picture(request, format)
        if fmt is not None:
            return image_response(pictures.map_picture(name, fmt), fmt)
        return planning.get_map(name)
    except InvalidOption as exc:
        raise NotFound(exc.message, "name") from None
