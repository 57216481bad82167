"""How the service layer and the API hand jobs to the workers, without knowing about Celery."""

from __future__ import annotations

from typing import Protocol

__all__ = ["Dispatcher"]


class Dispatcher(Protocol):
    """The job queue as the service and its edges see it (``worker.celery_app`` implements it
    over Celery and Redis)."""

    def enqueue(self, job_id: str, *, soft_time_limit_s: float, time_limit_s: float) -> None:
        """Publish one message carrying ``job_id``; raises on a broker error.

        Args:
            soft_time_limit_s: the attempt is asked to stop after this long [s].
            time_limit_s: the attempt's process is killed after this long [s].
        """
        ...

    def ping(self, timeout_s: float = 1.0) -> int:
        """How many workers answered a ping within ``timeout_s`` [s]; raises on a broker error."""
        ...

    def queue_depth(self) -> int:
        """Messages waiting in the training queue; raises on a broker error."""
        ...
