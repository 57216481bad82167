"""``tcfpp serve`` with no TCFPP_REDIS_URL: private Redis + worker + API, stopped by a signal.

The job submitted in the first run is read back by the second: the embedded Redis keeps
its append-only file in the data directory.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from pathlib import Path
from typing import Any

import httpx
import pytest
from service_helpers import (
    ROOT,
    TEST_TIMINGS,
    TINY_PROBLEM,
    free_port,
    start_serve,
    tiny_training,
    wait_for,
)

from tcfpp_core.maps import list_maps

pytestmark = pytest.mark.service


def _serve(data_dir: Path, port: int, log: Path) -> subprocess.Popen[bytes]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
    env.update(TEST_TIMINGS, TCFPP_DATA_DIR=str(data_dir), TCFPP_PORT=str(port))
    return start_serve(env, port, log, ready="/readyz", timeout_s=90)


def _redis_port(log: Path) -> int:
    ports = re.findall(r"embedded Redis on 127\.0\.0\.1:(\d+)", log.read_text())
    return int(ports[-1])


def _port_open(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _stop(proc: subprocess.Popen[bytes], sig: int) -> int:
    proc.send_signal(sig)
    return proc.wait(60)


def test_embedded_serve_runs_all_three_stops_cleanly_and_persists(tmp_path: Path) -> None:
    data, log = tmp_path / "data", tmp_path / "serve.log"
    port = free_port()
    proc = _serve(data, port, log)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=30) as c:
            assert c.get("/healthz").json() == {"status": "ok"}
            names = [m["name"] for m in c.get("/v1/maps").json()]
            assert names == [m.name for m in list_maps()]  # all 25 bundled problems
            r = c.post(
                "/v1/training-jobs",
                json={"problem": TINY_PROBLEM, "training": tiny_training(1500)},
            )
            assert r.status_code == 202, r.text
            job: dict[str, Any] = wait_for(
                c, r.json()["id"], lambda j: j["status"] in ("succeeded", "failed")
            )
            assert job["status"] == "succeeded", job["error"]
    finally:
        rc = _stop(proc, signal.SIGINT)  # what Ctrl-C sends
    redis_port = _redis_port(log)
    assert rc == 0, log.read_text()[-3000:]
    assert not _port_open(port) and not _port_open(redis_port)
    assert (data / "redis" / "tcfpp.aof").stat().st_size > 0

    port2 = free_port()
    proc = _serve(data, port2, log)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port2}", timeout=30) as c:
            again = c.get(f"/v1/training-jobs/{job['id']}").json()
            assert again["status"] == "succeeded"
            assert again["result"] == job["result"]
            dl = c.get(f"/v1/policies/{job['result']['policy_id']}/download")
            assert dl.status_code == 200
    finally:
        assert _stop(proc, signal.SIGTERM) == 0
    assert not _port_open(port2) and not _port_open(_redis_port(log))


def test_a_second_serve_on_a_data_dir_in_use_fails_with_one_line(tmp_path: Path) -> None:
    data, log = tmp_path / "data", tmp_path / "serve.log"
    port = free_port()
    first = _serve(data, port, log)
    try:
        env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
        args = ["serve", "--data-dir", str(data), "--port", str(free_port())]
        second = subprocess.run(
            [sys.executable, "-m", "cli.main", *args],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert second.returncode == 2, second.stderr
        assert second.stdout == ""
        lines = second.stderr.splitlines()
        assert len(lines) == 1, second.stderr
        assert str(data) in lines[0] and "--data-dir" in lines[0]
        # the first one is untouched
        assert httpx.get(f"http://127.0.0.1:{port}/readyz", timeout=10).status_code == 200
    finally:
        assert _stop(first, signal.SIGTERM) == 0, log.read_text()[-3000:]
