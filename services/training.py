"""Running a training job (the worker's use case).

:func:`run_training_job` is all a Celery task does: it takes the job's lease
(:meth:`~services.job_store.JobStore.begin_attempt`), runs the core's train-and-plan
pipeline (:func:`~tcfpp_core.learning.pipeline.train_and_plan`: reference path, guide,
training, choice of the plan, tracking), writes progress, honours cancellation, stores
the policy and writes the plan as the job's result.

While the attempt runs a daemon thread renews the lease every ``heartbeat_interval_s``:
the heartbeat stops with the process, which is how a lost worker is told from a slow one.

The pipeline runs in a child process forked for the attempt. The attempt's own process
keeps the lease, writes progress, stores checkpoints and the policy, and can always stop
the child, whatever it is computing (one update of a million gradient steps never reaches
a callback): SIGTERM first, which the child turns into a cooperative stop at its next
step, then SIGKILL after :data:`KILL_GRACE_S`. That is how a cancellation, the job's
deadline, a lost lease or a graceful stop of the worker reach a running job within a few
seconds. The child uses no Redis connection: it sends progress, checkpoints and its result
to the parent as JSON lines over a pipe, and it dies with its parent (``PR_SET_PDEATHSIG``).

Checkpoints: every ``checkpoint_interval_s`` the child saves the model (and its replay
buffer when it is small); the parent stores the latest in
:class:`~services.checkpoint_store.CheckpointStore` under the attempt's lease. A new attempt
of the job (after a lost worker or a hand-back) resumes from it.

Graceful stop: when :func:`run_training_job`'s ``hand_back`` answers true (the worker is
shutting down), the child is stopped, the job is queued again without counting the
attempt (:meth:`~services.job_store.JobStore.hand_back`) and published again.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import select
import signal
import socket
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from services.context import ServiceContext
from services.dispatch import Dispatcher
from services.errors import QuotaExceeded
from services.policy_store import policy_id_for_job
from tcfpp_core.exceptions import TcfppError

__all__ = ["KILL_GRACE_S", "fail_timed_out", "holder_id", "pipeline_params", "run_training_job"]

_log = logging.getLogger(__name__)

KILL_GRACE_S = 1.5
"""Seconds between the SIGTERM that asks the training process to stop and its SIGKILL."""

_POLL_S = 0.2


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
    """The state shared by the supervising loop and the heartbeat thread."""

    def __init__(
        self,
        ctx: ServiceContext,
        job_id: str,
        token: str,
        deadline: float,
        hand_back: Callable[[], bool],
    ) -> None:
        self.ctx = ctx
        self.job_id = job_id
        self.token = token
        self.deadline = deadline
        self.hand_back = hand_back
        self.cancel = False
        self.lease_lost = False
        self.resumed_from: int | None = None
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

    def on_progress(self, data: dict[str, Any]) -> None:
        data = {**data, "updated_at": time.time()}
        if self.resumed_from is not None:
            data["resumed_from"] = self.resumed_from
        self.last_progress = data
        try:
            self._apply(self.ctx.jobs.heartbeat(self.job_id, self.token, data))
        except Exception:
            _log.warning("progress write of %s failed", self.job_id, exc_info=True)

    def stop_reason(self) -> str | None:
        """Why the training must stop now, if it must: ``lease_lost``, ``cancelled``,
        ``time_limit`` or ``handed_back``."""
        if self.lease_lost:
            return "lease_lost"
        if self.cancel:
            return "cancelled"
        if time.monotonic() > self.deadline:
            return "time_limit"
        if self.hand_back():
            return "handed_back"
        return None


def _never() -> bool:
    return False


def run_training_job(
    ctx: ServiceContext,
    job_id: str,
    *,
    time_limit_errors: tuple[type[BaseException], ...] = (),
    hand_back: Callable[[], bool] = _never,
    dispatcher: Dispatcher | None = None,
) -> str:
    """Run one delivery of a job; returns what happened (for the worker's log).

    ``time_limit_errors``: exceptions that mean the runner's time limit struck (Celery's
    ``SoftTimeLimitExceeded``); the job then fails as ``time_limit``, as it does when its
    own deadline passes. ``hand_back``: polled while the job runs; true (the worker is
    stopping) gives the job back, published again through ``dispatcher`` (without one, the
    reaper publishes it).

    ``started`` deliveries end the job ``succeeded``, ``failed`` or ``cancelled``, or hand
    it back (``handed_back``), unless the lease was lost meanwhile (another attempt then
    owns the job). Deliveries that do not win the lease return at once: ``busy``,
    ``cancelled``, ``terminal``, ``missing``, ``exhausted`` (the job is failed: too many
    redeliveries).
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
    with _Attempt(ctx, job_id, start.token, deadline, hand_back) as att:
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
    if att.lease_lost or status == "lease_lost":
        _log.warning("job %s: lease lost, leaving the job to the newer attempt", job_id)
        return "lease_lost"
    if status == "handed_back":
        return _hand_back(ctx, rec, start.token, dispatcher)
    ctx.jobs.finish_attempt(
        job_id,
        rec.tenant,
        start.token,
        status,
        result=result,
        error=error,
        progress=att.last_progress,
    )
    with contextlib.suppress(Exception):
        ctx.checkpoints.delete(job_id)
    return status


