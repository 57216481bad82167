"""Running a training job (the worker's use case).

:func:`run_training_job` is all a Celery task does: it takes the job's lease
(:meth:`~services.job_store.JobStore.begin_attempt`), runs the core's train-and-plan
pipeline (:func:`~tcfpp_core.learning.pipeline.train_and_plan`: reference path, guide,
training, choice of the plan, tracking), writes progress, honours cancellation, stores
the policy and writes the plan as the job's result.

While the attempt runs a daemon thread renews the lease every ``heartbeat_interval_s``:
the heartbeat stops with the process, which is how a lost worker is told from a slow one.
"""

from __future__ import annotations

import logging
import os
import socket
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from services.context import ServiceContext
from services.policy_store import policy_id_for_job
from tcfpp_core.exceptions import TcfppError

__all__ = ["fail_timed_out", "holder_id", "pipeline_params", "run_training_job"]

_log = logging.getLogger(__name__)


def holder_id() -> str:
    """``host:pid`` of this process, the lease holder's name."""
    return f"{socket.gethostname()}:{os.getpid()}"


def _dead_local_holder(holder: str | None) -> str:
    """``holder`` if it names a process on this host that no longer exists, else ``""``.

    Lets a redelivery after a killed pool process (same machine) start at once instead of
    waiting for the lease to go stale.
    """
    if not holder or ":" not in holder:
        return ""
    host, _, pid_s = holder.rpartition(":")
    if host != socket.gethostname() or not pid_s.isdigit():
        return ""
    pid = int(pid_s)
    if pid == os.getpid():
        return holder  # this very process was restarted into the same pid: not running it
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return holder
    except PermissionError:
        return ""
    return _zombie(pid, holder)


