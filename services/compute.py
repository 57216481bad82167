"""CPU-bound work outside the request threads: two lanes of worker processes.

The planning searches and the simulator are pure-Python and numba CPU work. Run in the
API's own process, one of them holds the interpreter for seconds, and every other request
of that process, light ones and ``/healthz`` included, waits behind it. Here each task
runs in a worker process of a ``pebble.ProcessPool`` (chosen over
``concurrent.futures.ProcessPoolExecutor`` because its per-task timeout and ``cancel()``
of a *running* task terminate that worker and start a fresh one, so a runaway task never
keeps a core):

* **two lanes**: ``light`` (small reference-path problems) and ``heavy`` (evaluations,
  large problems). The heavy lane's processes run at a lower scheduling priority
  (``nice``), so while both lanes have work the kernel gives the light lane the CPU first
  and a stream of heavy requests delays light ones only a little;
* **bounded queues**: a lane accepts at most ``workers + queue`` tasks at once, and the
  next one gets :class:`~services.errors.Overloaded` (503 with ``Retry-After``) at once
  instead of waiting in an unbounded backlog;
* **per-tenant share** of the heavy lane: one tenant may hold at most
  ``max_heavy_per_tenant`` of its slots (429), so one caller cannot fill it for others;
* **a kill timeout** per task (the in-core deadline comes first; this is the backstop
  for code without one), reported as :class:`~tcfpp_core.exceptions.TooComplex`;
* **cancellation**: :meth:`ComputePool.run` takes a ``disconnected`` probe and cancels
  the task (killing its process if it is running) when the client has gone.

The lanes are started on first use, so an application built and never asked to plan
(most tests, the CLI's own commands) starts no process.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import math
import multiprocessing
import os
import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any, Literal

from services.errors import Overloaded, RateLimited, Unavailable
from tcfpp_core.exceptions import TooComplex

__all__ = ["Compute", "ComputePool", "Lane", "LaneConfig", "RateLimiter"]

Lane = Literal["light", "heavy"]

Compute = Callable[..., Awaitable[Any]]
"""``await compute(light, fn, *args)``: ``fn(*args)`` run for a request, in the light lane
if ``light`` else the heavy one (the API passes its :class:`ComputePool`'s lanes); ``fn``
is a module-level function of picklable arguments. A use case that plans takes one, so
its CPU work runs where the caller decides, never on the thread that answers requests."""

_POLL_S = 0.2
"""How often a waiting request looks whether its client is still there [s]."""

_PRELOAD = ["services.planning", "tcfpp_core.homotopy.reference", "tcfpp_core.sim.evaluate"]
"""Modules the fork server imports once, so that a replacement worker starts warm."""


@dataclass(frozen=True)
class LaneConfig:
    """One lane.

    Attributes:
        workers: worker processes.
        queue: tasks accepted beyond those running; past ``workers + queue``, 503.
        nice: scheduling niceness added to the worker processes (0: as the API).
    """

    workers: int
    queue: int
    nice: int = 0


def _init_worker(nice: int) -> None:
    if nice:
        with contextlib.suppress(OSError):
            os.nice(nice)


def _noop() -> None:
    return None


class _LaneState:
    def __init__(self, name: Lane, cfg: LaneConfig) -> None:
        self.name = name
        self.cfg = cfg
        self.in_flight = 0
        self.per_tenant: dict[str, int] = {}
        self.pool: Any = None


class ComputePool:
    """The two lanes of one API process.

    Args:
        light: the light lane.
        heavy: the heavy lane.
        task_timeout_s: a task still running after this long is killed [s].
        max_heavy_per_tenant: heavy-lane slots (running or queued) one tenant may hold.
    """

    def __init__(
        self,
        *,
        light: LaneConfig,
        heavy: LaneConfig,
        task_timeout_s: float,
        max_heavy_per_tenant: int,
    ) -> None:
        self.task_timeout_s = task_timeout_s
        self.max_heavy_per_tenant = max_heavy_per_tenant
        self._lanes: dict[Lane, _LaneState] = {
            "light": _LaneState("light", light),
            "heavy": _LaneState("heavy", heavy),
        }
        self._lock = threading.Lock()

    def _pool(self, lane: _LaneState) -> Any:
        if lane.pool is None:
            import pebble

            ctx = multiprocessing.get_context("forkserver")
            with contextlib.suppress(ValueError, RuntimeError):
                ctx.set_forkserver_preload(_PRELOAD)
            lane.pool = pebble.ProcessPool(
                max_workers=lane.cfg.workers,
                initializer=_init_worker,
                initargs=(lane.cfg.nice,),
                context=ctx,
            )
        return lane.pool

    def _admit(self, lane: _LaneState, tenant: str) -> None:
        with self._lock:
            if lane.in_flight >= lane.cfg.workers + lane.cfg.queue:
                raise Overloaded(
                    f"the {lane.name} planning lane is full "
                    f"({lane.in_flight} tasks running or queued); retry shortly",
                    retry_after_s=1 if lane.name == "light" else 5,
                )
            held = lane.per_tenant.get(tenant, 0)
            if lane.name == "heavy" and held >= self.max_heavy_per_tenant:
                raise RateLimited(
                    f"at most {self.max_heavy_per_tenant} heavy computations per caller "
                    "may be running or queued at once",
                    retry_after_s=5,
                )
            lane.in_flight += 1
            lane.per_tenant[tenant] = held + 1

    def _release(self, lane: _LaneState, tenant: str) -> None:
        with self._lock:
            lane.in_flight -= 1
            left = lane.per_tenant.get(tenant, 1) - 1
            if left > 0:
                lane.per_tenant[tenant] = left
            else:
                lane.per_tenant.pop(tenant, None)

    def warm(self) -> None:
        """Start every lane's processes now (without waiting for them), so that the first
        requests do not pay for their start."""
        for state in self._lanes.values():
            pool = self._pool(state)
            for _ in range(state.cfg.workers):
                pool.schedule(_noop)

    def in_flight(self, lane: Lane) -> int:
        """Tasks of ``lane`` running or queued now."""
        with self._lock:
            return self._lanes[lane].in_flight

    async def run(
        self,
        lane: Lane,
        fn: Callable[..., Any],
        *args: Any,
        tenant: str,
        disconnected: Callable[[], Awaitable[bool]] | None = None,
    ) -> Any:
        """``fn(*args)`` in a worker process of ``lane``; its return value.

        Raises:
            Overloaded: the lane is full (503).
            RateLimited: the tenant holds its share of the heavy lane (429).
            TooComplex: the task ran past the kill timeout (``limit="task_timeout_s"``).
            Unavailable: the worker process died (out of memory, a crash), or the
                client went away (nobody reads that answer).
            Exception: whatever ``fn`` raised (the core's typed errors pickle whole).
        """
        state = self._lanes[lane]
        self._admit(state, tenant)
        try:
            future = self._pool(state).schedule(fn, args=args, timeout=self.task_timeout_s)
            waiter = asyncio.wrap_future(future)
            while True:
                done, _ = await asyncio.wait({waiter}, timeout=_POLL_S)
                if done:
                    break
                if disconnected is not None and await disconnected():
                    future.cancel()  # pebble: terminates the worker if the task runs
                    waiter.cancel()
                    raise Unavailable("the client closed the connection")
            try:
                return waiter.result()
            except concurrent.futures.TimeoutError:
                raise TooComplex(
                    f"the computation was stopped after {self.task_timeout_s:g} s "
                    "(limit task_timeout_s)",
                    limit="task_timeout_s",
                ) from None
            except concurrent.futures.CancelledError:
                raise Unavailable("the computation was cancelled") from None
            except Exception as exc:
                if type(exc).__name__ == "ProcessExpired":
                    raise Unavailable(
                        "the planning process died (out of memory?); retry later"
                    ) from None
                raise
        finally:
            self._release(state, tenant)

    def close(self) -> None:
        """Stop the worker processes (running tasks are killed); a later task starts new
        ones (an ASGI test client runs the application's shutdown after each use)."""
        with self._lock:
            pools = [s.pool for s in self._lanes.values() if s.pool is not None]
            for s in self._lanes.values():
                s.pool = None
        for p in pools:
            p.stop()
            with contextlib.suppress(Exception):
                p.join(timeout=5)


class RateLimiter:
    """A token bucket per tenant: ``rate`` requests per second, bursts of ``burst``.

    Written here rather than taken from a library: the buckets live in the API process
    (no Redis round trip on the hot path), and the whole algorithm is the six lines of
    :meth:`take`.
    """

    def __init__(self, rate: float, burst: int) -> None:
        self.rate = float(rate)
        self.burst = float(burst)
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def take(self, tenant: str) -> None:
        """Spend one token of ``tenant``'s bucket, or raise :class:`RateLimited`."""
        now = time.monotonic()
        with self._lock:
            tokens, last = self._buckets.get(tenant, (self.burst, now))
            tokens = min(self.burst, tokens + (now - last) * self.rate)
            if tokens < 1.0:
                self._buckets[tenant] = (tokens, now)
                wait = max(1, math.ceil((1.0 - tokens) / self.rate))
                raise RateLimited(
                    f"more than {self.rate:g} requests per second from this caller",
                    retry_after_s=wait,
                )
            self._buckets[tenant] = (tokens - 1.0, now)
            if len(self._buckets) > 100_000:  # forget idle tenants (full buckets)
                full = [t for t, (n, _) in self._buckets.items() if n >= self.burst - 1]
                for t in full:
                    del self._buckets[t]
