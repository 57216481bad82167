"""Trained policies in Redis: the stable-baselines3 zip, its sha256 and metadata.

Policies are written only by our workers, from zips they produced themselves, and are
only ever loaded from here: the API accepts no uploaded zip, since loading one unpickles
it (stable-baselines3 zips hold pickled objects). Before a stored zip is loaded its sha256
is checked against the one recorded when it was written.

Quota: each tenant's stored bytes are counted in a hash (policy id -> size) beside a
sorted set of its policy ids scored by expiry time; expired entries are pruned by the
same Lua script that checks and writes, so the count follows the policies' own TTLs.
A write that would take the tenant past its quota raises
:class:`~services.errors.QuotaExceeded` and stores nothing.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from typing import Any

import redis

from services.errors import NotFound, QuotaExceeded
from services.keys import Keys

__all__ = ["PolicyInfo", "PolicyStore", "policy_id_for_job"]


# Drop the tenant's expired entries and return its stored bytes.
# KEYS: tenant_policies, tenant_policy_bytes; ARGV: now
_LUA_PRUNE = """
local function prune(zset, sizes, now)
  local gone = redis.call('ZRANGEBYSCORE', zset, '-inf', now)
  for _, id in ipairs(gone) do redis.call('HDEL', sizes, id) end
  if #gone > 0 then redis.call('ZREMRANGEBYSCORE', zset, '-inf', now) end
  local used = 0
  for _, v in ipairs(redis.call('HVALS', sizes)) do used = used + tonumber(v) end
  return used
end
"""

_LUA_USED = _LUA_PRUNE + "return prune(KEYS[1], KEYS[2], ARGV[1])\n"

# KEYS: policy, tenant_policies, tenant_policy_bytes
# ARGV: now, expires_at, ttl, quota (0 = none), size, policy_id, field, value, ...
# Returns {1, used after} or {0, used now} when the quota would be exceeded.
_LUA_PUT = (
    _LUA_PRUNE
    + """
local used = prune(KEYS[2], KEYS[3], ARGV[1])
local old = tonumber(redis.call('HGET', KEYS[3], ARGV[6]) or '0')
local after = used - old + tonumber(ARGV[5])
local quota = tonumber(ARGV[4])
if quota > 0 and after > quota then return {0, used} end
redis.call('DEL', KEYS[1])
redis.call('HSET', KEYS[1], unpack(ARGV, 7))
redis.call('EXPIRE', KEYS[1], ARGV[3])
redis.call('ZADD', KEYS[2], ARGV[2], ARGV[6])
redis.call('HSET', KEYS[3], ARGV[6], ARGV[5])
redis.call('EXPIRE', KEYS[2], ARGV[3])
redis.call('EXPIRE', KEYS[3], ARGV[3])
return {1, after}
"""
)

# KEYS: policy, tenant_policies, tenant_policy_bytes; ARGV: tenant, policy_id
_LUA_DELETE = """
if redis.call('HGET', KEYS[1], 'tenant') ~= ARGV[1] then return 0 end
redis.call('DEL', KEYS[1])
redis.call('ZREM', KEYS[2], ARGV[2])
redis.call('HDEL', KEYS[3], ARGV[2])
return 1
"""


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


def policy_id_for_job(job_id: str) -> str:
    """The policy id of a job's result: one per job, so a re-run overwrites, never duplicates."""
    return "pol_" + job_id.removeprefix("job_")


@dataclass(frozen=True)
class PolicyInfo:
    """A stored policy's description (without the bytes)."""

    id: str
    tenant: str
    job_id: str
    sha256: str
    size_bytes: int
    created_at: float
    metadata: dict[str, Any]


