"""The service's wiring: settings, Redis clients and stores, built once per process."""

from __future__ import annotations

from dataclasses import dataclass

import redis

from services.checkpoint_store import CheckpointStore
from services.job_store import JobStore
from services.keys import Keys
from services.map_store import MapStore
from services.mission_store import MissionStore
from services.policy_store import PolicyStore
from services.settings import ServiceSettings

__all__ = ["ServiceContext", "redis_clients"]


def redis_clients(url: str, timeout_s: float = 2.5) -> tuple[redis.Redis, redis.Redis]:
    """A text client (``decode_responses``) and a bytes client for the same server.

    Every call, and every connection attempt, gives up after ``timeout_s`` [s]: a stopped
    or unreachable Redis turns into a quick 503 instead of a hung request.
    """
    common = {
        "socket_timeout": timeout_s,
        "socket_connect_timeout": timeout_s,
        "health_check_interval": 30,
    }
    text = redis.Redis.from_url(url, decode_responses=True, **common)
    raw = redis.Redis.from_url(url, decode_responses=False, **common)
    return text, raw


@dataclass
class ServiceContext:
    """Everything a use case needs, built from :class:`ServiceSettings`."""

    settings: ServiceSettings
    redis: redis.Redis
    jobs: JobStore
    policies: PolicyStore
    missions: MissionStore
    checkpoints: CheckpointStore
    maps: MapStore

    @classmethod
    def from_settings(cls, settings: ServiceSettings) -> ServiceContext:
        """Connect (lazily: nothing is sent until the first command)."""
        if not settings.redis_url:
            raise ValueError("TCFPP_REDIS_URL is not set")
        text, raw = redis_clients(settings.redis_url, settings.redis_socket_timeout_s)
        keys = Keys(settings.key_prefix)
        return cls(
            settings=settings,
            redis=text,
            jobs=JobStore(
                text,
                keys,
                retention_s=settings.job_retention_s,
                lease_timeout_s=settings.lease_timeout_s,
            ),
            policies=PolicyStore(raw, keys, retention_s=settings.policy_retention_s),
            missions=MissionStore(text, keys, retention_s=settings.mission_retention_s),
            checkpoints=CheckpointStore(raw, keys, retention_s=settings.job_retention_s),
            maps=MapStore(text, keys, retention_s=settings.map_retention_s),
        )

    @property
    def max_attempts(self) -> int:
        """Deliveries allowed for one job: the first plus ``max_redeliveries``."""
        return self.settings.max_redeliveries + 1
