"""``/v1/reference-paths``: the homotopy-aware reference path, synchronously."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import APIRouter, Depends, Query

from api.deps import Ctx, Settings, Tenant, require_json
from api.schemas import ProblemIn
from services import maps, planning
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/reference-paths", tags=["reference paths"])


# A plain ``def``: FastAPI runs it in its thread pool, so the CPU-bound search never
# blocks the event loop.
@router.post("", dependencies=[Depends(require_json)], summary="Plan a reference path")
def create_reference_path(
    problem: ProblemIn,
    settings: Settings,
    ctx: Ctx,
    tenant: Tenant,
    method: Literal["default", "yen"] = Query("default", description="enumeration method"),
    k: int = Query(120, ge=1, le=500, description="Yen's k (method=yen only)"),
) -> dict[str, Any]:
    """Whether the goal is reachable with this cable and, if so, the reference path (and
    its guide), in the map's frame. ``map_id`` names a map stored with ``POST /v1/maps``."""
    if method == "yen" and not settings.allow_yen:
        raise InvalidOption("method=yen is disabled on this server (TCFPP_ALLOW_YEN)", "method")
    data = maps.resolve_map_id(ctx, tenant=tenant, problem=problem.to_core())
    return planning.reference_path(data, max_obstacles=settings.max_obstacles, method=method, k=k)
