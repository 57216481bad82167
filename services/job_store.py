"""Job records in Redis: the state machine of a training job.

A job is one Redis hash (``Keys.job``), written only through the Lua scripts below so that
every transition is atomic, whoever runs it (the API, any worker, the reaper). Records do
not depend on Celery's result backend: Celery carries only the job id.

State machine::

    queued ──► running ──► succeeded | failed | cancelled
     ▲ │          ▲  │
     │ │          └──┘  (worker lost: the same job is started again, attempts + 1)
     │ └──► cancelled   (a queued job cancelled never runs)
     └──────── running  (handed back by a worker that stops gracefully: attempts - 1)

A running job holds a *lease*: a random token, the holder (``host:pid``) and a heartbeat
time renewed every ``heartbeat_interval_s`` by the attempt. A new delivery of the job's
message may start a new attempt only if the lease is stale (heartbeat older than
``lease_timeout_s``, or the holder process is known dead); writes of progress and results
carry the token, so a zombie attempt cannot overwrite a newer one. Finished records expire
after ``job_retention_s``.
"""

from __future__ import annotations

import json
import time
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import redis

from services.errors import IdempotencyMismatch, NotFound, QueueFull
from services.keys import Keys

__all__ = [
    "ACTIVE_STATES",
    "JOB_STATES",
    "TERMINAL_STATES",
    "AttemptStart",
    "JobRecord",
    "JobStore",
    "new_job_id",
]

JobStatus = Literal["queued", "running", "succeeded", "failed", "cancelled"]
JOB_STATES: tuple[JobStatus, ...] = ("queued", "running", "succeeded", "failed", "cancelled")
ACTIVE_STATES: frozenset[str] = frozenset({"queued", "running"})
TERMINAL_STATES: frozenset[str] = frozenset({"succeeded", "failed", "cancelled"})

_JSON_FIELDS = ("problem", "training", "reference", "progress", "result", "error")

# Terminal bookkeeping shared by the scripts: leave the active sets, count, expire.
_LUA_FINISH = """
local function finish(job, tenant_active, active, stats, id, to, now, ttl)
  redis.call('HSET', job, 'status', to, 'updated_at', now, 'finished_at', now)
  redis.call('HDEL', job, 'lease')
  redis.call('SREM', tenant_active, id)
  redis.call('ZREM', active, id)
  redis.call('HINCRBY', stats, to, 1)
  if tonumber(ttl) > 0 then redis.call('EXPIRE', job, ttl) end
end
"""

# KEYS: idem, job, tenant_jobs, tenant_active, active
# ARGV: has_idem, body_hash, job_id, index_member, limit, idem_ttl, now, field, value, ...
_LUA_CREATE = """
if ARGV[1] == '1' then
  local existing = redis.call('GET', KEYS[1])
  if existing then return {'existing', existing} end
end
local limit = tonumber(ARGV[5])
if limit > 0 and redis.call('SCARD', KEYS[4]) >= limit then return {'full', ''} end
redis.call('HSET', KEYS[2], unpack(ARGV, 8))
redis.call('ZADD', KEYS[3], 0, ARGV[4])
redis.call('SADD', KEYS[4], ARGV[3])
redis.call('ZADD', KEYS[5], ARGV[7], ARGV[3])
if ARGV[1] == '1' then
  redis.call('SET', KEYS[1], ARGV[2] .. ' ' .. ARGV[3], 'EX', ARGV[6])
end
return {'created', ARGV[3]}
"""

