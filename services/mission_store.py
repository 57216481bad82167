"""Mission records in Redis: a mission's JSON under a version, changed by compare-and-set.

A mission is one Redis hash (``Keys.mission``): ``id``, ``tenant``, ``version``,
``created_at``, ``updated_at``, ``doc`` (the mission's JSON,
:meth:`tcfpp_core.mission.Mission.to_dict`) and, per leg with a training job,
``job:<leg index>`` (the job's id, or why it could not be submitted). Every change is one
Lua script, so it is atomic whoever makes it (any API process):

* **create**: the hash at version 1 and the tenant's index entry;
* **replace**: the new ``doc`` at ``version + 1``, only if the stored version is the one
  the writer read (compare-and-set), else ``conflict`` and nothing is written;
* **set_job**: a leg's training job (a field of its own: no version, nothing to merge).

Versions::

    (none) ──create──► 1 ──replace(expected=1)──► 2 ──replace(expected=2)──► 3 ...
                       │                           │
                       └──replace(expected≠v): conflict, unchanged
    every record expires ``retention_s`` after its last change

A writer reads the record, computes the new mission from it (planning and simulation take
up to seconds), and writes it with the version it read (:mod:`services.missions`). If
another writer got in first, the write is refused and the writer starts again from the
new record, so two progress reports for one mission never interleave: each stored version
is the one before it with one whole operation applied, in the order of the writes. There
is no lock to leak: a writer that dies mid-way leaves the record as it was.

Missions belong to a tenant: another tenant's mission is "not found".
"""

from __future__ import annotations

import json
import time
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import redis

from services.errors import NotFound
from services.keys import Keys

__all__ = ["MissionRecord", "MissionStore", "new_mission_id"]

# KEYS: mission, tenant_missions; ARGV: member, ttl, field, value, ...
_LUA_CREATE = """
redis.call('HSET', KEYS[1], unpack(ARGV, 3))
redis.call('ZADD', KEYS[2], 0, ARGV[1])
redis.call('EXPIRE', KEYS[1], ARGV[2])
return 1
"""

# KEYS: mission; ARGV: tenant, expected version, doc, now, ttl
# Returns {'ok', new version} | {'conflict', stored version} | {'missing', ''}.
_LUA_REPLACE = """
local h = redis.call('HMGET', KEYS[1], 'tenant', 'version')
if not h[1] or h[1] ~= ARGV[1] then return {'missing', ''} end
if h[2] ~= ARGV[2] then return {'conflict', h[2]} end
local v = tonumber(h[2]) + 1
redis.call('HSET', KEYS[1], 'doc', ARGV[3], 'version', tostring(v), 'updated_at', ARGV[4])
redis.call('EXPIRE', KEYS[1], ARGV[5])
return {'ok', tostring(v)}
"""

# KEYS: mission; ARGV: tenant, field, value. Returns 1 if written, 0 if no such mission.
_LUA_SET_JOB = """
if redis.call('HGET', KEYS[1], 'tenant') ~= ARGV[1] then return 0 end
redis.call('HSET', KEYS[1], ARGV[2], ARGV[3])
return 1
"""


def new_mission_id() -> str:
    """A fresh, unguessable mission id."""
    return "mis_" + uuid.uuid4().hex


def _fmt(t: float) -> str:
    return f"{t:.6f}"


@dataclass(frozen=True)
class MissionRecord:
    """A mission record as read from Redis (times are Unix seconds).

    Attributes:
        jobs: per leg index, ``{"id": job id}`` or ``{"error": {...}}``.
    """

    id: str
    tenant: str
    version: int
    created_at: float
    updated_at: float
    doc: dict[str, Any]
    jobs: dict[int, dict[str, Any]]

    @classmethod
    def from_hash(cls, h: Mapping[str, str]) -> MissionRecord:
        """Parse a Redis hash."""
        jobs = {
            int(k.removeprefix("job:")): json.loads(v) for k, v in h.items() if k.startswith("job:")
        }
        return cls(
            id=h["id"],
            tenant=h["tenant"],
            version=int(h["version"]),
            created_at=float(h["created_at"]),
            updated_at=float(h.get("updated_at") or h["created_at"]),
            doc=json.loads(h["doc"]),
            jobs=jobs,
        )


class MissionStore:
    """Mission records of all tenants in one Redis database.

    Args:
        client: a ``redis.Redis`` with ``decode_responses=True``.
        keys: key names.
        retention_s: lifetime of a record after its last change [s].
    """

    def __init__(self, client: redis.Redis, keys: Keys, *, retention_s: int) -> None:
        # redis-py's stubs type replies as bytes | str; this client decodes to str.
        self._r: Any = client
        self._k = keys
        self._retention_s = retention_s
        self._create = client.register_script(_LUA_CREATE)
        self._replace = client.register_script(_LUA_REPLACE)
        self._set_job = client.register_script(_LUA_SET_JOB)

    def create(self, *, tenant: str, doc: dict[str, Any]) -> MissionRecord:
        """Store a new mission at version 1."""
        mission_id = new_mission_id()
        now = time.time()
        fields = {
            "id": mission_id,
            "tenant": tenant,
            "version": "1",
            "created_at": _fmt(now),
            "updated_at": _fmt(now),
            "doc": json.dumps(doc, allow_nan=False),
        }
        flat: list[str] = []
        for k, v in fields.items():
            flat += [k, v]
        member = f"{int(now * 1e6):017d}:{mission_id}"
        self._create(
            keys=[self._k.mission(mission_id), self._k.tenant_missions(tenant)],
            args=[member, self._retention_s, *flat],
        )
        return self.get(mission_id, tenant)

    def get(self, mission_id: str, tenant: str) -> MissionRecord:
        """The record.

        Raises:
            NotFound: no such mission, or it belongs to another tenant.
        """
        h = self._r.hgetall(self._k.mission(mission_id))
        if not h or h.get("tenant") != tenant:
            raise NotFound(f"no mission {mission_id!r}", "id")
        return MissionRecord.from_hash(h)

    def replace(
        self, mission_id: str, tenant: str, *, expected_version: int, doc: dict[str, Any]
    ) -> int | None:
        """Write ``doc`` if the stored version is ``expected_version``.

        Returns:
            the new version, or ``None`` when another write came first (a conflict).

        Raises:
            NotFound: no such mission for this tenant (e.g. expired meanwhile).
        """
        res = self._replace(
            keys=[self._k.mission(mission_id)],
            args=[
                tenant,
                str(expected_version),
                json.dumps(doc, allow_nan=False),
                _fmt(time.time()),
                self._retention_s,
            ],
        )
        outcome, value = res[0], res[1]
        if outcome == "missing":
            raise NotFound(f"no mission {mission_id!r}", "id")
        if outcome == "conflict":
            return None
        return int(value)

    def set_job(self, mission_id: str, tenant: str, leg: int, value: dict[str, Any]) -> bool:
        """Record a leg's training job (``{"id": ...}`` or ``{"error": ...}``)."""
        return bool(
            self._set_job(
                keys=[self._k.mission(mission_id)],
                args=[tenant, f"job:{leg}", json.dumps(value, allow_nan=False)],
            )
        )
