"""Celery tasks and worker hooks. Tasks are thin: an id in, one service call.

Run a worker with ``tcfpp worker`` (or ``celery -A worker.tasks worker``).
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from pathlib import Path
from typing import Any

from celery import signals
from celery.exceptions import SoftTimeLimitExceeded

from services.context import ServiceContext
from services.recovery import requeue_lost_jobs
from services.training import fail_timed_out, run_training_job
from worker.celery_app import TASK_NAME, CeleryDispatcher, make_celery
from worker.settings import WorkerSettings

__all__ = ["app", "train_policy_task"]

_log = logging.getLogger(__name__)

settings = WorkerSettings()
app = make_celery(
    settings,
    worker_concurrency=settings.concurrency,
    worker_max_tasks_per_child=settings.max_tasks_per_child,
)
app.conf.broker_transport_options["unacked_restore_interval"] = settings.unacked_restore_interval_s

_ctx: ServiceContext | None = None
_ctx_pid: int | None = None


def _context() -> ServiceContext:
    """One context per process (a forked pool process must not share sockets)."""
    global _ctx, _ctx_pid
    if _ctx is None or _ctx_pid != os.getpid():
        _ctx = ServiceContext.from_settings(settings)
        _ctx_pid = os.getpid()
    return _ctx


# Set in a pool process when its worker shuts down (SIGUSR2 from the worker's main process;
# billiard keeps SIGUSR1 for the soft time limit): the running job is handed back at once
# instead of holding the shutdown up.
_stopping = threading.Event()
_HAND_BACK_SIGNAL = signal.SIGUSR2


def _on_hand_back_signal(*_: Any) -> None:
    _stopping.set()


@app.task(name=TASK_NAME, acks_late=True, reject_on_worker_lost=True)
def train_policy_task(job_id: str) -> str:
    """Run one delivery of training job ``job_id`` (idempotent: see ``services.training``)."""
    signal.signal(_HAND_BACK_SIGNAL, _on_hand_back_signal)
    ctx = _context()
    return run_training_job(
        ctx,
        job_id,
        time_limit_errors=(SoftTimeLimitExceeded,),
        hand_back=_stopping.is_set,
        dispatcher=CeleryDispatcher(app, ctx.redis),
    )


@signals.task_failure.connect
def _on_hard_time_limit(
    sender: Any = None, task_id: str = "", exception: BaseException | None = None, **kw: Any
) -> None:
    """The pool process was killed at the hard limit: record the failure in the job."""
    from billiard.exceptions import TimeLimitExceeded

    if getattr(sender, "name", None) != TASK_NAME or not isinstance(exception, TimeLimitExceeded):
        return
    args = kw.get("args") or ()
    if args:
        limit = float(exception.args[0]) if exception.args else 0.0
        fail_timed_out(_context(), str(args[0]), limit)


@signals.worker_init.connect
def _preload(**_: Any) -> None:
    """Import torch and the learning code once in the main process, before forking.

    Pool processes then start in milliseconds instead of re-importing torch each time.
    """
    import torch

    torch.set_num_threads(settings.torch_threads)
    # torch imports its compiler stack (torch._dynamo, and sympy with it) lazily, the first
    # time an optimizer is built. A soft time limit that strikes in the middle of that
    # import leaves a half-initialised module behind and breaks every later job of the
    # pool process; importing it here, before forking, means no job ever imports it.
    import torch._dynamo

    import tcfpp_core.learning.callbacks
    import tcfpp_core.learning.pipeline
    import tcfpp_core.learning.rollout
    import tcfpp_core.learning.train  # noqa: F401


@signals.worker_process_init.connect
def _limit_threads(**_: Any) -> None:
    """One torch thread per pool process: pool processes share the machine's cores."""
    import torch

    torch.set_num_threads(settings.torch_threads)
    signal.signal(_HAND_BACK_SIGNAL, _on_hand_back_signal)


def _pool_pids() -> list[int]:
    """The worker main process's children (its pool processes), from ``/proc``."""
    me = os.getpid()
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        # the parent pid is the second field after the parenthesised command name
        if int(stat.rsplit(")", 1)[1].split()[1]) == me:
            out.append(int(entry.name))
    return out


def _reap_once() -> None:
    ctx = _context()
    requeue_lost_jobs(ctx, CeleryDispatcher(app, ctx.redis))


def _reaper_loop(stop: threading.Event) -> None:
    while not stop.wait(settings.reaper_interval_s):
        try:
            _reap_once()
        except Exception:
            _log.warning("lost-job sweep failed", exc_info=True)


_reaper_stop = threading.Event()


@signals.worker_ready.connect
def _start_reaper(**_: Any) -> None:
    """Sweep for lost jobs at start-up and then periodically, in the worker's main process."""
    try:
        _reap_once()
    except Exception:
        _log.warning("lost-job sweep failed", exc_info=True)
    threading.Thread(
        target=_reaper_loop, args=(_reaper_stop,), name="tcfpp-reaper", daemon=True
    ).start()


@signals.worker_shutting_down.connect
def _stop_reaper(**_: Any) -> None:
    """Stop the sweep, and ask the pool processes to hand their running jobs back."""
    _reaper_stop.set()
    for pid in _pool_pids():
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, _HAND_BACK_SIGNAL)