# KEYS: job, tenant_active, active, stats
# ARGV: id, token, holder, now, stale_before, max_attempts, ttl, dead_holder, exhausted_error
_LUA_BEGIN = (
    _LUA_FINISH
    + """
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return {'missing', ''} end
if st ~= 'queued' and st ~= 'running' then return {'terminal', st} end
if redis.call('HGET', KEYS[1], 'cancel_requested') == '1' then
  finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], 'cancelled', ARGV[4], ARGV[7])
  return {'cancelled', ''}
end
if st == 'running' then
  local hb = tonumber(redis.call('HGET', KEYS[1], 'heartbeat_at') or '0')
  local holder = redis.call('HGET', KEYS[1], 'holder') or ''
  if hb >= tonumber(ARGV[5]) and (ARGV[8] == '' or holder ~= ARGV[8]) then
    return {'busy', holder}
  end
end
local attempts = redis.call('HINCRBY', KEYS[1], 'attempts', 1)
if attempts > tonumber(ARGV[6]) then
  redis.call('HSET', KEYS[1], 'error', ARGV[9])
  finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], 'failed', ARGV[4], ARGV[7])
  return {'exhausted', tostring(attempts)}
end
redis.call('HSET', KEYS[1], 'status', 'running', 'lease', ARGV[2], 'holder', ARGV[3],
           'heartbeat_at', ARGV[4], 'updated_at', ARGV[4], 'attempt_started_at', ARGV[4])
redis.call('HSETNX', KEYS[1], 'started_at', ARGV[4])
return {'started', tostring(attempts)}
"""
)

# KEYS: job; ARGV: token, now, progress_json ('' = heartbeat only)
# Returns -1 if the lease is lost, else the cancel flag (0 or 1).
_LUA_HEARTBEAT = """
if redis.call('HGET', KEYS[1], 'lease') ~= ARGV[1] then return -1 end
redis.call('HSET', KEYS[1], 'heartbeat_at', ARGV[2])
if ARGV[3] ~= '' then redis.call('HSET', KEYS[1], 'progress', ARGV[3], 'updated_at', ARGV[2]) end
if redis.call('HGET', KEYS[1], 'cancel_requested') == '1' then return 1 end
return 0
"""

# KEYS: job; ARGV: token, now. A running attempt gives its job back (graceful stop): the
# job is queued again, the attempt does not count, and it is marked not yet published.
_LUA_HAND_BACK = """
if redis.call('HGET', KEYS[1], 'lease') ~= ARGV[1] then return 0 end
if redis.call('HGET', KEYS[1], 'status') ~= 'running' then return 0 end
redis.call('HSET', KEYS[1], 'status', 'queued', 'updated_at', ARGV[2])
redis.call('HINCRBY', KEYS[1], 'attempts', -1)
redis.call('HINCRBY', KEYS[1], 'handbacks', 1)
redis.call('HDEL', KEYS[1], 'lease', 'dispatched_at')
return 1
"""

# KEYS: job, tenant_active, active, stats; ARGV: id, token, to, now, ttl, field, value, ...
_LUA_FINISH_ATTEMPT = (
    _LUA_FINISH
    + """
if redis.call('HGET', KEYS[1], 'lease') ~= ARGV[2] then return 0 end
if redis.call('HGET', KEYS[1], 'status') ~= 'running' then return 0 end
if #ARGV > 5 then redis.call('HSET', KEYS[1], unpack(ARGV, 6)) end
finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], ARGV[3], ARGV[4], ARGV[5])
return 1
"""
)

# KEYS: job, tenant_active, active, stats; ARGV: id, now, ttl
_LUA_CANCEL = (
    _LUA_FINISH
    + """
local st = redis.call('HGET', KEYS[1], 'status')
if not st then return 'missing' end
if st == 'queued' then
  redis.call('HSET', KEYS[1], 'cancel_requested', '1')
  finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], 'cancelled', ARGV[2], ARGV[3])
  return 'cancelled'
end
if st == 'running' then
  redis.call('HSET', KEYS[1], 'cancel_requested', '1', 'updated_at', ARGV[2])
  return 'requested'
end
return st
"""
)

# KEYS: job, tenant_active, active, stats; ARGV: id, now, ttl, error_json
# Fails a job that has not started (its message could not be published).
_LUA_FAIL_QUEUED = (
    _LUA_FINISH
    + """
if redis.call('HGET', KEYS[1], 'status') ~= 'queued' then return 0 end
redis.call('HSET', KEYS[1], 'error', ARGV[4])
finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], 'failed', ARGV[2], ARGV[3])
return 1
"""
)

# KEYS: job, tenant_active, active, stats; ARGV: id, now, ttl, error_json
# Fails a running job whatever its lease (its process was killed at its hard time limit).
_LUA_FAIL_RUNNING = (
    _LUA_FINISH
    + """
if redis.call('HGET', KEYS[1], 'status') ~= 'running' then return 0 end
redis.call('HSET', KEYS[1], 'error', ARGV[4])
finish(KEYS[1], KEYS[2], KEYS[3], KEYS[4], ARGV[1], 'failed', ARGV[2], ARGV[3])
return 1
"""
)