def _hand_back(ctx: ServiceContext, rec: Any, token: str, dispatcher: Dispatcher | None) -> str:
    if not ctx.jobs.hand_back(rec.id, token):
        return "lease_lost"
    _log.info("job %s handed back (the worker is stopping)", rec.id)
    if dispatcher is not None:
        try:
            dispatcher.enqueue(
                rec.id,
                soft_time_limit_s=rec.time_limit_s,
                time_limit_s=rec.time_limit_s + ctx.settings.hard_limit_margin_s,
            )
            ctx.jobs.mark_dispatched(rec.id)
        except Exception:  # left queued and unpublished: the reaper publishes it
            _log.warning("job %s: could not publish it again", rec.id, exc_info=True)
    return "handed_back"


def fail_timed_out(ctx: ServiceContext, job_id: str, limit_s: float) -> bool:
    """Fail a job whose process was killed at its hard time limit (it cannot say so itself)."""
    msg = f"the job was stopped at its hard time limit of {limit_s:.0f} s"
    return ctx.jobs.fail_running(job_id, {"type": "time_limit", "message": msg})


def _train_and_store(
    ctx: ServiceContext, rec: Any, att: _Attempt
) -> tuple[str, dict[str, Any] | None, dict[str, Any] | None]:
    with tempfile.TemporaryDirectory(prefix="tcfpp-job-") as tmp_s:
        tmp = Path(tmp_s)
        resume = _restore_checkpoint(ctx, rec.id, tmp)
        if resume is not None:
            att.resumed_from = resume["timesteps"]
            _log.info("job %s resumes from its checkpoint at %d steps", rec.id, resume["timesteps"])
        outcome, payload, reason = _run_child(ctx, rec, att, tmp, resume)
        if reason == "lease_lost":
            return reason, None, None
        if reason is not None and outcome != "plan":  # a plan that made it in time counts
            if reason == "time_limit":
                msg = f"the job exceeded its time limit of {rec.time_limit_s:.0f} s"
                return "failed", None, {"type": "time_limit", "message": msg}
            return reason, None, None
        if outcome != "plan":
            return "failed", None, payload
        if payload.get("progress") is not None:
            att.on_progress(payload["progress"])
        try:
            info = ctx.policies.put(
                policy_id=policy_id_for_job(rec.id),
                tenant=rec.tenant,
                job_id=rec.id,
                data=Path(payload["policy_path"]).read_bytes(),
                metadata=payload["metadata"],
                quota_bytes=ctx.settings.policy_quota_bytes,
            )
        except QuotaExceeded as exc:
            return "failed", None, {"type": "storage_quota", "message": exc.message}
    result = {
        **payload["result"],
        "policy_id": info.id,
        "policy_sha256": info.sha256,
        "policy_size_bytes": info.size_bytes,
    }
    if att.resumed_from is not None:
        result["resumed_from_timesteps"] = att.resumed_from
    return "succeeded", result, None


