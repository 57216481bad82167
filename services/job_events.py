"""A training job's live events: what ``GET /v1/training-jobs/{id}/events`` streams.

The job record (``services.job_store``) is the one source of truth; this module watches it
with an *asyncio* Redis client, so a watcher costs one coroutine and one small ``HMGET``
per poll, not a thread. Writers are untouched: the worker already writes progress at
least every ``progress_interval_s`` (1 s) through its lease-guarded heartbeat, so polling
at half that interval misses no report that a client could have seen.

Events, in order::

    state     {"id", "status", "attempts", "cancel_requested"}   on every status change
    progress  the job's ``progress`` object                      when it changes
    result    the whole job view (``status``, ``result``, ``error``, ...), then the end

The first events describe the job as it is when the stream opens (a ``state`` and, if
there is one, a ``progress``), so a client that connects late sees the same shape. A job
that is already finished yields its ``result`` at once. A record that disappears while
watched (expired) ends the stream with ``gone``.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncGenerator
from dataclasses import dataclass
from typing import Any

import redis.asyncio as aioredis

from services.errors import NotFound
from services.job_store import TERMINAL_STATES, JobRecord
from services.jobs import job_view
from services.keys import Keys

__all__ = ["JobEvent", "async_redis", "job_events"]

_WATCHED = ("tenant", "status", "attempts", "cancel_requested", "progress")


@dataclass(frozen=True)
class JobEvent:
    """One event: its name (``state``, ``progress``, ``result``, ``gone``) and JSON data."""

    event: str
    data: dict[str, Any]


def async_redis(url: str) -> aioredis.Redis:
    """An asyncio client (``decode_responses``) for ``url``; it connects on first use."""
    return aioredis.Redis.from_url(
        url, decode_responses=True, socket_timeout=10.0, socket_connect_timeout=5.0
    )


async def _read(client: Any, keys: Keys, job_id: str) -> dict[str, str | None]:
    values = await client.hmget(keys.job(job_id), list(_WATCHED))
    return dict(zip(_WATCHED, values, strict=True))


async def job_events(
    client: aioredis.Redis,
    keys: Keys,
    *,
    tenant: str,
    job_id: str,
    poll_interval_s: float = 0.5,
) -> AsyncGenerator[JobEvent, None]:
    """The events of job ``job_id`` until it finishes (see the module docstring).

    The job is looked up before the first event, so an unknown id (or another tenant's
    job) raises ``NotFound`` from the first ``__anext__``, before anything is sent.

    Args:
        client: an asyncio Redis client with ``decode_responses=True``.
        keys: the store's key names.
        tenant: the caller's tenant; another tenant's job is "not found".
        job_id: the job.
        poll_interval_s: time between two reads of the record [s].
    """
    c: Any = client  # redis-py's stubs type replies as bytes | str; this client decodes
    now = await _read(c, keys, job_id)
    if now["status"] is None or now["tenant"] != tenant:
        raise NotFound(f"no training job {job_id!r}", "id")
    status: str | None = None
    progress: str | None = None
    while True:
        if now["status"] is None:
            yield JobEvent("gone", {"id": job_id, "detail": "the job record has expired"})
            return
        if now["status"] != status:
            status = now["status"]
            yield JobEvent(
                "state",
                {
                    "id": job_id,
                    "status": status,
                    "attempts": int(now["attempts"] or 0),
                    "cancel_requested": now["cancel_requested"] == "1",
                },
            )
        if now["progress"] and now["progress"] != progress:
            progress = now["progress"]
            yield JobEvent("progress", json.loads(progress))
        if status in TERMINAL_STATES:
            h = await c.hgetall(keys.job(job_id))
            if h:
                yield JobEvent("result", job_view(JobRecord.from_hash(h)))
            else:
                yield JobEvent("gone", {"id": job_id, "detail": "the job record has expired"})
            return
        await asyncio.sleep(poll_interval_s)
        now = await _read(c, keys, job_id)