# KEYS: job; ARGV: now, stale_before. Marks a lost running job for re-dispatch, once per
# lost heartbeat: returns 1 if the caller should publish the job's message again.
_LUA_REAP = """
if redis.call('HGET', KEYS[1], 'status') ~= 'running' then return 0 end
local hb = tonumber(redis.call('HGET', KEYS[1], 'heartbeat_at') or '0')
if hb >= tonumber(ARGV[2]) then return 0 end
local reaped = tonumber(redis.call('HGET', KEYS[1], 'reaped_at') or '0')
if reaped > hb then return 0 end
redis.call('HSET', KEYS[1], 'reaped_at', ARGV[1])
return 1
"""


def new_job_id() -> str:
    """A fresh, unguessable job id."""
    return "job_" + uuid.uuid4().hex


def _now() -> float:
    return time.time()


def _fmt(t: float) -> str:
    return f"{t:.6f}"


@dataclass(frozen=True)
class JobRecord:
    """A job record as read from Redis (times are Unix seconds)."""

    id: str
    tenant: str
    status: str
    created_at: float
    updated_at: float
    started_at: float | None
    finished_at: float | None
    attempts: int
    cancel_requested: bool
    heartbeat_at: float | None
    holder: str | None
    problem: dict[str, Any]
    training: dict[str, Any]
    reference: dict[str, Any] | None
    progress: dict[str, Any] | None
    result: dict[str, Any] | None
    error: dict[str, Any] | None
    time_limit_s: float
    handbacks: int = 0

    @property
    def redeliveries(self) -> int:
        """Times the job was started again after its worker was lost."""
        return max(0, self.attempts - 1)

    @classmethod
    def from_hash(cls, h: Mapping[str, str]) -> JobRecord:
        """Parse a Redis hash."""

        def opt_float(name: str) -> float | None:
            v = h.get(name)
            return float(v) if v not in (None, "") else None

        decoded: dict[str, Any] = {}
        for name in _JSON_FIELDS:
            raw = h.get(name)
            decoded[name] = json.loads(raw) if raw else None
        return cls(
            id=h["id"],
            tenant=h["tenant"],
            status=h["status"],
            created_at=float(h["created_at"]),
            updated_at=float(h.get("updated_at") or h["created_at"]),
            started_at=opt_float("started_at"),
            finished_at=opt_float("finished_at"),
            attempts=int(h.get("attempts") or 0),
            cancel_requested=h.get("cancel_requested") == "1",
            heartbeat_at=opt_float("heartbeat_at"),
            holder=h.get("holder") or None,
            problem=decoded["problem"] or {},
            training=decoded["training"] or {},
            reference=decoded["reference"],
            progress=decoded["progress"],
            result=decoded["result"],
            error=decoded["error"],
            time_limit_s=float(h.get("time_limit_s") or 0.0),
            handbacks=int(h.get("handbacks") or 0),
        )


@dataclass(frozen=True)
class AttemptStart:
    """What :meth:`JobStore.begin_attempt` decided.

    ``outcome``: ``started`` (run it, holding ``token``), ``busy`` (another live attempt
    holds the lease: drop this delivery), ``cancelled`` (was cancelled before starting),
    ``terminal`` (already finished), ``exhausted`` (too many attempts: failed now),
    ``missing`` (no such record, e.g. expired).
    """

    outcome: str
    attempt: int = 0
    token: str = ""
    detail: str = ""


def _queue_full(max_active: int) -> QueueFull:
    return QueueFull(
        f"at most {max_active} unfinished jobs per caller; wait for one to finish",
        retry_after_s=30,
    )


