"""Training jobs end to end: a real Redis, a real Celery worker process, the real DQN."""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from service_helpers import ROOT, TINY_PROBLEM, tiny_training, wait_for

from tcfpp_core.problem import problem_from_dict
from tcfpp_core.sim.evaluate import evaluate_path

pytestmark = pytest.mark.service


def _submit(client: Any, training: dict[str, Any], **kw: Any) -> Any:
    return client.post(
        "/v1/training-jobs", json={"problem": TINY_PROBLEM, "training": training}, **kw
    )


def test_submit_progress_succeeded_and_policy_download(client: Any, worker: Any) -> None:
    r = _submit(client, tiny_training(4000))
    assert r.status_code == 202, r.text
    job = r.json()
    assert r.headers["location"] == f"/v1/training-jobs/{job['id']}"
    assert job["status"] in ("queued", "running")
    assert job["reference_path"]["feasible"] is True
    assert job["progress"]["total_timesteps"] == 4000

    seen_progress: list[int] = []

    def done(j: dict) -> bool:
        if j["status"] == "running" and j["progress"]["timesteps"] > 0:
            seen_progress.append(j["progress"]["timesteps"])
        return j["status"] in ("succeeded", "failed", "cancelled")

    final = wait_for(client, job["id"], done)
    assert final["status"] == "succeeded", final["error"]
    assert seen_progress, "no progress was reported while running"
    assert all(0 < t <= 4000 for t in seen_progress)
    assert final["progress"]["timesteps"] == 4000
    assert final["progress"]["fraction"] == 1.0
    assert final["attempts"] == 1 and final["redeliveries"] == 0

    result = final["result"]
    path = result["planned_path"]
    assert len(path) >= 2
    assert path[0] == pytest.approx([1.0, 2.0], abs=1e-6)  # the rollout starts at the start
    # The label, the goal flag and the policy's source agree.
    reached = result["reached_goal"]
    assert result["outcome"] == ("reached_goal" if reached else "goal_not_reached")
    assert (result["plan_source"] == "none") == (not reached)
    assert (result["termination"] == "goal") == reached
    assert (result["fallback"] is None) == reached
    assert result["metrics"]["path_length"] > 0
    # The metrics are those of tracking that very path, and the label agrees with them.
    tracked = evaluate_path(problem_from_dict(TINY_PROBLEM), [tuple(p) for p in path]).metrics
    view = json.loads(json.dumps(tracked.to_dict()))
    assert reached is view.pop("reached_goal") and result["termination"] == view.pop("termination")
    view.pop("reached_path_end")
    assert result["metrics"] == view
    gx, gy = TINY_PROBLEM["goal"]["x"], TINY_PROBLEM["goal"]["y"]
    assert reached is (math.dist(path[-1], (gx, gy)) <= 0.25)

    pid = result["policy_id"]
    info = client.get(f"/v1/policies/{pid}").json()
    assert info["sha256"] == result["policy_sha256"]
    listed = client.get("/v1/policies", params={"limit": 100}).json()["items"]
    assert info in listed  # the worker's policy is listed, as it is described
    assert info["job_id"] == job["id"]
    dl = client.get(f"/v1/policies/{pid}/download")
    assert dl.status_code == 200
    assert dl.headers["content-type"] == "application/zip"
    assert hashlib.sha256(dl.content).hexdigest() == info["sha256"]
    assert dl.headers["x-content-sha256"] == info["sha256"]
    assert dl.content[:2] == b"PK" and len(dl.content) == info["size_bytes"]

    # Replaying the stored policy gives the same greedy path (the rollout is deterministic).
    ro = client.post(f"/v1/policies/{pid}/rollout")
    assert ro.status_code == 200, ro.text
    assert ro.json()["planned_path"] == path


