"""``/v1/evaluations``: track a path in the simulator and return its metrics."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Depends

from api.deps import Ctx, Settings, Tenant, require_json
from api.schemas import EvaluationIn
from services import maps, planning

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post("", dependencies=[Depends(require_json)], summary="Evaluate a path")
def create_evaluation(
    body: EvaluationIn, settings: Settings, ctx: Ctx, tenant: Tenant
) -> dict[str, Any]:
    """Pure-pursuit tracking of ``path`` (map frame): length, contacts per minute, goal
    reached, ..."""
    return planning.evaluate(
        maps.resolve_map_id(ctx, tenant=tenant, problem=body.problem.to_core()),
        [list(p) for p in body.path],
        max_obstacles=settings.max_obstacles,
        max_path_points=settings.max_path_points,
        record_trace=body.record_trace,
    )
