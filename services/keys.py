"""Redis key names of the stores, in one place.

Every key starts with the configured prefix, so several deployments (or test sessions)
can share one Redis server. Celery/kombu's own keys get the same prefix through kombu's
``global_keyprefix`` transport option (``worker/celery_app.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Keys"]


@dataclass(frozen=True)
class Keys:
    """Key names under ``prefix``."""

    prefix: str

    def job(self, job_id: str) -> str:
        """Hash: one job record."""
        return f"{self.prefix}job:{job_id}"

    def tenant_jobs(self, tenant: str) -> str:
        """Sorted set (all scores 0, ordered by member): ``<created_us>:<job id>``."""
        return f"{self.prefix}tenant:{tenant}:jobs"

    def tenant_active(self, tenant: str) -> str:
        """Set: the tenant's unfinished (queued or running) job ids (the queue limit)."""
        return f"{self.prefix}tenant:{tenant}:active"

    @property
    def active(self) -> str:
        """Sorted set: every unfinished job id, scored by creation time (the reaper's list)."""
        return f"{self.prefix}jobs:active"

    @property
    def stats(self) -> str:
        """Hash: how many jobs ended in each terminal state (cumulative)."""
        return f"{self.prefix}stats:jobs"

    def idempotency(self, tenant: str, key_hash: str) -> str:
        """String: ``<body sha256> <job id>`` for an Idempotency-Key of a tenant."""
        return f"{self.prefix}idem:{tenant}:{key_hash}"

    def map(self, tenant: str, map_id: str) -> str:
        """Hash: one stored map of a tenant (its import JSON, name, creation time)."""
        return f"{self.prefix}tenant:{tenant}:map:{map_id}"

    def tenant_maps(self, tenant: str) -> str:
        """Sorted set (all scores 0): the tenant's map ids."""
        return f"{self.prefix}tenant:{tenant}:maps"

    def mission(self, mission_id: str) -> str:
        """Hash: one mission record (its JSON, version and tenant; a leg's training job)."""
        return f"{self.prefix}mission:{mission_id}"

    def tenant_missions(self, tenant: str) -> str:
        """Sorted set (all scores 0, ordered by member): ``<created_us>:<mission id>``."""
        return f"{self.prefix}tenant:{tenant}:missions"

    def policy(self, policy_id: str) -> str:
        """Hash: one stored policy (zip bytes, sha256, metadata)."""
        return f"{self.prefix}policy:{policy_id}"

    def tenant_policies(self, tenant: str) -> str:
        """Sorted set: the tenant's policy ids, scored by expiry time (the quota's list)."""
        return f"{self.prefix}tenant:{tenant}:policies"

    def tenant_policy_bytes(self, tenant: str) -> str:
        """Hash: policy id -> size in bytes, of the tenant's stored policies (the quota)."""
        return f"{self.prefix}tenant:{tenant}:policy-bytes"

    def checkpoint(self, job_id: str) -> str:
        """Hash: a running job's latest training checkpoint (zip bytes, timesteps, lease)."""
        return f"{self.prefix}checkpoint:{job_id}"