def test_cancel_queued_and_running_jobs(client: Any, worker: Any, ctx: Any) -> None:
    # The shared test worker runs one job at a time, so a second job waits in the queue.
    running = _submit(client, tiny_training(200_000)).json()
    # Training, not setting up: a stop during set-up may be a SIGKILL with no step done.
    wait_for(
        client,
        running["id"],
        lambda j: j["status"] == "running" and j["progress"]["timesteps"] > 0,
        timeout_s=60,
    )
    queued = _submit(client, tiny_training(3000)).json()
    assert client.get(f"/v1/training-jobs/{queued['id']}").json()["status"] == "queued"

    r = client.delete(f"/v1/training-jobs/{queued['id']}")
    assert r.status_code == 200
    assert r.json()["status"] == "cancelled"

    r = client.delete(f"/v1/training-jobs/{running['id']}")
    assert r.status_code == 200
    assert r.json()["cancel_requested"] is True
    final = wait_for(client, running["id"], lambda j: j["status"] != "running", timeout_s=60)
    assert final["status"] == "cancelled"
    assert 0 < final["progress"]["timesteps"] < 200_000
    assert final["result"] is None

    # The cancelled queued job's message reaches the worker after this, and is dropped.
    wait_for(client, queued["id"], lambda j: True)
    job = ctx.jobs.get(queued["id"], None)
    assert job.status == "cancelled"
    assert job.attempts == 0 and job.started_at is None
    # Cancelling again is harmless; a finished job stays as it is.
    assert client.delete(f"/v1/training-jobs/{queued['id']}").json()["status"] == "cancelled"


def _wait_training(client: Any, job_id: str) -> dict:
    """Wait until the job runs and has reported progress (mid-training)."""
    j = wait_for(
        client,
        job_id,
        lambda j: j["status"] == "running" and j["progress"]["timesteps"] > 0,
        timeout_s=60,
    )
    assert j["attempts"] == 1
    return j


def test_pool_process_sigkill_is_redelivered_and_finishes(
    client: Any, worker: Any, ctx: Any
) -> None:
    import os
    import signal

    job = _submit(client, tiny_training(12_000)).json()
    _wait_training(client, job["id"])
    holder = ctx.jobs.holder_of(job["id"])
    pid = int(holder.rsplit(":", 1)[1])
    assert pid != worker.proc.pid  # the pool process, not the worker's main process
    os.kill(pid, signal.SIGKILL)

    final = wait_for(client, job["id"], lambda j: j["status"] in ("succeeded", "failed"))
    assert final["status"] == "succeeded", final["error"]
    assert final["attempts"] == 2 and final["redeliveries"] == 1
    assert final["progress"]["timesteps"] == 12_000
    assert client.get(f"/v1/policies/{final['result']['policy_id']}").status_code == 200


def test_whole_worker_sigkill_job_finishes_on_another_worker(
    client: Any, worker: Any, worker_factory: Any
) -> None:
    job = _submit(client, tiny_training(12_000)).json()
    _wait_training(client, job["id"])
    worker.kill()  # SIGKILL to the main process and its pool: nothing is acknowledged
    assert client.get(f"/v1/training-jobs/{job['id']}").json()["status"] == "running"

    replacement = worker_factory()
    try:
        final = wait_for(client, job["id"], lambda j: j["status"] in ("succeeded", "failed"))
    finally:
        replacement.stop()
    assert final["status"] == "succeeded", final["error"]
    assert final["attempts"] == 2
    assert client.get(f"/v1/policies/{final['result']['policy_id']}").status_code == 200


def test_redeliveries_are_capped_then_the_job_fails(
    make_client: Any, worker_factory: Any, ctx: Any
) -> None:
    import os
    import signal
    import uuid

    queue = f"capped-{uuid.uuid4().hex[:6]}"
    w = worker_factory(TCFPP_QUEUE=queue, TCFPP_MAX_REDELIVERIES="0")
    try:
        client = make_client(queue=queue)
        job = _submit(client, tiny_training(50_000)).json()
        _wait_training(client, job["id"])
        os.kill(int(ctx.jobs.holder_of(job["id"]).rsplit(":", 1)[1]), signal.SIGKILL)
        final = wait_for(client, job["id"], lambda j: j["status"] != "running", timeout_s=60)
    finally:
        w.stop()
    assert final["status"] == "failed"
    assert final["error"]["type"] == "worker_lost"
    assert "giving up" in final["error"]["message"]
    assert final["attempts"] == 2  # the first run, and the redelivery that found the cap


