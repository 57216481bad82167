"""Fixtures of the service tests: a real Redis, real Celery worker processes.

No eager mode and no fake Redis: the tests talk to the Redis server on 127.0.0.1:6379
(``./dev test`` starts one if needed) and to ``tcfpp worker`` processes started here.
Each test session takes a Redis database of its own (locked with a key) and a unique key
prefix and queue, and deletes its keys at the end, so concurrent test runs do not
interfere.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import redis
from service_helpers import REDIS_HOST, REDIS_PORT, ROOT, TEST_TIMINGS


def _claim_db() -> int:
    for db in range(15, 0, -1):
        r = redis.Redis(host=REDIS_HOST, port=REDIS_PORT, db=db)
        if r.set("tcfpp-test-session-lock", str(os.getpid()), nx=True, ex=3600):
            return db
    return 0


@pytest.fixture(scope="session")
def redis_url() -> Iterator[str]:
    """A Redis database of this session's own; its keys are deleted afterwards."""
    try:
        redis.Redis(host=REDIS_HOST, port=REDIS_PORT, socket_timeout=2).ping()
    except redis.ConnectionError:
        pytest.fail("the service tests need Redis on 127.0.0.1:6379 (./dev test starts one)")
    db = _claim_db()
    yield f"redis://{REDIS_HOST}:{REDIS_PORT}/{db}"
    r = redis.Redis(host=REDIS_HOST, port=REDIS_PORT, db=db)
    r.delete("tcfpp-test-session-lock")


@pytest.fixture(scope="session")
def service_env(redis_url: str) -> Iterator[dict[str, str]]:
    """``TCFPP_*`` variables shared by the API under test and its workers."""
    prefix = f"tcfpp-test-{uuid.uuid4().hex[:10]}:"
    env = {
        "TCFPP_REDIS_URL": redis_url,
        "TCFPP_KEY_PREFIX": prefix,
        "TCFPP_QUEUE": f"training-{uuid.uuid4().hex[:6]}",
        **TEST_TIMINGS,
    }
    yield env
    r = redis.Redis.from_url(redis_url)
    keys = list(r.scan_iter(match=prefix + "*", count=500))
    for i in range(0, len(keys), 500):
        r.delete(*keys[i : i + 500])


def _settings_kwargs(env: dict[str, str]) -> dict[str, Any]:
    return {k.removeprefix("TCFPP_").lower(): v for k, v in env.items()}


class WorkerProcess:
    """A ``tcfpp worker`` subprocess (its own process group, so it can be killed whole)."""

    def __init__(self, env: dict[str, str], log: Path) -> None:
        self.env = {**os.environ, **env, "PYTHONUNBUFFERED": "1"}
        self.log = log
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self, timeout_s: float = 60.0) -> WorkerProcess:
        with self.log.open("ab") as out:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "cli.main", "worker", "--loglevel", "info"],
                cwd=ROOT,
                env=self.env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        self.wait_ready(timeout_s)
        return self

    def wait_ready(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            assert self.proc is not None
            if self.proc.poll() is not None:
                raise RuntimeError(f"worker exited: {self.log.read_text()[-3000:]}")
            if b"ready." in self.log.read_bytes():
                return
            time.sleep(0.2)
        raise RuntimeError(f"worker not ready: {self.log.read_text()[-3000:]}")

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def kill(self) -> None:
        """SIGKILL the whole worker: main process and pool processes, no clean-up at all."""
        if self.proc is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(10)

    def stop(self) -> None:
        if self.alive:
            assert self.proc is not None
            self.proc.send_signal(signal.SIGTERM)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(15)
        self.kill()


@pytest.fixture(scope="session")
def worker_factory(
    service_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory
) -> Iterator[Any]:
    """Starts worker processes; all are stopped at the end of the session."""
    started: list[WorkerProcess] = []
    logdir = tmp_path_factory.mktemp("workers")

    def start(**extra_env: str) -> WorkerProcess:
        w = WorkerProcess({**service_env, **extra_env}, logdir / f"worker-{len(started)}.log")
        started.append(w)
        return w.start()

    yield start
    for w in started:
        w.stop()


@pytest.fixture(scope="session")
def _session_worker(worker_factory: Any) -> dict[str, WorkerProcess]:
    return {"w": worker_factory()}


@pytest.fixture
def worker(_session_worker: dict[str, WorkerProcess], worker_factory: Any) -> WorkerProcess:
    """A live worker (restarted if a previous test killed it)."""
    if not _session_worker["w"].alive:
        _session_worker["w"] = worker_factory()
    return _session_worker["w"]


@pytest.fixture(scope="session")
def make_client(service_env: dict[str, str]) -> Any:
    """``make_client(**overrides)``: a TestClient on a fresh app instance."""
    from fastapi.testclient import TestClient

    from api.app import create_app
    from api.settings import ApiSettings

    def make(**overrides: Any) -> TestClient:
        settings = ApiSettings(**{**_settings_kwargs(service_env), **overrides})
        return TestClient(create_app(settings), raise_server_exceptions=False)

    return make


@pytest.fixture
def client(make_client: Any) -> Any:
    """A client of an API without authentication (one anonymous tenant)."""
    return make_client()


@pytest.fixture
def ctx(service_env: dict[str, str]) -> Any:
    """The service context (stores) of the session, for checking records directly."""
    from services.context import ServiceContext
    from services.settings import ServiceSettings

    return ServiceContext.from_settings(ServiceSettings(**_settings_kwargs(service_env)))
