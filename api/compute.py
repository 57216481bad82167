"""The edge of the planning lanes: rate limit, run in a lane, answer the JSON bytes."""

from __future__ import annotations

import functools
from collections.abc import Callable, Coroutine
from typing import Any, TypeVar

import anyio.from_thread
from fastapi import Request, Response
from starlette.concurrency import run_in_threadpool

from services import maps
from services.compute import Compute, ComputePool, Lane, RateLimiter
from services.context import ServiceContext

__all__ = [
    "bytes_in_lane",
    "in_lanes",
    "planning_lanes",
    "resolve_map_id",
    "run_bytes",
    "run_json",
]

T = TypeVar("T")


async def resolve_map_id(
    ctx: ServiceContext, tenant: str, problem: dict[str, Any]
) -> dict[str, Any]:
    """:func:`services.maps.resolve_map_id` for an async route: a problem that names a
    stored map reads it from Redis in the thread pool, never on the event loop."""
    if problem.get("map_id") is None:
        return maps.resolve_map_id(ctx, tenant=tenant, problem=problem)  # no I/O
    return await run_in_threadpool(maps.resolve_map_id, ctx, tenant=tenant, problem=problem)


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


def planning_lanes(request: Request, tenant: str) -> Compute:
    """A use case's ``compute`` (:data:`services.compute.Compute`): ``fn(*args)`` in this
    API process's light or heavy lane for ``tenant``, cancelled (its process killed) if
    the client disconnects meanwhile. The first call spends one token of the tenant's rate
    limit; a request the use case answers without computing (a replay, a refusal, a 404)
    spends none."""
    limiter: RateLimiter = request.app.state.rate_limiter
    pool: ComputePool = request.app.state.compute
    taken = False

    async def compute(light: bool, fn: Callable[..., Any], *args: Any) -> Any:
        nonlocal taken
        if not taken:
            limiter.take(tenant)
            taken = True
        lane: Lane = "light" if light else "heavy"
        return await pool.run(lane, fn, *args, tenant=tenant, disconnected=request.is_disconnected)

    return compute


def in_lanes(
    request: Request, tenant: str, use_case: Callable[..., Coroutine[Any, Any, T]], /, **kw: Any
) -> T:
    """From a sync route (it runs in the thread pool): ``await use_case(**kw,
    compute=planning_lanes(...))`` on the event loop, and wait for it. A route whose JSON
    form is read from the store stays sync, so its answer is also validated and encoded
    in the thread pool, and only its picture goes through the lanes."""
    return anyio.from_thread.run(
        functools.partial(use_case, **kw, compute=planning_lanes(request, tenant))
    )


def bytes_in_lane(
    request: Request, tenant: str, lane: Lane, fn: Callable[..., bytes], *args: Any
) -> bytes:
    """:func:`run_bytes` from a sync route (a thread of the pool)."""
    return anyio.from_thread.run(run_bytes, request, tenant, lane, fn, *args)
