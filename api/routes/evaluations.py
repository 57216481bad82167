"""``/v1/evaluations``: track a path in the simulator and return its metrics."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Depends, Request, Response

from api.compute import run_json
from api.deps import Settings, Tenant, require_json
from api.schemas import EvaluationIn
from services import limits, planning

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post(
    "",
    dependencies=[Depends(require_json)],
    summary="Evaluate a path",
    response_model=dict[str, Any],
    responses={
        422: {"description": "invalid input, a limit exceeded, or too complex"},
        429: {"description": "rate limit, or the caller's share of the heavy lane"},
        503: {"description": "the heavy lane is full (Retry-After)"},
    },
)
async def create_evaluation(
    body: EvaluationIn, request: Request, settings: Settings, tenant: Tenant
) -> Response:
    """Pure-pursuit tracking of ``path``: length, contacts per minute, goal reached, ..."""
    data = body.problem.to_core()
    limits.check_problem(data, settings.planning_limits(), where="problem")
    # The simulator's cost does not follow the problem's size: always the heavy lane.
    return await run_json(
        request,
        tenant,
        "heavy",
        planning.evaluate_json,
        data,
        [list(p) for p in body.path],
        settings.max_obstacles,
        settings.max_path_points,
        body.record_trace,
    )