def _restore_checkpoint(ctx: ServiceContext, job_id: str, tmp: Path) -> dict[str, Any] | None:
    if ctx.settings.checkpoint_interval_s <= 0:
        return None
    try:
        stored = ctx.checkpoints.get(job_id)
    except Exception:
        _log.warning("job %s: its checkpoint could not be read; starting over", job_id)
        return None
    if stored is None:
        return None
    model = tmp / "resume-model.zip"
    model.write_bytes(stored.model)
    buffer = None
    if stored.buffer is not None:
        buffer = tmp / "resume-buffer.pkl"
        buffer.write_bytes(stored.buffer)
    return {
        "model_path": str(model),
        "buffer_path": str(buffer) if buffer else None,
        "timesteps": stored.timesteps,
    }


def _store_checkpoint(ctx: ServiceContext, att: _Attempt, data: dict[str, Any]) -> None:
    model_path = Path(data["model_path"])
    buffer_path = Path(data["buffer_path"]) if data.get("buffer_path") else None
    try:
        model = model_path.read_bytes()
        buffer = buffer_path.read_bytes() if buffer_path is not None else None
        limit = ctx.settings.max_checkpoint_bytes
        if buffer is not None and len(model) + len(buffer) > limit:
            buffer = None
        if len(model) <= limit:
            ctx.checkpoints.put(att.job_id, att.token, int(data["timesteps"]), model, buffer)
    except Exception:  # a checkpoint is an optimisation: training goes on without it
        _log.warning("job %s: checkpoint not stored", att.job_id, exc_info=True)
    finally:
        model_path.unlink(missing_ok=True)
        if buffer_path is not None:
            buffer_path.unlink(missing_ok=True)


def _run_child(
    ctx: ServiceContext, rec: Any, att: _Attempt, tmp: Path, resume: dict[str, Any] | None
) -> tuple[str, dict[str, Any], str | None]:
    """Fork the training process and supervise it until it exits.

    Returns ``(outcome, payload, stop_reason)``: the child's last message (``plan``,
    ``stopped``, ``error``; ``died`` if it sent none) and why the parent stopped it, if it did.
    """
    args = {
        "problem": rec.problem,
        "training": rec.training,
        "max_obstacles": ctx.settings.max_obstacles,
        "tmp": str(tmp),
        "resume": resume,
        "checkpoint_interval_s": ctx.settings.checkpoint_interval_s,
        "max_checkpoint_bytes": ctx.settings.max_checkpoint_bytes,
    }
    rfd, wfd = os.pipe()
    parent = os.getpid()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child; its coverage is not collected
        os.close(rfd)
        _child_main(wfd, parent, args)
    os.close(wfd)
    outcome, payload = "died", {}
    reason: str | None = None
    term_at: float | None = None
    buf = b""
    status = 0
    reaped = False
    try:
        while True:
            ready, _, _ = select.select([rfd], [], [], _POLL_S)
            if ready:
                chunk = os.read(rfd, 1 << 16)
                if not chunk:
                    _, status = os.waitpid(pid, 0)
                    reaped = True
                    break
                buf += chunk
                *lines, buf = buf.split(b"\n")
                for line in lines:
                    kind, data = next(iter(json.loads(line).items()))
                    if kind == "progress":
                        att.on_progress(data)
                    elif kind == "checkpoint":
                        _store_checkpoint(ctx, att, data)
                    else:
                        outcome, payload = kind, data
            if reason is None:
                reason = att.stop_reason()
                if reason is not None:
                    _log.info("job %s: stopping its training process (%s)", rec.id, reason)
                    term_at = time.monotonic()
                    with contextlib.suppress(ProcessLookupError):
                        os.kill(pid, signal.SIGTERM)
            elif term_at is not None and time.monotonic() - term_at > KILL_GRACE_S:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                term_at = None
    finally:
        if not reaped:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(pid, 0)
        os.close(rfd)
    if reason is None and outcome == "died":
        how = (
            f"was killed by signal {os.WTERMSIG(status)}"
            if os.WIFSIGNALED(status)
            else f"exited with code {os.WEXITSTATUS(status)}"
        )
        payload = {
            "type": "training_process_died",
            "message": f"the training process {how} (out of memory?)",
        }
        outcome = "error"
    if outcome == "stopped" and payload:
        att.on_progress(payload)
    return outcome, payload, reason