class JobStore:
    """Job records of all tenants in one Redis database.

    Args:
        client: a ``redis.Redis`` with ``decode_responses=True``.
        keys: key names.
        retention_s: lifetime of a finished record [s].
        lease_timeout_s: heartbeat age after which a running attempt is taken as lost [s].
    """

    def __init__(
        self, client: redis.Redis, keys: Keys, *, retention_s: int, lease_timeout_s: float
    ) -> None:
        # redis-py's stubs type replies as bytes | str; this client decodes to str.
        self._r: Any = client
        self._k = keys
        self._retention_s = retention_s
        self._lease_timeout_s = lease_timeout_s
        self._create = client.register_script(_LUA_CREATE)
        self._begin = client.register_script(_LUA_BEGIN)
        self._heartbeat = client.register_script(_LUA_HEARTBEAT)
        self._finish = client.register_script(_LUA_FINISH_ATTEMPT)
        self._cancel = client.register_script(_LUA_CANCEL)
        self._fail_queued = client.register_script(_LUA_FAIL_QUEUED)
        self._reap = client.register_script(_LUA_REAP)
        self._fail_running = client.register_script(_LUA_FAIL_RUNNING)
        self._hand_back = client.register_script(_LUA_HAND_BACK)

    # -- creation ------------------------------------------------------------------------

    def create(
        self,
        *,
        tenant: str,
        problem: dict[str, Any],
        training: dict[str, Any],
        reference: dict[str, Any],
        time_limit_s: float,
        idempotency_key_hash: str | None,
        body_hash: str,
        max_active: int,
    ) -> tuple[JobRecord, bool]:
        """Create a queued job, or return the one an Idempotency-Key already names.

        Returns:
            ``(record, created)``; ``created`` is false for an idempotent replay.

        Raises:
            IdempotencyMismatch: the key was used with another body.
            QueueFull: the tenant already has ``max_active`` unfinished jobs.
        """
        job_id = new_job_id()
        now = _now()
        created_us = int(now * 1e6)
        fields: dict[str, str] = {
            "id": job_id,
            "tenant": tenant,
            "status": "queued",
            "created_at": _fmt(now),
            "updated_at": _fmt(now),
            "attempts": "0",
            "cancel_requested": "0",
            "problem": json.dumps(problem, allow_nan=False),
            "training": json.dumps(training, allow_nan=False),
            "reference": json.dumps(reference, allow_nan=False),
            "time_limit_s": f"{time_limit_s:.3f}",
            "index_member": f"{created_us:017d}:{job_id}",
        }
        flat: list[str] = []
        for k, v in fields.items():
            flat += [k, v]
        idem_key = self._k.idempotency(tenant, idempotency_key_hash or "-")
        res = self._create(
            keys=[
                idem_key,
                self._k.job(job_id),
                self._k.tenant_jobs(tenant),
                self._k.tenant_active(tenant),
                self._k.active,
            ],
            args=[
                "1" if idempotency_key_hash else "0",
                body_hash,
                job_id,
                fields["index_member"],
                max_active,
                self._retention_s,
                _fmt(now),
                *flat,
            ],
        )
        outcome, value = res[0], res[1]
        if outcome == "full":
            raise _queue_full(max_active)
        if outcome == "existing":
            stored_hash, existing_id = value.split(" ", 1)
            if stored_hash != body_hash:
                raise IdempotencyMismatch(
                    "this Idempotency-Key was already used with a different request body",
                    "Idempotency-Key",
                )
            record = self.get(existing_id, tenant)
            return record, False
        return self.get(job_id, tenant), True

    def check_room(self, tenant: str, max_active: int) -> None:
        """Raise :class:`QueueFull` if ``tenant`` already has ``max_active`` unfinished
        jobs (0: no limit). A cheap look before costly work; :meth:`create` checks again,
        atomically, when it writes."""
        if max_active > 0 and int(self._r.scard(self._k.tenant_active(tenant))) >= max_active:
            raise _queue_full(max_active)

    def idempotency_lookup(self, tenant: str, key_hash: str) -> tuple[str, str] | None:
        """``(body sha256, job id)`` recorded for a tenant's Idempotency-Key, if any."""
        v: str | None = self._r.get(self._k.idempotency(tenant, key_hash))
        if not v:
            return None
        body, job_id = v.split(" ", 1)
        return body, job_id

    def mark_dispatched(self, job_id: str) -> None:
        """Record that the job's message was published."""
        self._r.hset(self._k.job(job_id), "dispatched_at", _fmt(_now()))

    def fail_undispatched(
        self, job_id: str, tenant: str, message: str, idempotency_key_hash: str | None
    ) -> None:
        """Fail a queued job whose message could not be published.

        Its Idempotency-Key is released, so that the client's retry creates a new job
        rather than being handed the failed one.
        """
        err = json.dumps({"type": "dispatch_failed", "message": message})
        self._fail_queued(
            keys=self._finish_keys(job_id, tenant),
            args=[job_id, _fmt(_now()), self._retention_s, err],
        )
        if idempotency_key_hash:
            self._r.delete(self._k.idempotency(tenant, idempotency_key_hash))

    def fail_running(self, job_id: str, error: dict[str, Any]) -> bool:
        """Fail a running job regardless of its lease (its process was killed)."""
        tenant = self._r.hget(self._k.job(job_id), "tenant")
        if tenant is None:
            return False
        return bool(
            self._fail_running(
                keys=self._finish_keys(job_id, tenant),
                args=[job_id, _fmt(_now()), self._retention_s, json.dumps(error)],
            )
        )

    # -- reading -------------------------------------------------------------------------

    def get(self, job_id: str, tenant: str | None) -> JobRecord:
        """The record; ``tenant=None`` reads any tenant's (workers).

        Raises:
            NotFound: no such job, or it belongs to another tenant.
        """
        h = self._r.hgetall(self._k.job(job_id))
        if not h or (tenant is not None and h.get("tenant") != tenant):
            raise NotFound(f"no training job {job_id!r}", "id")
        return JobRecord.from_hash(h)

    def page(
        self, tenant: str, *, status: str | None, limit: int, after: str | None
    ) -> tuple[list[JobRecord], str | None]:
        """The tenant's jobs, newest first, optionally of one status.

        Args:
            after: the index member of the last job of the previous page (from the page
                token), or ``None`` for the first page.

        Returns:
            ``(records, next_after)``; ``next_after`` is ``None`` on the last page.
        """
        key = self._k.tenant_jobs(tenant)
        out: list[JobRecord] = []
        cursor = f"({after}" if after else "+"
        batch = max(limit * 2, 50)
        last_member: str | None = None
        while len(out) < limit:
            members: list[str] = self._r.zrevrangebylex(key, cursor, "-", start=0, num=batch)
            if not members:
                return out, None
            pipe = self._r.pipeline(transaction=False)
            for m in members:
                pipe.hgetall(self._k.job(m.split(":", 1)[1]))
            hashes = pipe.execute()
            expired = []
            for m, h in zip(members, hashes, strict=True):
                if not h:
                    expired.append(m)
                    continue
                if status is None or h.get("status") == status:
                    out.append(JobRecord.from_hash(h))
                    last_member = m
                    if len(out) == limit:
                        break
            if expired:  # finished records past their retention: drop them from the index
                self._r.zrem(key, *expired)
            cursor = f"({members[-1]}"
            if len(members) < batch and len(out) < limit:
                return out, None
        # There may be more: the next page starts after the last job returned.
        return out, last_member

    def count_by_state(self) -> dict[str, int]:
        """Unfinished jobs by state now, finished ones cumulatively (for /metrics)."""
        counts: dict[str, int] = {s: 0 for s in JOB_STATES}
        ids: list[str] = self._r.zrange(self._k.active, 0, -1)
        if ids:
            pipe = self._r.pipeline(transaction=False)
            for i in ids:
                pipe.hget(self._k.job(i), "status")
            for st in pipe.execute():
                if st in ACTIVE_STATES:
                    counts[st] += 1
        for st, n in (self._r.hgetall(self._k.stats) or {}).items():
            if st in TERMINAL_STATES:
                counts[st] = int(n)
        return counts

    # -- the worker's side ---------------------------------------------------------------

    def begin_attempt(
        self, job_id: str, *, holder: str, max_attempts: int, dead_holder: str = ""
    ) -> AttemptStart:
        """Atomically decide whether this delivery of the job runs, and take the lease."""
        h = self._r.hmget(self._k.job(job_id), ["tenant"])
        tenant = h[0]
        if tenant is None:
            return AttemptStart("missing")
        token = uuid.uuid4().hex
        now = _now()
        err = json.dumps(
            {
                "type": "worker_lost",
                "message": f"the job's worker was lost {max_attempts} times "
                f"(at most {max_attempts - 1} redeliveries); giving up",
            }
        )
        res = self._begin(
            keys=self._finish_keys(job_id, tenant),
            args=[
                job_id,
                token,
                holder,
                _fmt(now),
                _fmt(now - self._lease_timeout_s),
                max_attempts,
                self._retention_s,
                dead_holder,
                err,
            ],
        )
        outcome, detail = res[0], res[1]
        if outcome == "started":
            return AttemptStart("started", attempt=int(detail), token=token)
        if outcome == "exhausted":
            return AttemptStart("exhausted", attempt=int(detail))
        return AttemptStart(outcome, detail=detail)

    def holder_of(self, job_id: str) -> str | None:
        """``host:pid`` of the attempt holding the lease (or that last held it)."""
        v: str | None = self._r.hget(self._k.job(job_id), "holder")
        return v

    def heartbeat(self, job_id: str, token: str, progress: dict[str, Any] | None = None) -> int:
        """Renew the lease (and write progress). Returns -1 lease lost, 1 cancel asked, 0 ok."""
        payload = json.dumps(progress, allow_nan=False) if progress is not None else ""
        return int(self._heartbeat(keys=[self._k.job(job_id)], args=[token, _fmt(_now()), payload]))

    def finish_attempt(
        self,
        job_id: str,
        tenant: str,
        token: str,
        status: str,
        *,
        result: dict[str, Any] | None = None,
        error: dict[str, Any] | None = None,
        progress: dict[str, Any] | None = None,
    ) -> bool:
        """End the attempt holding ``token`` in a terminal state; false if the lease was lost."""
        assert status in TERMINAL_STATES
        extra: list[str] = []
        for name, value in (("result", result), ("error", error), ("progress", progress)):
            if value is not None:
                extra += [name, json.dumps(value, allow_nan=False)]
        ok = self._finish(
            keys=self._finish_keys(job_id, tenant),
            args=[job_id, token, status, _fmt(_now()), self._retention_s, *extra],
        )
        return bool(ok)

    def hand_back(self, job_id: str, token: str) -> bool:
        """Queue the job again from the attempt holding ``token``, without counting the
        attempt (a graceful stop, not a lost worker). The caller publishes it again; if it
        cannot, the job is a queued job never published, which the reaper publishes."""
        return bool(self._hand_back(keys=[self._k.job(job_id)], args=[token, _fmt(_now())]))

    def cancel(self, job_id: str, tenant: str) -> JobRecord:
        """Cancel: a queued job ends ``cancelled`` now; a running one is asked to stop.

        Raises:
            NotFound: no such job for this tenant.
        """
        self.get(job_id, tenant)
        self._cancel(
            keys=self._finish_keys(job_id, tenant), args=[job_id, _fmt(_now()), self._retention_s]
        )
        return self.get(job_id, tenant)

    # -- the reaper ----------------------------------------------------------------------

    def lost_jobs(self, *, undispatched_after_s: float = 60.0) -> list[str]:
        """Jobs to publish again: running with a stale lease, or queued but never published.

        Each lost running job is returned once per lost heartbeat (``reaped_at``), so
        several reapers do not flood the queue; duplicates are harmless anyway, since a
        delivery only runs if it wins :meth:`begin_attempt`.
        """
        now = _now()
        out: list[str] = []
        ids: list[str] = self._r.zrange(self._k.active, 0, -1)
        for job_id in ids:
            st, created, dispatched = self._r.hmget(
                self._k.job(job_id), ["status", "created_at", "dispatched_at"]
            )
            if st == "queued":
                if not dispatched and created and now - float(created) > undispatched_after_s:
                    out.append(job_id)
            elif st == "running":
                stale_before = now - self._lease_timeout_s
                if self._reap(keys=[self._k.job(job_id)], args=[_fmt(now), _fmt(stale_before)]):
                    out.append(job_id)
            elif st is None:
                self._r.zrem(self._k.active, job_id)
        return out

    def _finish_keys(self, job_id: str, tenant: str) -> list[str]:
        return [
            self._k.job(job_id),
            self._k.tenant_active(tenant),
            self._k.active,
            self._k.stats,
        ]
