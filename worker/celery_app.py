"""The Celery application: a Redis broker, configured to lose no job.

Settings and why (see ``docs/service.md``):

* ``task_acks_late``: a message is acknowledged when the task ends, not when it starts,
  so a worker that dies mid-training leaves it in Redis to be delivered again;
* ``task_reject_on_worker_lost``: when a pool process is killed (SIGKILL, OOM), its
  message is requeued at once instead of being acknowledged as failed;
* ``worker_prefetch_multiplier=1``: a worker holds one message per pool process; jobs are
  minutes long, so prefetching would only park them behind a busy worker;
* ``visibility_timeout`` above the longest allowed training: an unacknowledged message
  older than this is handed to another worker, which must not happen to a live job;
* soft and hard time limits per message, from the job's budget;
* no result backend: job state lives in our own records (``services.job_store``);
* task events on (``worker_send_task_events``, ``task_send_sent_event``): monitors such as
  Flower see every message sent, received, started, succeeded, failed or retried. Events
  go to their own fanout exchange with a short expiry, nothing waits on them, and job
  progress does not travel as events (it is in the job record).
"""

from __future__ import annotations

from typing import Any

import redis
from celery import Celery

from services.settings import ServiceSettings

__all__ = ["TASK_NAME", "CeleryDispatcher", "make_celery"]

TASK_NAME = "tcfpp.train_policy"
"""Name of the training task (``worker.tasks.train_policy_task``)."""


def make_celery(settings: ServiceSettings, **worker_conf: Any) -> Celery:
    """A Celery app for ``settings`` (the API uses it to publish, workers to consume)."""
    if not settings.redis_url:
        raise ValueError("TCFPP_REDIS_URL is not set")
    app = Celery("tcfpp", broker=settings.redis_url, set_as_current=False)
    app.conf.update(
        broker_connection_retry_on_startup=True,
        broker_transport_options={
            "visibility_timeout": settings.effective_visibility_timeout_s,
            "global_keyprefix": settings.key_prefix + "celery:",
            "socket_timeout": settings.redis_socket_timeout_s,
            "socket_connect_timeout": settings.redis_socket_timeout_s,
            "unacked_restore_throttle": 1,
        },
        broker_pool_limit=4,
        task_default_queue=settings.queue,
        task_routes={TASK_NAME: {"queue": settings.queue}},
        task_serializer="json",
        accept_content=["json"],
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        task_acks_on_failure_or_timeout=True,
        task_ignore_result=True,
        task_track_started=False,
        worker_prefetch_multiplier=1,
        worker_cancel_long_running_tasks_on_connection_loss=True,
        worker_send_task_events=True,
        task_send_sent_event=True,
        event_queue_expires=60.0,
        event_queue_ttl=5.0,
        worker_hijack_root_logger=False,
        worker_redirect_stdouts=False,
        **worker_conf,
    )
    return app


class CeleryDispatcher:
    """:class:`services.dispatch.Dispatcher` over Celery: publishes a job's message, pings the
    workers and counts the messages waiting.

    Args:
        app: the Celery app from :func:`make_celery` (its queue and key prefix say where
            the messages are).
        redis_client: a client of the broker's Redis, for :meth:`queue_depth`.
    """

    def __init__(self, app: Celery, redis_client: redis.Redis) -> None:
        self._app = app
        self._redis = redis_client

    def enqueue(self, job_id: str, *, soft_time_limit_s: float, time_limit_s: float) -> None:
        """Publish ``train_policy_task(job_id)`` with the job's time limits."""
        self._app.send_task(
            TASK_NAME,
            args=[job_id],
            soft_time_limit=soft_time_limit_s,
            time_limit=time_limit_s,
            retry=True,
            retry_policy={"max_retries": 3, "interval_start": 0.2, "interval_step": 0.5},
        )

    def ping(self, timeout_s: float = 1.0) -> int:
        """How many workers answered a ping within ``timeout_s`` [s]."""
        replies = self._app.control.ping(timeout=timeout_s, limit=1)
        return len(replies or [])

    def queue_depth(self) -> int:
        """Messages waiting in the training queue (all priority sub-queues)."""
        conf = self._app.conf
        prefix = conf.broker_transport_options["global_keyprefix"]
        queue = conf.task_default_queue
        sep = "\x06\x16"
        names = [queue] + [f"{queue}{sep}{p}" for p in (3, 6, 9)]
        pipe = self._redis.pipeline(transaction=False)
        for n in names:
            pipe.llen(prefix + n)
        return int(sum(pipe.execute()))
