"""The edge of the planning lanes: rate limit, run in a lane, answer the JSON bytes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from fastapi import Request, Response

from services.compute import ComputePool, Lane, RateLimiter

__all__ = ["run_bytes", "run_json"]


async def run_bytes(
    request: Request, tenant: str, lane: Lane, fn: Callable[..., bytes], *args: Any
) -> bytes:
    """Run ``fn(*args)`` (it returns bytes) in ``lane`` for ``tenant``; its bytes.

    The task is cancelled, and its process killed, if the client disconnects meanwhile.
    """
    limiter: RateLimiter = request.app.state.rate_limiter
    limiter.take(tenant)
    pool: ComputePool = request.app.state.compute
    body: bytes = await pool.run(
        lane, fn, *args, tenant=tenant, disconnected=request.is_disconnected
    )
    return body


async def run_json(
    request: Request, tenant: str, lane: Lane, fn: Callable[..., bytes], *args: Any
) -> Response:
    """:func:`run_bytes` of a function that returns JSON bytes; a 200 answer."""
    body = await run_bytes(request, tenant, lane, fn, *args)
    return Response(body, media_type="application/json")
