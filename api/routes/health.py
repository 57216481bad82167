"""``/healthz``, ``/readyz`` and ``/metrics`` (outside ``/v1``, no authentication)."""

from __future__ import annotations

import time
from typing import Any

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from prometheus_client import CONTENT_TYPE_LATEST, generate_latest

from api.deps import Dispatch
from api.responses import HealthOut, ReadyOut

router = APIRouter(tags=["operations"])


# ``async`` and dependency-free: answered on the event loop, never behind the thread pool
# or the planning lanes.
@router.get("/healthz", response_model=HealthOut, operation_id="get_health", summary="Liveness")
async def healthz() -> dict[str, str]:
    """The process is up."""
    return {"status": "ok"}


@router.get(
    "/readyz",
    response_model=ReadyOut,
    response_model_exclude_unset=True,
    responses={503: {"model": ReadyOut, "description": "not ready"}},
    operation_id="get_readiness",
    summary="Readiness",
)
def readyz(request: Request, dispatcher: Dispatch) -> Response:
    """Redis answers a ping and at least one worker answers a Celery ping."""
    state = request.app.state
    cached: tuple[float, int, dict[str, Any]] | None = getattr(state, "ready_cache", None)
    if cached is not None and time.monotonic() - cached[0] < 2.0:
        return JSONResponse(cached[2], status_code=cached[1])
    checks: dict[str, Any] = {}
    try:
        checks["redis"] = bool(state.ctx.redis.ping())
    except Exception as exc:
        checks["redis"] = False
        checks["redis_error"] = str(exc)
    workers = 0
    if checks["redis"]:
        try:
            workers = dispatcher.ping(timeout_s=state.settings.readiness_timeout_s)
        except Exception as exc:
            checks["workers_error"] = str(exc)
    checks["workers"] = workers
    ready = bool(checks["redis"]) and workers > 0
    body = {"status": "ready" if ready else "not ready", "checks": checks}
    code = 200 if ready else 503
    state.ready_cache = (time.monotonic(), code, body)
    return JSONResponse(body, status_code=code)


@router.get(
    "/metrics",
    response_class=Response,
    responses={200: {"content": {"text/plain": {"schema": {"type": "string"}}}}},
    operation_id="get_metrics",
    summary="Prometheus metrics",
)
def metrics(request: Request) -> Response:
    """Requests by route, status and latency; jobs by state; queue depth."""
    return Response(generate_latest(request.app.state.registry), media_type=CONTENT_TYPE_LATEST)
