"""``/v1/evaluations``: track a path in the simulator and return its metrics."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Depends

from api.deps import Settings, require_json
from api.schemas import EvaluationIn
from services import planning

router = APIRouter(prefix="/v1/evaluations", tags=["evaluations"])


@router.post("", dependencies=[Depends(require_json)], summary="Evaluate a path")
def create_evaluation(body: EvaluationIn, settings: Settings) -> dict[str, Any]:
    """Pure-pursuit tracking of ``path``: length, contacts per minute, goal reached, ..."""
    return planning.evaluate(
        body.problem.to_core(),
        [list(p) for p in body.path],
        max_obstacles=settings.max_obstacles,
        max_path_points=settings.max_path_points,
        record_trace=body.record_trace,
    )
