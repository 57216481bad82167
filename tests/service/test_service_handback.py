"""A worker stopped gracefully (SIGTERM: ``docker stop``, a deploy) hands its job back.

A real Redis and real ``tcfpp worker`` processes: the running job must be queued again at
once, without spending one of its redeliveries, and the next worker must resume it from
its checkpoint rather than from step 0.
"""

from __future__ import annotations

import signal
import time
import uuid
from typing import Any

import pytest
from service_helpers import TINY_PROBLEM, tiny_training, wait_for

pytestmark = pytest.mark.service


def test_sigterm_hands_the_running_job_back_and_the_next_worker_resumes_it(
    make_client: Any, worker_factory: Any, ctx: Any
) -> None:
    queue = f"handback-{uuid.uuid4().hex[:6]}"
    env = {"TCFPP_QUEUE": queue, "TCFPP_CHECKPOINT_INTERVAL_S": "1"}
    client = make_client(queue=queue)
    first = worker_factory(**env)
    body = {"problem": TINY_PROBLEM, "training": tiny_training(20_000)}
    job_id = client.post("/v1/training-jobs", json=body).json()["id"]
    wait_for(client, job_id, lambda j: j["status"] == "running", timeout_s=60)
    deadline = time.monotonic() + 60
    while ctx.checkpoints.get(job_id) is None:
        assert time.monotonic() < deadline, "no checkpoint was stored"
        time.sleep(0.2)
    saved_at = ctx.checkpoints.get(job_id).timesteps

    t0 = time.monotonic()
    assert first.proc is not None
    first.proc.send_signal(signal.SIGTERM)
    first.proc.wait(30)
    assert time.monotonic() - t0 < 15  # it did not wait for the job to finish
    back = client.get(f"/v1/training-jobs/{job_id}").json()
    assert back["status"] == "queued"
    assert back["attempts"] == 0 and back["handbacks"] == 1
    assert ctx.jobs.get(job_id, None).holder is not None  # who had it, for the record

    second = worker_factory(**env)
    try:
        final = wait_for(client, job_id, lambda j: j["status"] not in ("queued", "running"))
    finally:
        second.stop()
    assert final["status"] == "succeeded", final["error"]
    assert final["attempts"] == 1 and final["redeliveries"] == 0
    assert final["result"]["resumed_from_timesteps"] >= saved_at > 0
    assert final["progress"]["timesteps"] == 20_000
    assert ctx.checkpoints.get(job_id) is None  # deleted with the job's end