def _set_parent_death_signal(parent: int) -> None:
    """Linux: the kernel SIGKILLs this process when its parent dies."""
    import ctypes
    import ctypes.util

    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _child_main(wfd: int, parent: int, args: dict[str, Any]) -> None:  # pragma: no cover
    """The training process: run the pipeline, send what happens, exit without clean-up."""
    code = 0
    try:
        _set_parent_death_signal(parent)
        stop = threading.Event()
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGUSR1, signal.SIG_IGN)
        signal.signal(signal.SIGUSR2, signal.SIG_IGN)
        out = os.fdopen(wfd, "w", encoding="utf-8")

        def send(kind: str, data: Any) -> None:
            out.write(json.dumps({kind: data}) + "\n")
            out.flush()

        send(*_child_train(args, stop, send))
        out.close()
    except BaseException:
        code = 1
    finally:
        os._exit(code)


def _child_train(
    args: dict[str, Any], stop: threading.Event, send: Callable[[str, Any], None]
) -> tuple[str, Any]:  # pragma: no cover - runs in the child
    from tcfpp_core.learning.callbacks import Checkpoint
    from tcfpp_core.learning.pipeline import TrainingStopped, train_and_plan
    from tcfpp_core.problem import problem_from_dict

    tmp = Path(args["tmp"])

    def on_checkpoint(c: Checkpoint) -> None:
        send(
            "checkpoint",
            {
                "model_path": str(c.model_path),
                "buffer_path": str(c.buffer_path) if c.buffer_path else None,
                "timesteps": c.timesteps,
            },
        )

    resume = args["resume"]
    checkpointing: dict[str, Any] = {}
    if args["checkpoint_interval_s"] > 0:
        checkpointing = {
            "checkpoint_dir": tmp / "checkpoints",
            "checkpoint_interval_s": args["checkpoint_interval_s"],
            "on_checkpoint": on_checkpoint,
            "max_checkpoint_buffer_bytes": args["max_checkpoint_bytes"],
        }
    if resume is not None:
        bp = resume["buffer_path"]
        checkpointing["resume_from"] = Checkpoint(
            Path(resume["model_path"]), Path(bp) if bp else None, int(resume["timesteps"])
        )
    try:
        problem = problem_from_dict(args["problem"], max_obstacles=args["max_obstacles"])
        params, seed = pipeline_params(args["training"])
        plan = train_and_plan(
            problem,
            params,
            seed=seed,
            out_path=tmp / "policy.zip",
            progress=lambda p: send("progress", p.to_dict()),
            should_stop=stop.is_set,
            progress_interval_s=1.0,
            checkpointing=checkpointing,
        )
    except TrainingStopped as stopped:
        return "stopped", stopped.progress.to_dict()
    except TcfppError as exc:
        return "error", {"type": type(exc).__name__, "message": exc.message, "field": exc.field}
    except Exception as exc:
        _log.exception("training failed")
        return "error", {"type": type(exc).__name__, "message": str(exc) or type(exc).__name__}
    assert plan.policy_path is not None and plan.progress is not None
    return "plan", {
        "result": plan.to_dict(),
        "metadata": plan.metadata,
        "policy_path": str(plan.policy_path),
        "progress": plan.progress.to_dict(),
    }


def pipeline_params(training: dict[str, Any]) -> tuple[Any, int]:
    """The pipeline settings and seed of a job's ``training`` object (validated at submit):
    the preset ``training.preset`` (default ``fast``) with the job's DQN overrides."""
    from tcfpp_core.learning.presets import DEFAULT_PRESET, preset_params

    options = dict(training)
    seed = int(options.pop("seed", 0))
    preset = options.pop("preset", DEFAULT_PRESET)
    return preset_params(preset, options), seed
