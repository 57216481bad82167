"""``/v1/maps``: the bundled benchmark problems, and the tenant's imported maps.

``POST /v1/maps`` imports a map: a map_server map as ``multipart/form-data`` (parts
``yaml`` and ``image``), or a nav_msgs/OccupancyGrid or GeoJSON FeatureCollection as
``application/json``. The map is stored for the caller's tenant under a content-addressed
id; a problem then names it with ``map_id``.
"""

from __future__ import annotations

import json
from typing import Any, Literal

from fastapi import APIRouter, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from api.compute import bytes_in_lane, in_lanes
from api.deps import Ctx, Tenant
from api.errors import ApiError
from api.pictures import IMAGE_CONTENT, FormatQuery, image_response, wanted_picture
from api.responses import MapSummaryOut
from api.schemas import ProblemOut, StoredMapOut
from services import maps as map_service
from services import pictures, planning
from services.errors import NotFound
from tcfpp_core.exceptions import InvalidOption, InvalidProblem

router = APIRouter(prefix="/v1/maps", tags=["maps"])


@router.get(
    "",
    response_model=list[MapSummaryOut],
    response_model_exclude_unset=True,
    operation_id="list_maps",
    summary="List the bundled maps and the caller's imported maps",
)
def list_maps(ctx: Ctx, tenant: Tenant) -> list[dict[str, Any]]:
    """Every bundled problem (name, family, scenario, description), then every stored map
    of the caller (``id``, ``name``, obstacles, ``"stored": true``)."""
    stored = [{**m, "stored": True} for m in map_service.list_stored(ctx, tenant=tenant)]
    return planning.list_maps() + stored


@router.get(
    "/{name}",
    response_model=ProblemOut | StoredMapOut,
    response_model_exclude_unset=True,
    responses={200: {"content": IMAGE_CONTENT}},
    operation_id="get_map",
    summary="One bundled map as a problem, or one stored map",
)
def get_map(
    request: Request,
    ctx: Ctx,
    tenant: Tenant,
    name: str = Path(
        max_length=100, description="a bundled map's name, or a stored map's id (m-...)"
    ),
    format: Literal["json", "png", "svg"] | None = FormatQuery,
) -> Any:
    """A bundled problem by name, ready for ``POST /v1/reference-paths``, or a stored map
    by id (``m-...``); or its picture (``Accept: image/png``, ``image/svg+xml`` or
    ``?format=png|svg``), drawn in the heavy planning lane; 404 if unknown."""
    fmt = wanted_picture(request, format)
    if name.startswith("m-"):
        if fmt is not None:
            picture = in_lanes(
                request,
                tenant,
                pictures.stored_map_picture,
                ctx=ctx,
                tenant=tenant,
                map_id=name,
                fmt=fmt,
            )
            return image_response(picture, fmt)
        return map_service.get_stored(ctx, tenant=tenant, map_id=name)
    try:
        data = planning.get_map(name)
    except InvalidOption as exc:
        raise NotFound(exc.message, "name") from None
    if fmt is not None:
        picture = bytes_in_lane(request, tenant, "heavy", pictures.map_picture, name, fmt)
        return image_response(picture, fmt)
    return data


async def _read_upload(form: Any, part: str) -> bytes:
    item = form.get(part)
    if item is None:
        raise InvalidProblem("missing part of the multipart body", part)
    if isinstance(item, str):
        return item.encode("utf-8")
    data: bytes = await item.read()
    return data


@router.post(
    "",
    status_code=201,
    response_model=StoredMapOut,
    operation_id="import_map",
    summary="Import a map (map_server YAML + PGM, OccupancyGrid or GeoJSON)",
    openapi_extra={
        "requestBody": {
            "content": {
                "multipart/form-data": {
                    "schema": {
                        "type": "object",
                        "properties": {
                            "yaml": {"type": "string", "format": "binary"},
                            "image": {"type": "string", "format": "binary"},
                        },
                        "required": ["yaml", "image"],
                    }
                },
                "application/json": {"schema": {"type": "object"}},
            },
            "required": True,
        }
    },
)
async def create_map(
    request: Request,
    response: Response,
    ctx: Ctx,
    tenant: Tenant,
    name: str = Query("", max_length=200, description="a name to list the map under"),
    unknown_is_free: bool = Query(False, description="count unknown cells as free"),
    min_obstacle_area: float = Query(0.0, ge=0, description="drop smaller blobs [m^2]"),
    simplify_tolerance: float | None = Query(None, ge=0, description="[m], default one cell"),
) -> dict[str, Any]:
    """201 with the id, the imported ``map`` and its obstacles (ids, anchors); 200 when the
    same map was stored already."""
    options = {
        "unknown_is_free": unknown_is_free,
        "min_obstacle_area": min_obstacle_area,
        "simplify_tolerance": simplify_tolerance,
    }
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if ctype == "multipart/form-data":
        form = await request.form()
        yaml_bytes = await _read_upload(form, "yaml")
        image = await _read_upload(form, "image")
        try:
            yaml_text = yaml_bytes.decode("utf-8")
        except UnicodeDecodeError:
            raise InvalidProblem("must be UTF-8 text", "yaml") from None
        doc = await run_in_threadpool(
            lambda: map_service.import_map(yaml_text=yaml_text, image=image, options=options)
        )
    elif ctype in ("application/json", "application/geo+json"):
        raw = await request.body()
        try:
            body = json.loads(raw)
        except (ValueError, RecursionError):
            raise InvalidProblem("malformed JSON", "body") from None
        doc = await run_in_threadpool(lambda: map_service.import_map(doc=body, options=options))
    else:
        raise ApiError(
            415,
            "unsupported-media-type",
            "Unsupported Media Type",
            "send multipart/form-data (yaml, image) or application/json",
        )
    out = await run_in_threadpool(
        lambda: map_service.store_map(ctx, tenant=tenant, name=name, doc=doc)
    )
    if not out["created"]:
        response.status_code = 200
    response.headers["Location"] = f"/v1/maps/{out['id']}"
    return out
