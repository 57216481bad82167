"""Trained policies in Redis: the stable-baselines3 zip, its sha256 and metadata.

Policies are written only by our workers, from zips they produced themselves, and are
only ever loaded from here: the API accepts no uploaded zip, since loading one unpickles
it (stable-baselines3 zips hold pickled objects). Before a stored zip is loaded its sha256
is checked against the one recorded when it was written.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from typing import Any

import redis

from services.errors import NotFound
from services.keys import Keys

__all__ = ["PolicyInfo", "PolicyStore", "policy_id_for_job"]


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

    def put(
        self, *, policy_id: str, tenant: str, job_id: str, data: bytes, metadata: dict[str, Any]
    ) -> PolicyInfo:
        """Store a policy zip (overwriting one of the same id) and return its description."""
        digest = hashlib.sha256(data).hexdigest()
        now = time.time()
        key = self._k.policy(policy_id)
        pipe = self._r.pipeline(transaction=True)
        pipe.delete(key)
        pipe.hset(
            key,
            mapping={
                "id": policy_id,
                "tenant": tenant,
                "job_id": job_id,
                "sha256": digest,
                "size_bytes": str(len(data)),
                "created_at": f"{now:.6f}",
                "metadata": json.dumps(metadata, allow_nan=False),
                "zip": data,
            },
        )
        pipe.expire(key, self._retention_s)
        pipe.execute()
        return PolicyInfo(policy_id, tenant, job_id, digest, len(data), now, metadata)

    def info(self, policy_id: str, tenant: str | None) -> PolicyInfo:
        """The description; ``tenant=None`` reads any tenant's.

        Raises:
            NotFound: no such policy, or another tenant's.
        """
        fields = ["id", "tenant", "job_id", "sha256", "size_bytes", "created_at", "metadata"]
        raw = self._r.hmget(self._k.policy(policy_id), fields)
        if raw[0] is None:
            raise NotFound(f"no policy {policy_id!r}", "id")
        vals = [v.decode("utf-8") for v in raw]
        if tenant is not None and vals[1] != tenant:
            raise NotFound(f"no policy {policy_id!r}", "id")
        return PolicyInfo(
            id=vals[0],
            tenant=vals[1],
            job_id=vals[2],
            sha256=vals[3],
            size_bytes=int(vals[4]),
            created_at=float(vals[5]),
            metadata=json.loads(vals[6]),
        )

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
