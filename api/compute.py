"""The edge of the planning lanes: rate limit, run in a lane, answer the JSON bytes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi import Request, Response

from services.compute import ComputePool, Lane, RateLimiter

__all__ = ["run_json"]


async def run_json(
    request: Request, tenant: str, lane: Lane, fn: Callable[..., bytes], *args: Any
) -> Response:
    """Run ``fn(*args)`` (it returns JSON bytes) in ``lane`` for ``tenant``; a 200 answer.

    The task is cancelled, and its process killed, if the client disconnects meanwhile.
    """
    limiter: RateLimiter = request.app.state.rate_limiter
    limiter.take(tenant)
    pool: ComputePool = request.app.state.compute
    body: bytes = await pool.run(
        lane, fn, *args, tenant=tenant, disconnected=request.is_disconnected
    )
    return Response(body, media_type="application/json")
