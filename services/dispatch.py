"""How the service layer hands a job to the workers, without knowing about Celery."""

from __future__ import annotations

from typing import Protocol

__all__ = ["Dispatcher"]


class Dispatcher(Protocol):
    """Publishes the message that makes a worker run a job (``worker.celery_app``)."""

    def enqueue(self, job_id: str, *, soft_time_limit_s: float, time_limit_s: float) -> None:
        """Publish one message carrying ``job_id``; raises on a broker error."""
        ...
