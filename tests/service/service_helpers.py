"""Constants and helpers shared by the service tests (imported by name from the tests).

Kept out of ``conftest.py`` so that ``from service_helpers import ...`` can never pick up
another directory's ``conftest`` module.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import httpx

ROOT = Path(__file__).resolve().parents[2]
REDIS_HOST, REDIS_PORT = "127.0.0.1", 6379

# Short timings so that a lost worker is noticed in seconds, not hours.
TEST_TIMINGS = {
    "TCFPP_HEARTBEAT_INTERVAL_S": "0.5",
    "TCFPP_LEASE_TIMEOUT_S": "4",
    "TCFPP_VISIBILITY_TIMEOUT_S": "20",
    "TCFPP_UNACKED_RESTORE_INTERVAL_S": "1",
    "TCFPP_REAPER_INTERVAL_S": "1",
    "TCFPP_MAX_REDELIVERIES": "2",
}

# A small open problem that trains in seconds.
TINY_PROBLEM: dict[str, Any] = {
    "map": {
        "width": 6.0,
        "height": 4.0,
        "obstacles": [{"type": "rectangle", "min": [2.8, 0.0], "max": [3.2, 1.2]}],
    },
    "robot": {"radius": 0.3},
    "start": {"x": 1.0, "y": 2.0, "theta": 0.0},
    "goal": {"x": 5.0, "y": 2.0},
    "cable": {"base": [0.2, 2.0], "length": 12.0},
}


def tiny_training(total_timesteps: int = 3000, **extra: Any) -> dict[str, Any]:
    """A small DQN budget (stable-baselines3 tests use net_arch=[8], a few hundred steps) of
    plain DQN training (the ``table1`` preset: no demonstrations, no early stop)."""
    return {
        "preset": "table1",
        "total_timesteps": total_timesteps,
        "learning_starts": 200,
        "buffer_size": 2000,
        "batch_size": 16,
        "net_arch": [16],
        "seed": 0,
        **extra,
    }


def wait_for(client: Any, job_id: str, pred: Any, timeout_s: float = 120.0, **kw: Any) -> dict:
    """Poll a job until ``pred(job)`` holds; returns the job."""
    deadline = time.monotonic() + timeout_s
    job: dict = {}
    while time.monotonic() < deadline:
        job = client.get(f"/v1/training-jobs/{job_id}", **kw).json()
        if pred(job):
            return job
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for job {job_id}: {job}")


def free_port() -> int:
    """A TCP port free on 127.0.0.1 now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_serve(
    env: Mapping[str, str], port: int, log: Path, *, ready: str = "/healthz", timeout_s: float = 60
) -> subprocess.Popen[bytes]:
    """``tcfpp serve`` (``python -m cli.main serve``) with exactly ``env``, its output in
    ``log``, once ``ready`` answers 200 on ``port``; fails the test with the log's tail if it
    exits or is not ready within ``timeout_s``."""
    with log.open("ab") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "cli.main", "serve"],
            cwd=ROOT,
            env=dict(env),
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    deadline = time.monotonic() + timeout_s
    while True:
        assert proc.poll() is None, log.read_text()[-3000:]
        try:
            if httpx.get(f"http://127.0.0.1:{port}{ready}", timeout=3).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"tcfpp serve not ready: {log.read_text()[-3000:]}")
        time.sleep(0.2)


def stop_serve(proc: subprocess.Popen[bytes], timeout_s: float = 20) -> None:
    """SIGTERM, then SIGKILL after ``timeout_s``."""
    proc.terminate()
    try:
        proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
