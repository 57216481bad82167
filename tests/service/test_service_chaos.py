"""Chaos in embedded mode: a real ``tcfpp serve`` (private Redis, worker, API) under attack.

The worker is killed, Redis is killed, Redis is frozen, and ``serve`` itself is stopped
and started again, each in the middle of a training job. Throughout, a prober thread asks
``/healthz`` and the job; afterwards every answer must have come within a few seconds,
none may be a 500, the jobs must finish (resuming from their checkpoints) and no job or
policy may be lost.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import httpx
import pytest
import redis
from service_helpers import ROOT, TEST_TIMINGS, TINY_PROBLEM, free_port, tiny_training

pytestmark = pytest.mark.service

CHAOS_TIMINGS = {**TEST_TIMINGS, "TCFPP_CHECKPOINT_INTERVAL_S": "1"}
PROBE_LIMIT_S = 4.0
"""Longest any probe may take: the Redis timeout is 2.5 s, then a 503."""
API_PEAK_RSS_BYTES = 1024 * 1024 * 1024
"""Peak resident memory allowed to the API process through the chaos (VmHWM)."""


def _children(pid: int) -> dict[int, str]:
    """Direct children of ``pid``: pid -> command line."""
    out: dict[int, str] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out[int(entry.name)] = cmd
    return out


@dataclass
class Serve:
    """One ``tcfpp serve`` on a data directory, which can be stopped and started again."""

    data: Path
    log: Path
    port: int = 0
    proc: subprocess.Popen[bytes] | None = None

    def start(self) -> Serve:
        self.port = free_port()
        env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
        env.update(CHAOS_TIMINGS, TCFPP_DATA_DIR=str(self.data), TCFPP_PORT=str(self.port))
        with self.log.open("ab") as out:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "cli.main", "serve"],
                cwd=ROOT,
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
            )
        self.wait_ready(90)
        return self

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def ready(self) -> int:
        try:
            return httpx.get(self.url + "/readyz", timeout=PROBE_LIMIT_S).status_code
        except httpx.HTTPError:
            return 0

    def wait_ready(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            assert self.proc is not None and self.proc.poll() is None, self.tail()
            if self.ready() == 200:
                return
            time.sleep(0.3)
        raise AssertionError(f"tcfpp serve not ready: {self.tail()}")

    def tail(self) -> str:
        return self.log.read_text(errors="replace")[-4000:]

    def child(self, needle: str) -> int:
        assert self.proc is not None
        pids = [p for p, cmd in _children(self.proc.pid).items() if needle in cmd]
        assert len(pids) == 1, _children(self.proc.pid)
        return pids[0]

    def redis(self) -> redis.Redis:
        port = int(re.findall(r"embedded Redis on 127\.0\.0\.1:(\d+)", self.log.read_text())[-1])
        password = (self.data / "redis" / "password").read_text().strip()
        return redis.Redis(port=port, password=password, socket_timeout=2.5)

    def stop(self) -> int:
        assert self.proc is not None
        self.proc.send_signal(signal.SIGTERM)
        return self.proc.wait(60)


@pytest.fixture(scope="module")
def serve(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Serve]:
    tmp = tmp_path_factory.mktemp("chaos")
    s = Serve(tmp / "data", tmp / "serve.log").start()
    yield s
    if s.proc is not None and s.proc.poll() is None:
        s.stop()


@dataclass
class Prober:
    """Asks ``/healthz`` and one job every 0.2 s from a thread; keeps every answer."""

    serve: Serve
    job_id: str
    answers: list[tuple[str, int, float]] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None

    def __enter__(self) -> Prober:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        assert self._thread is not None
        self._thread.join(15)

    def _run(self) -> None:
        with httpx.Client(timeout=10.0) as c:
            while not self._stop.wait(0.2):
                base = self.serve.url  # read each time: a restart changes the port
                for name, path in (
                    ("healthz", "/healthz"),
                    ("job", f"/v1/training-jobs/{self.job_id}"),
                ):
                    t0 = time.monotonic()
                    try:
                        code = c.get(base + path).status_code
                    except httpx.HTTPError:
                        code = 0
                    self.answers.append((name, code, time.monotonic() - t0))

    def check(self, *, job_codes: set[int]) -> None:
        assert self.answers, "the prober asked nothing"
        slow = [a for a in self.answers if a[2] > PROBE_LIMIT_S]
        assert not slow, slow
        health = {code for name, code, _ in self.answers if name == "healthz"}
        assert health == {200}, health  # the API answered throughout
        jobs = {code for name, code, _ in self.answers if name == "job"}
        assert 200 in jobs and jobs <= job_codes, jobs


def _submit(c: httpx.Client, steps: int) -> str:
    r = c.post(
        "/v1/training-jobs", json={"problem": TINY_PROBLEM, "training": tiny_training(steps)}
    )
    assert r.status_code == 202, r.text
    return str(r.json()["id"])


def _job(c: httpx.Client, job_id: str) -> dict[str, Any]:
    r = c.get(f"/v1/training-jobs/{job_id}")
    assert r.status_code == 200, r.text
    body: dict[str, Any] = r.json()
    return body


def _wait(c: httpx.Client, job_id: str, pred: Any, timeout_s: float = 180.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout_s
    job: dict[str, Any] = {}
    while time.monotonic() < deadline:
        with contextlib.suppress(httpx.HTTPError, AssertionError):
            job = _job(c, job_id)
            if pred(job):
                return job
        time.sleep(0.3)
    raise AssertionError(f"timed out waiting for {job_id}: {job}")


def _wait_checkpoint(serve: Serve, c: httpx.Client, job_id: str) -> None:
    _wait(c, job_id, lambda j: j["status"] == "running" and j["progress"]["timesteps"] > 0)
    r = serve.redis()
    deadline = time.monotonic() + 60
    while not r.exists(f"tcfpp:checkpoint:{job_id}"):
        assert time.monotonic() < deadline, "no checkpoint was stored"
        time.sleep(0.2)


def _see_gap(serve: Serve, timeout_s: float = 30.0) -> None:
    """``/readyz`` says 503 while a part is missing, then 200 again."""
    deadline = time.monotonic() + timeout_s
    while serve.ready() != 503:
        assert time.monotonic() < deadline, "readyz never reported the gap"
        time.sleep(0.1)
    serve.wait_ready(90)


def _policy_ok(c: httpx.Client, result: dict[str, Any]) -> None:
    dl = c.get(f"/v1/policies/{result['policy_id']}/download")
    assert dl.status_code == 200
    assert hashlib.sha256(dl.content).hexdigest() == result["policy_sha256"]


def _still_serving(serve: Serve, c: httpx.Client) -> None:
    """``dots-1`` is still planned, and the API process never grew past its bound."""
    problem = c.get("/v1/maps/dots-1")
    assert problem.status_code == 200, problem.text
    r = c.post("/v1/reference-paths", json=problem.json())
    assert r.status_code == 200 and r.json()["feasible"] is True, r.text
    api = serve.child("uvicorn")
    status = Path(f"/proc/{api}/status").read_text()
    peak_kb = int(re.search(r"VmHWM:\s+(\d+) kB", status).group(1))  # type: ignore[union-attr]
    assert peak_kb * 1024 < API_PEAK_RSS_BYTES, peak_kb


_FINISHED: dict[str, dict[str, Any]] = {}


def test_killed_worker_is_restarted_and_the_job_resumes(serve: Serve) -> None:
    with httpx.Client(base_url=serve.url, timeout=30) as c:
        job_id = _submit(c, 30_000)
        _wait_checkpoint(serve, c, job_id)
        worker = serve.child("cli.main worker")
        with Prober(serve, job_id) as probe:
            os.kill(worker, signal.SIGKILL)
            _see_gap(serve)
            assert serve.child("cli.main worker") != worker  # a new worker
            final = _wait(c, job_id, lambda j: j["status"] not in ("queued", "running"))
        probe.check(job_codes={200})
        assert final["status"] == "succeeded", final["error"]
        assert final["attempts"] == 2  # a crash spends one redelivery
        assert final["result"]["resumed_from_timesteps"] > 0  # not from step 0
        assert final["progress"]["timesteps"] == 30_000
        _policy_ok(c, final["result"])
        _still_serving(serve, c)
        _FINISHED[job_id] = final


def test_killed_redis_is_restarted_and_nothing_is_lost(serve: Serve) -> None:
    with httpx.Client(base_url=serve.url, timeout=30) as c:
        job_id = _submit(c, 20_000)
        _wait_checkpoint(serve, c, job_id)
        time.sleep(1.5)  # the append-only file is flushed every second
        redis_pid = serve.child("redis-server")
        with Prober(serve, job_id) as probe:
            os.kill(redis_pid, signal.SIGKILL)
            _see_gap(serve)
            assert serve.child("redis-server") != redis_pid
            final = _wait(c, job_id, lambda j: j["status"] not in ("queued", "running"))
        probe.check(job_codes={200, 503})
        assert final["status"] == "succeeded", final["error"]
        assert final["progress"]["timesteps"] == 20_000
        _policy_ok(c, final["result"])
        for old_id, old in _FINISHED.items():  # what was stored before is still there
            assert _job(c, old_id)["result"] == old["result"]
            _policy_ok(c, old["result"])
        _still_serving(serve, c)
        _FINISHED[job_id] = final


def test_frozen_redis_gets_quick_503s_not_hangs(serve: Serve) -> None:
    with httpx.Client(base_url=serve.url, timeout=30) as c:
        some_job = next(iter(_FINISHED), None) or _submit(c, 1000)
        redis_pid = serve.child("redis-server")
        os.kill(redis_pid, signal.SIGSTOP)
        try:
            for path in (f"/v1/training-jobs/{some_job}", "/v1/training-jobs", "/readyz"):
                t0 = time.monotonic()
                r = c.get(path)
                assert time.monotonic() - t0 < PROBE_LIMIT_S, path
                assert r.status_code == 503, (path, r.text)
                if path != "/readyz":
                    assert r.headers["content-type"] == "application/problem+json"
            t0 = time.monotonic()
            assert c.get("/healthz").status_code == 200
            assert time.monotonic() - t0 < 1.0
        finally:
            os.kill(redis_pid, signal.SIGCONT)
        serve.wait_ready(30)
        assert _job(c, some_job)["id"] == some_job
        _still_serving(serve, c)


def test_restart_of_serve_mid_job_hands_the_job_back_and_resumes(serve: Serve) -> None:
    with httpx.Client(base_url=serve.url, timeout=30) as c:
        job_id = _submit(c, 20_000)
        _wait_checkpoint(serve, c, job_id)
    t0 = time.monotonic()
    assert serve.stop() == 0, serve.tail()
    assert time.monotonic() - t0 < 30  # the worker did not wait for the job to finish
    serve.start()
    with httpx.Client(base_url=serve.url, timeout=30) as c:
        final = _wait(c, job_id, lambda j: j["status"] not in ("queued", "running"))
        assert final["status"] == "succeeded", final["error"]
        assert final["redeliveries"] == 0 and final["attempts"] == 1  # no redelivery spent
        assert final["handbacks"] == 1
        assert final["result"]["resumed_from_timesteps"] > 0
        assert final["progress"]["timesteps"] == 20_000
        _policy_ok(c, final["result"])
        for old_id, old in _FINISHED.items():
            assert _job(c, old_id)["result"] == old["result"]
            _policy_ok(c, old["result"])
        _still_serving(serve, c)