class PolicyStore:
    """Policies of all tenants; bytes are kept as-is (``decode_responses=False`` client)."""

    def __init__(self, client: redis.Redis, keys: Keys, *, retention_s: int) -> None:
        # redis-py's stubs type replies as bytes | str; this client returns bytes.
        self._r: Any = client
        self._k = keys
        self._retention_s = retention_s
        self._used = client.register_script(_LUA_USED)
        self._put = client.register_script(_LUA_PUT)
        self._delete = client.register_script(_LUA_DELETE)

    def used_bytes(self, tenant: str) -> int:
        """Bytes of the tenant's stored, unexpired policies."""
        keys = [self._k.tenant_policies(tenant), self._k.tenant_policy_bytes(tenant)]
        return int(self._used(keys=keys, args=[f"{time.time():.6f}"]))

    def check_quota(self, tenant: str, extra_bytes: int, quota_bytes: int) -> None:
        """Raise :class:`QuotaExceeded` unless ``extra_bytes`` more fit in the quota
        (``quota_bytes`` 0: no quota)."""
        if quota_bytes <= 0:
            return
        used = self.used_bytes(tenant)
        if used + extra_bytes > quota_bytes:
            raise QuotaExceeded(
                f"the caller stores {_mib(used)} of policies and this job's policy may take "
                f"{_mib(extra_bytes)}; the quota is {_mib(quota_bytes)}. Delete policies "
                "(DELETE /v1/policies/{id}) or wait for them to expire",
                used_bytes=used,
                quota_bytes=quota_bytes,
            )

    def put(
        self,
        *,
        policy_id: str,
        tenant: str,
        job_id: str,
        data: bytes,
        metadata: dict[str, Any],
        quota_bytes: int = 0,
    ) -> PolicyInfo:
        """Store a policy zip (overwriting one of the same id) and return its description.

        Raises:
            QuotaExceeded: the tenant would hold more than ``quota_bytes`` (0: no quota);
                nothing is stored.
        """
        digest = hashlib.sha256(data).hexdigest()
        now = time.time()
        fields: dict[str, Any] = {
            "id": policy_id,
            "tenant": tenant,
            "job_id": job_id,
            "sha256": digest,
            "size_bytes": str(len(data)),
            "created_at": f"{now:.6f}",
            "metadata": json.dumps(metadata, allow_nan=False),
            "zip": data,
        }
        flat: list[Any] = []
        for k, v in fields.items():
            flat += [k, v]
        ok, used = self._put(
            keys=[
                self._k.policy(policy_id),
                self._k.tenant_policies(tenant),
                self._k.tenant_policy_bytes(tenant),
            ],
            args=[
                f"{now:.6f}",
                f"{now + self._retention_s:.6f}",
                self._retention_s,
                quota_bytes,
                len(data),
                policy_id,
                *flat,
            ],
        )
        if not int(ok):
            raise QuotaExceeded(
                f"the caller stores {_mib(int(used))} of policies; this one of "
                f"{_mib(len(data))} would exceed the quota of {_mib(quota_bytes)}",
                used_bytes=int(used),
                quota_bytes=quota_bytes,
            )
        return PolicyInfo(policy_id, tenant, job_id, digest, len(data), now, metadata)

    def delete(self, policy_id: str, tenant: str) -> None:
        """Delete one of the tenant's policies (its bytes leave the quota).

        Raises:
            NotFound: no such policy, or another tenant's.
        """
        keys = [
            self._k.policy(policy_id),
            self._k.tenant_policies(tenant),
            self._k.tenant_policy_bytes(tenant),
        ]
        if not self._delete(keys=keys, args=[tenant, policy_id]):
            raise NotFound(f"no policy {policy_id!r}", "id")

    def info(self, policy_id: str, tenant: str | None) -> PolicyInfo:
        """The description; ``tenant=None`` reads any tenant's.

        Raises:
            NotFound: no such policy, or another tenant's.
        """
        info = _info(self._r.hmget(self._k.policy(policy_id), _INFO_FIELDS), tenant)
        if info is None:
            raise NotFound(f"no policy {policy_id!r}", "id")
        return info

    def data(self, policy_id: str, tenant: str | None) -> tuple[PolicyInfo, bytes]:
        """The description and the zip bytes, checked against the stored sha256.

        Raises:
            NotFound: no such policy, or another tenant's.
            RuntimeError: the bytes do not match their sha256 (corrupted store).
        """
        info = self.info(policy_id, tenant)
        blob = self._r.hget(self._k.policy(policy_id), "zip")
        if blob is None:
            raise NotFound(f"no policy {policy_id!r}", "id")
        data = bytes(blob)
        if hashlib.sha256(data).hexdigest() != info.sha256:
            raise RuntimeError(f"policy {policy_id} does not match its sha256")
        return info, data

    def page(
        self, tenant: str, *, limit: int, after: tuple[float, str] | None
    ) -> tuple[list[PolicyInfo], tuple[float, str] | None]:
        """The tenant's unexpired policies, newest first: by expiry time (the last write
        plus the retention), ties by id, descending.

        Args:
            limit: policies per page.
            after: ``(expiry, id)`` of the last policy of the previous page (from the page
                token), or ``None`` for the first page.

        Returns:
            ``(infos, next_after)``; ``next_after`` is ``None`` on the last page.
        """
        key = self._k.tenant_policies(tenant)
        top = repr(after[0]) if after else "+inf"
        floor = f"({time.time():.6f}"  # expired entries are not listed (the quota prunes them)
        out: list[PolicyInfo] = []
        last: tuple[float, str] | None = None
        batch, offset = limit + 10, 0  # a little more than a page: ties, deleted entries
        while True:
            rows = self._r.zrevrangebyscore(
                key, top, floor, start=offset, num=batch, withscores=True
            )
            ids = [m.decode("ascii") for m, _ in rows]
            pipe = self._r.pipeline(transaction=False)
            for pid in ids:
                pipe.hmget(self._k.policy(pid), _INFO_FIELDS)
            for pid, (_, score), raw in zip(ids, rows, pipe.execute(), strict=True):
                if after is not None and score == after[0] and pid >= after[1]:
                    continue  # the previous page's share of a tie
                info = _info(raw, tenant)
                if info is None:  # deleted or expired since the index was read
                    continue
                if len(out) == limit:
                    return out, last  # there is at least one more
                out.append(info)
                last = (float(score), pid)
            if len(rows) < batch:
                return out, None
            offset += batch


_INFO_FIELDS = ["id", "tenant", "job_id", "sha256", "size_bytes", "created_at", "metadata"]


def _info(raw: list[Any], tenant: str | None) -> PolicyInfo | None:
    """A policy's description from its ``HMGET`` of :data:`_INFO_FIELDS`; ``None`` when it
    is gone or (``tenant`` given) another tenant's."""
    if raw[0] is None:
        return None
    vals = [v.decode("utf-8") for v in raw]
    if tenant is not None and vals[1] != tenant:
        return None
    return PolicyInfo(
        id=vals[0],
        tenant=vals[1],
        job_id=vals[2],
        sha256=vals[3],
        size_bytes=int(vals[4]),
        created_at=float(vals[5]),
        metadata=json.loads(vals[6]),
    )
