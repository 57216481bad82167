"""Worker settings (``TCFPP_*`` environment variables)."""

from __future__ import annotations

from pydantic import Field

from services.settings import ServiceSettings

__all__ = ["WorkerSettings"]


class WorkerSettings(ServiceSettings):
    """Settings of a Celery training worker (``tcfpp worker``)."""

    concurrency: int = Field(
        default=1, ge=1, description="Training processes per worker (scale with more workers)."
    )
    torch_threads: int = Field(
        default=1, ge=1, le=64, description="Torch intra-op threads per training process."
    )
    reaper_interval_s: float = Field(
        default=15.0, gt=0, description="Period of the lost-job sweep in each worker [s]."
    )
    unacked_restore_interval_s: int = Field(
        default=10,
        ge=1,
        description="kombu: seconds between sweeps that restore unacknowledged messages "
        "older than the visibility timeout.",
    )
    max_tasks_per_child: int = Field(
        default=50, ge=1, description="Training runs before a pool process is replaced."
    )