def _zombie(pid: int, holder: str) -> str:
    """A killed child not yet reaped by its parent still answers ``kill(pid, 0)``."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return ""
    return holder if state in ("Z", "X") else ""


class _Attempt:
    """The state shared by the training thread, its callbacks and the heartbeat thread."""

    def __init__(self, ctx: ServiceContext, job_id: str, token: str, deadline: float) -> None:
        self.ctx = ctx
        self.job_id = job_id
        self.token = token
        self.deadline = deadline
        self.cancel = False
        self.lease_lost = False
        self.timed_out = False
        self.last_progress: dict[str, Any] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, name="tcfpp-heartbeat", daemon=True)

    def _apply(self, code: int) -> None:
        if code < 0:
            self.lease_lost = True
        elif code == 1:
            self.cancel = True

    def _beat(self) -> None:
        interval = self.ctx.settings.heartbeat_interval_s
        while not self._stop.wait(interval):
            try:
                self._apply(self.ctx.jobs.heartbeat(self.job_id, self.token))
            except Exception:  # Redis blip: the next beat retries; the lease tolerates it
                _log.warning("heartbeat of %s failed", self.job_id, exc_info=True)

    def __enter__(self) -> _Attempt:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def on_progress(self, progress: Any) -> None:
        data = progress.to_dict()
        data["updated_at"] = time.time()
        self.last_progress = data
        try:
            self._apply(self.ctx.jobs.heartbeat(self.job_id, self.token, data))
        except Exception:
            _log.warning("progress write of %s failed", self.job_id, exc_info=True)

    def should_stop(self) -> bool:
        if time.monotonic() > self.deadline:
            self.timed_out = True
        return self.cancel or self.lease_lost or self.timed_out


def run_training_job(
    ctx: ServiceContext,
    job_id: str,
    *,
    time_limit_errors: tuple[type[BaseException], ...] = (),
) -> str:
    """Run one delivery of a job; returns what happened (for the worker's log).

    ``time_limit_errors``: exceptions that mean the runner's time limit struck (Celery's
    ``SoftTimeLimitExceeded``); the job then fails as ``time_limit``, as it does when its
    own deadline, checked at each progress report, passes.

    ``started`` deliveries end the job ``succeeded``, ``failed`` or ``cancelled``, unless
    the lease was lost meanwhile (another attempt then owns the job). Deliveries that do
    not win the lease return at once: ``busy``, ``cancelled``, ``terminal``, ``missing``,
    ``exhausted`` (the job is failed: too many redeliveries).
    """
    holder = holder_id()
    start = ctx.jobs.begin_attempt(
        job_id,
        holder=holder,
        max_attempts=ctx.max_attempts,
        dead_holder=_dead_local_holder(ctx.jobs.holder_of(job_id)),
    )
    if start.outcome != "started":
        _log.info("job %s not run: %s %s", job_id, start.outcome, start.detail)
        return start.outcome
    rec = ctx.jobs.get(job_id, None)
    deadline = time.monotonic() + rec.time_limit_s
    with _Attempt(ctx, job_id, start.token, deadline) as att:
        try:
            status, result, error = _train_and_store(ctx, rec, att)
        except TcfppError as exc:
            status, result = "failed", None
            error = {"type": type(exc).__name__, "message": exc.message, "field": exc.field}
        except time_limit_errors:
            status, result = "failed", None
            msg = f"the job exceeded its time limit of {rec.time_limit_s:.0f} s"
            error = {"type": "time_limit", "message": msg}
        except Exception as exc:  # the job fails with a reason; the worker lives on
            _log.exception("job %s failed", job_id)
            status, result = "failed", None
            error = {"type": type(exc).__name__, "message": str(exc) or type(exc).__name__}
    if att.lease_lost:
        _log.warning("job %s: lease lost, leaving the job to the newer attempt", job_id)
        return "lease_lost"
    ctx.jobs.finish_attempt(
        job_id,
        rec.tenant,
        start.token,
        status,
        result=result,
        error=error,
        progress=att.last_progress,
    )
    return status


def fail_timed_out(ctx: ServiceContext, job_id: str, limit_s: float) -> bool:
    """Fail a job whose process was killed at its hard time limit (it cannot say so itself)."""
    msg = f"the job was stopped at its hard time limit of {limit_s:.0f} s"
    return ctx.jobs.fail_running(job_id, {"type": "time_limit", "message": msg})


def _train_and_store(
    ctx: ServiceContext, rec: Any, att: _Attempt
) -> tuple[str, dict[str, Any] | None, dict[str, Any] | None]:
    from tcfpp_core.learning.pipeline import TrainingStopped, train_and_plan
    from tcfpp_core.problem import problem_from_dict

    problem = problem_from_dict(rec.problem, max_obstacles=ctx.settings.max_obstacles)
    params, seed = pipeline_params(rec.training)
    with tempfile.TemporaryDirectory(prefix="tcfpp-job-") as tmp:
        try:
            plan = train_and_plan(
                problem,
                params,
                seed=seed,
                out_path=Path(tmp) / "policy.zip",
                progress=att.on_progress,
                should_stop=att.should_stop,
                progress_interval_s=1.0,
            )
        except TrainingStopped as stop:
            att.last_progress = {**stop.progress.to_dict(), "updated_at": time.time()}
            if att.timed_out:
                msg = f"the job exceeded its time limit of {rec.time_limit_s:.0f} s"
                return "failed", None, {"type": "time_limit", "message": msg}
            return "cancelled", None, None
        assert plan.policy_path is not None and plan.progress is not None
        att.last_progress = {**plan.progress.to_dict(), "updated_at": time.time()}
        info = ctx.policies.put(
            policy_id=policy_id_for_job(rec.id),
            tenant=rec.tenant,
            job_id=rec.id,
            data=plan.policy_path.read_bytes(),
            metadata=plan.metadata,
        )
    result = {
        **plan.to_dict(),
        "policy_id": info.id,
        "policy_sha256": info.sha256,
        "policy_size_bytes": info.size_bytes,
    }
    return "succeeded", result, None


def pipeline_params(training: dict[str, Any]) -> tuple[Any, int]:
    """The pipeline settings and seed of a job's ``training`` object (validated at submit):
    the preset ``training.preset`` (default ``fast``) with the job's DQN overrides."""
    from tcfpp_core.learning.presets import DEFAULT_PRESET, preset_params

    options = dict(training)
    seed = int(options.pop("seed", 0))
    preset = options.pop("preset", DEFAULT_PRESET)
    return preset_params(preset, options), seed