def test_a_job_over_its_time_limit_fails_with_the_reason(make_client: Any, worker: Any) -> None:
    # The limit is set at submission from the budget: here about one second in all.
    client = make_client(min_training_rate=1e9, job_overhead_s=1.0)
    job = _submit(client, tiny_training(200_000)).json()
    assert job["time_limit_s"] == pytest.approx(1.0, abs=0.01)
    final = wait_for(client, job["id"], lambda j: j["status"] in ("succeeded", "failed"))
    assert final["status"] == "failed"
    assert final["error"]["type"] == "time_limit"
    assert final["progress"]["timesteps"] < 200_000


def test_tcfpp_train_and_a_job_return_the_same_plan(
    client: Any, worker: Any, tmp_path: Path
) -> None:
    """One pipeline: the CLI and a service job, same problem, seed and settings."""
    training = tiny_training(3000, seed=5)
    job = _submit(client, training).json()
    problem_file = tmp_path / "problem.json"
    problem_file.write_text(json.dumps(TINY_PROBLEM))
    options = {k: v for k, v in training.items() if k not in ("seed", "total_timesteps", "preset")}
    cli = subprocess.run(
        [
            sys.executable, "-m", "cli.main", "train", str(problem_file), "--quiet",
            "--preset", training["preset"],
            "--timesteps", "3000", "--seed", "5", "--options", json.dumps(options),
            "--out", str(tmp_path / "policies"),
        ],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert cli.returncode in (0, 1), cli.stderr
    ours = json.loads(cli.stdout)
    final = wait_for(client, job["id"], lambda j: j["status"] not in ("queued", "running"))
    assert final["status"] == "succeeded", final["error"]
    theirs = final["result"]
    assert theirs["planned_path"] == ours["planned_path"]
    for key in ("outcome", "reached_goal", "plan_source", "termination", "metrics", "tried"):
        assert theirs[key] == ours[key], key
    assert cli.returncode == (0 if ours["reached_goal"] else 1)


DETOUR_PROBLEM: dict[str, Any] = {
    "map": {
        "width": 6.0,
        "height": 4.0,
        "obstacles": [{"type": "rectangle", "min": [2.8, 0.0], "max": [3.2, 3.0]}],
    },
    "robot": {"radius": 0.3},
    "start": {"x": 1.0, "y": 1.0, "theta": 0.0},
    "goal": {"x": 5.0, "y": 1.0},
    "cable": {"base": [0.2, 1.0], "length": 20.0},
}
"""The goal lies behind a wall with a gap at the top: an untrained policy crashes."""


def test_a_job_whose_plan_misses_the_goal_says_so_and_offers_the_guide(
    client: Any, worker: Any
) -> None:
    untrained = {
        "preset": "table1",
        "total_timesteps": 64,
        "learning_starts": 64,
        "net_arch": [8],
        "seed": 0,
    }
    r = client.post("/v1/training-jobs", json={"problem": DETOUR_PROBLEM, "training": untrained})
    assert r.status_code == 202, r.text
    final = wait_for(client, r.json()["id"], lambda j: j["status"] not in ("queued", "running"))
    assert final["status"] == "succeeded", final["error"]  # the job ran
    result = final["result"]
    assert list(result)[:4] == ["outcome", "summary", "reached_goal", "plan_source"]
    assert result["outcome"] == "goal_not_reached"
    assert result["reached_goal"] is False and result["plan_source"] == "none"
    assert result["termination"] != "goal"
    assert result["fallback"]["kind"] == "guide" and result["fallback"]["reached_goal"] is True
    assert "fallback" in result["advice"]
