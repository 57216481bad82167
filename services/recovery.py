"""Recovering lost jobs: publish again the jobs whose worker or message was lost.

A job is lost when it is running with a stale lease (its worker died without the message
being redelivered) or queued but never published (the API died between recording and
publishing it); :meth:`services.job_store.JobStore.lost_jobs` finds both. Publishing one
again is safe: a delivery only runs if it wins ``begin_attempt``, so a duplicate message
does nothing. The workers run this sweep periodically (``worker.tasks``).
"""

from __future__ import annotations

import logging

from services.context import ServiceContext
from services.dispatch import Dispatcher

__all__ = ["requeue_lost_jobs"]

_log = logging.getLogger(__name__)


def requeue_lost_jobs(
    ctx: ServiceContext, dispatcher: Dispatcher, *, undispatched_after_s: float = 60.0
) -> list[str]:
    """Publish every lost job again, with its time limits, and mark it published.

    Args:
        undispatched_after_s: a queued job never published counts as lost this long [s]
            after it was recorded.

    Returns:
        The ids published again, in the order published.

    Raises:
        Whatever the broker or Redis raise; the jobs published before stay published.
    """
    out: list[str] = []
    for job_id in ctx.jobs.lost_jobs(undispatched_after_s=undispatched_after_s):
        rec = ctx.jobs.get(job_id, None)
        _log.warning("job %s lost its worker or message; publishing it again", job_id)
        dispatcher.enqueue(
            job_id,
            soft_time_limit_s=rec.time_limit_s,
            time_limit_s=rec.time_limit_s + ctx.settings.hard_limit_margin_s,
        )
        ctx.jobs.mark_dispatched(job_id)
        out.append(job_id)
    return out
