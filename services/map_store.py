"""Imported maps in Redis, per tenant, under a content-addressed id.

A stored map is one Redis hash (``Keys.map``): ``id``, ``tenant``, ``name``,
``created_at`` and ``doc`` (the import's JSON: ``{"map", "obstacles", "source"}``). Its id
is derived from the map's content (``m-`` and 24 hex digits of the SHA-256 of the
canonical ``map`` JSON), so posting the same map twice gives the same id and stores
nothing new, and the id is also the key of the planner's per-map caches. Every change is
one Lua script:

* **put**: the hash (if absent) and the tenant's index entry; the record's lifetime is
  renewed either way.

States::

    (none) ──put──► stored ──put (same content)──► stored (lifetime renewed)
    every record expires ``retention_s`` after its last put

Maps belong to a tenant: another tenant's map is "not found" (the key includes the
tenant, so two tenants posting one map get two records with the same id).
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import redis

from services.errors import NotFound
from services.keys import Keys

__all__ = ["MapRecord", "MapStore", "map_id_of"]

# KEYS: map, tenant_maps; ARGV: member, ttl, field, value, ...
# Returns 1 if stored now, 0 if it was there (its lifetime renewed).
_LUA_PUT = """
local created = 0
if redis.call('EXISTS', KEYS[1]) == 0 then
  redis.call('HSET', KEYS[1], unpack(ARGV, 3))
  created = 1
end
redis.call('ZADD', KEYS[2], 'NX', 0, ARGV[1])
redis.call('EXPIRE', KEYS[1], ARGV[2])
return created
"""


def map_id_of(map_obj: Mapping[str, Any]) -> str:
    """The content-addressed id of a ``problem.map`` object."""
    canon = json.dumps(map_obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return "m-" + hashlib.sha256(canon.encode("utf-8")).hexdigest()[:24]


def _fmt(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


@dataclass(frozen=True)
class MapRecord:
    """One stored map."""

    id: str
    tenant: str
    name: str
    created_at: str
    doc: dict[str, Any]

    @classmethod
    def from_hash(cls, h: Mapping[str, str]) -> MapRecord:
        """From the Redis hash."""
        return cls(
            id=h["id"],
            tenant=h["tenant"],
            name=h.get("name", ""),
            created_at=h.get("created_at", ""),
            doc=json.loads(h["doc"]),
        )

    def summary(self) -> dict[str, Any]:
        """The listing entry (``GET /v1/maps``)."""
        m = self.doc.get("map", {})
        return {
            "id": self.id,
            "name": self.name,
            "created_at": self.created_at,
            "obstacles": len(m.get("obstacles", [])),
            "frame_id": m.get("frame", {}).get("frame_id", "map"),
            "source": self.doc.get("source", {}).get("format"),
        }


class MapStore:
    """Stored maps of all tenants in one Redis database.

    Args:
        client: a ``redis.Redis`` with ``decode_responses=True``.
        keys: key names.
        retention_s: lifetime of a record after its last put [s].
    """

    def __init__(self, client: redis.Redis, keys: Keys, *, retention_s: int) -> None:
        self._r: Any = client
        self._k = keys
        self._retention_s = retention_s
        self._put = client.register_script(_LUA_PUT)

    def put(self, *, tenant: str, name: str, doc: dict[str, Any]) -> tuple[MapRecord, bool]:
        """Store an imported map; ``(record, created)`` (``False``: it was stored already)."""
        map_id = map_id_of(doc["map"])
        now = time.time()
        fields = {
            "id": map_id,
            "tenant": tenant,
            "name": name,
            "created_at": _fmt(now),
            "doc": json.dumps(doc, allow_nan=False),
        }
        flat: list[str] = []
        for k, v in fields.items():
            flat += [k, v]
        created = self._put(
            keys=[self._k.map(tenant, map_id), self._k.tenant_maps(tenant)],
            args=[map_id, self._retention_s, *flat],
        )
        return self.get(map_id, tenant), bool(created)

    def get(self, map_id: str, tenant: str) -> MapRecord:
        """The record.

        Raises:
            NotFound: no such map for this tenant (field ``map_id``).
        """
        h = self._r.hgetall(self._k.map(tenant, map_id))
        if not h or h.get("tenant") != tenant:
            raise NotFound(f"no stored map {map_id!r}", "map_id")
        return MapRecord.from_hash(h)

    def list(self, tenant: str, *, limit: int = 100) -> list[MapRecord]:
        """The tenant's maps (expired ones are dropped from the index as they are met)."""
        out: list[MapRecord] = []
        for member in self._r.zrange(self._k.tenant_maps(tenant), 0, -1):
            h = self._r.hgetall(self._k.map(tenant, member))
            if not h:
                self._r.zrem(self._k.tenant_maps(tenant), member)
                continue
            out.append(MapRecord.from_hash(h))
            if len(out) >= limit:
                break
        return out
