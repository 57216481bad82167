"""Bounded training: limits at submission, the policy quota, cancellation that always lands.

A real Redis and a real Celery worker process; the attacks are the ones that used to take
a worker (or the store) down: a million gradient steps per update, a network of eight
layers of 1,024, one tenant filling the store with policies.
"""

from __future__ import annotations

import time
import uuid
from pathlib import Path
from typing import Any

import pytest
import redis
from service_helpers import TINY_PROBLEM, tiny_training, wait_for

from services.errors import QuotaExceeded
from services.jobs import estimated_policy_bytes
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.maps import load_map_dict
from tools.attacks import many_squares

pytestmark = pytest.mark.service


def _submit(client: Any, training: dict[str, Any]) -> Any:
    return client.post("/v1/training-jobs", json={"problem": TINY_PROBLEM, "training": training})


def _field(r: Any) -> str:
    assert r.headers["content-type"] == "application/problem+json", r.text
    errors = r.json()["errors"]
    assert len(errors) == 1, errors
    return str(errors[0]["field"])


@pytest.mark.parametrize(
    ("training", "field", "words"),
    [
        ({"gradient_steps": 1_000_000}, "training.gradient_steps", "at most 64"),
        ({"net_arch": [1024] * 8}, "training.net_arch", "7354371 parameters"),
        ({"net_arch": [600, 600]}, "training.net_arch", "at most 300000"),
        ({"batch_size": 2048, "buffer_size": 10_000}, "training.batch_size", "at most 1024"),
        ({"learning_starts": 3001}, "training.learning_starts", "total_timesteps"),
        ({"train_freq": 3001}, "training.train_freq", "total_timesteps"),
        (
            {"total_timesteps": 1_000_000, "gradient_steps": 64, "train_freq": 1},
            "training.gradient_steps",
            "64000000 gradient steps",
        ),
    ],
)
def test_expensive_hyper_parameters_get_422_naming_the_field(
    client: Any, training: dict[str, Any], field: str, words: str
) -> None:
    t0 = time.monotonic()
    r = _submit(client, {**tiny_training(3000), "learning_starts": 0, **training})
    assert time.monotonic() - t0 < 5.0  # nothing is planned or trained for a refusal
    assert r.status_code == 422, r.text
    assert _field(r) == field
    assert words in r.json()["detail"]


def test_parameter_count_is_that_of_the_q_network() -> None:
    # (3 -> 256 -> 256 -> 3), weights and biases, counted by hand.
    assert DQNParams().q_network_parameters() == 3 * 256 + 256 + 256 * 256 + 256 + 256 * 3 + 3
    p = DQNParams(total_timesteps=1000, learning_starts=100, train_freq=4, gradient_steps=2)
    assert p.gradient_updates() == 225 * 2  # ceil(900 / 4) updates of 2 steps
    # with 6 octaves of Fourier features the input is 4 + 4 * 6 = 28 wide
    fourier = DQNParams(net_arch=(64, 64), fourier_octaves=6)
    assert fourier.q_network_parameters() == 28 * 64 + 64 + 64 * 64 + 64 + 64 * 3 + 3


def test_the_paper_settings_are_within_the_limits(client: Any) -> None:
    r = _submit(client, {"total_timesteps": 300_000, "seed": 0})
    assert r.status_code == 202, r.text
    assert client.delete(f"/v1/training-jobs/{r.json()['id']}").status_code == 200


def test_policy_quota_at_submission_and_at_store_time(
    make_client: Any, worker: Any, ctx: Any
) -> None:
    # A quota smaller than this network's policy: refused at once, nothing queued.
    tiny = make_client(api_keys="quota-a", policy_quota_bytes=10_000)
    auth = {"Authorization": "Bearer quota-a"}
    body = {"problem": TINY_PROBLEM, "training": tiny_training(1500)}
    r = tiny.post("/v1/training-jobs", json=body, headers=auth)
    assert r.status_code == 507, r.text
    assert r.json()["type"].endswith("storage-quota-exceeded")
    assert _field(r) == "policy_quota_bytes"
    assert tiny.get("/v1/training-jobs", headers=auth).json()["items"] == []

    # One policy stored; a quota just above it refuses a second job until it is deleted.
    roomy = make_client(api_keys="quota-a")
    job = roomy.post("/v1/training-jobs", json=body, headers=auth).json()
    final = wait_for(
        roomy, job["id"], lambda j: j["status"] not in ("queued", "running"), headers=auth
    )
    assert final["status"] == "succeeded", final["error"]
    size = final["result"]["policy_size_bytes"]
    pid = final["result"]["policy_id"]
    tenant = "t_" + roomy.app.state.key_digests[0][:32]
    assert ctx.policies.used_bytes(tenant) == size

    estimate = estimated_policy_bytes(
        DQNParams.from_dict(tiny_training(1500), ignore={"seed", "preset"})
    )
    assert estimate > size  # an upper estimate
    tight = make_client(api_keys="quota-a", policy_quota_bytes=size + estimate - 1)
    r = tight.post("/v1/training-jobs", json=body, headers=auth)
    assert r.status_code == 507, r.text
    assert tight.delete(f"/v1/policies/{pid}", headers=auth).status_code == 204
    assert tight.get(f"/v1/policies/{pid}", headers=auth).status_code == 404
    assert ctx.policies.used_bytes(tenant) == 0
    r = tight.post("/v1/training-jobs", json=body, headers=auth)
    assert r.status_code == 202, r.text
    tight.delete(f"/v1/training-jobs/{r.json()['id']}", headers=auth)

    # At store time the quota is checked again, atomically: a write past it stores nothing.
    with pytest.raises(QuotaExceeded):
        ctx.policies.put(
            policy_id="pol_quota_probe",
            tenant=tenant,
            job_id="job_quota_probe",
            data=b"x" * 5000,
            metadata={},
            quota_bytes=4000,
        )
    assert ctx.policies.used_bytes(tenant) == 0
    with pytest.raises(Exception, match="no policy"):
        ctx.policies.info("pol_quota_probe", None)


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(entry.name))
    return out


def test_cancel_stops_a_job_stuck_in_one_huge_update_within_seconds(
    make_client: Any, worker: Any, ctx: Any
) -> None:
    # An operator who raised the limits lets in the old attack: one update of a million
    # gradient steps, during which no callback runs. Cancelling must still stop it.
    client = make_client(max_gradient_steps=10**6, max_gradient_updates=10**12)
    training = {**tiny_training(200_000), "learning_starts": 50, "gradient_steps": 10**6}
    r = _submit(client, training)
    assert r.status_code == 202, r.text
    job_id = r.json()["id"]
    wait_for(client, job_id, lambda j: j["status"] == "running", timeout_s=60)
    holder_pid = int(ctx.jobs.holder_of(job_id).rsplit(":", 1)[1])
    time.sleep(4.0)  # well into the first update
    assert len(_children(holder_pid)) == 1  # the training process
    stuck = client.get(f"/v1/training-jobs/{job_id}").json()["progress"]["timesteps"]
    assert stuck < 200

    t0 = time.monotonic()
    assert client.delete(f"/v1/training-jobs/{job_id}").status_code == 200
    final = wait_for(client, job_id, lambda j: j["status"] != "running", timeout_s=30)
    took = time.monotonic() - t0
    assert final["status"] == "cancelled"
    assert took < 8.0, took  # heartbeat (0.5 s here) + SIGTERM grace (1.5 s) + polling
    assert _children(holder_pid) == []  # the training process is gone
    # The worker is free again: a small job runs to the end.
    again = _submit(client, tiny_training(1000)).json()
    done = wait_for(client, again["id"], lambda j: j["status"] not in ("queued", "running"))
    assert done["status"] == "succeeded", done["error"]
    dots = client.post("/v1/reference-paths", json=client.get("/v1/maps/dots-1").json())
    assert dots.status_code == 200 and dots.json()["feasible"] is True


@pytest.fixture
def small_redis(tmp_path: Path) -> Any:
    """A Redis of our own with a memory limit and noeviction, as ``tcfpp serve`` runs it."""
    import redis

    from cli._embedded import EmbeddedRedis

    store = EmbeddedRedis(tmp_path / "redis", maxmemory_mb=16).start()
    yield store, redis.Redis.from_url(store.url)
    store.stop()


def test_a_full_redis_answers_503_and_keeps_what_it_has(small_redis: Any) -> None:
    from fastapi.testclient import TestClient

    from api.app import create_app
    from api.settings import ApiSettings

    store, r = small_redis
    app = create_app(ApiSettings(redis_url=store.url, key_prefix="full:", queue="full-q"))
    client = TestClient(app, raise_server_exceptions=False)
    before = _submit(client, tiny_training(1500))
    assert before.status_code == 202, before.text
    # Fill it, then bring the limit below what it holds: noeviction keeps every key and
    # refuses every write from then on.
    for i in range(4):
        r.set(f"junk:{i}", b"x" * 500_000)
    # 1.5 MB below what it holds: Redis frees the big writes' query buffer (about 0.5 MB)
    # a moment later, and the memory in use must stay above the limit after that too
    r.config_set("maxmemory", r.info("memory")["used_memory"] - 1_500_000)
    with pytest.raises(redis.exceptions.OutOfMemoryError):
        r.set("one-more", b"x")

    for _ in range(2):
        r2 = _submit(client, tiny_training(1500))
        assert r2.status_code == 503, r2.text
        assert r2.headers["content-type"] == "application/problem+json"
        assert r2.json()["type"].endswith("store-full")
    assert client.delete(f"/v1/training-jobs/{before.json()['id']}").status_code == 503
    got = client.get(f"/v1/training-jobs/{before.json()['id']}")  # reads still work
    assert got.status_code == 200 and got.json()["status"] == "queued"
    assert r.config_get("maxmemory-policy") == {"maxmemory-policy": "noeviction"}


def test_a_small_budget_with_the_default_learning_starts_is_accepted(client: Any) -> None:
    # Only a learning_starts the caller sets must fit the budget (the console sends none).
    r = _submit(client, {"preset": "table1", "total_timesteps": 3000, "seed": 0})
    assert r.status_code == 202, r.text
    assert r.json()["training"]["learning_starts"] == 5000
    assert r.json()["training"]["preset"] == "table1"
    assert client.delete(f"/v1/training-jobs/{r.json()['id']}").status_code == 200


def test_a_submitted_problem_is_held_to_the_planning_limits_before_any_job_exists(
    make_client: Any,
) -> None:
    # The reference path is planned at submission, in a planning lane's process: the
    # problem's size is checked first, the search gets the service's deadline, and past
    # the lane's kill timeout the process is stopped, as for a reference-path request.
    dots = load_map_dict("dots-1")
    squares = many_squares(200)  # within the limits, but its search takes about 2 s
    for problem, settings, slug, field, limit in (
        (
            dots,
            {"max_total_vertices": 20},
            "limit-exceeded",
            "problem.map.obstacles",
            "max_total_vertices",
        ),
        (dots, {"plan_deadline_s": 1e-9}, "too-complex", None, "deadline_s"),
        (squares, {"task_timeout_s": 0.3}, "too-complex", None, "task_timeout_s"),
    ):
        key = f"limits-{uuid.uuid4().hex}"  # a tenant of its own: its job list starts empty
        client, auth = make_client(api_keys=key, **settings), {"Authorization": f"Bearer {key}"}
        body = {"problem": problem, "training": tiny_training(1000)}
        r = client.post("/v1/training-jobs", json=body, headers=auth)
        assert r.status_code == 422, (settings, r.text)
        assert r.json()["type"] == f"urn:tcfpp:problem:{slug}", r.text
        err = r.json()["errors"][0]
        assert err["limit"] == limit and (field is None or err["field"] == field), r.text
        assert client.get("/v1/training-jobs", headers=auth).json()["items"] == []


def test_a_submission_refused_before_planning_plans_nothing_and_spends_no_token(
    make_client: Any,
) -> None:
    # One token in the bucket, refilled once in 1,000 s: the first submission that plans
    # spends it. A replay, a refusal and a 404 picture answer as they should, not 429.
    key = f"tokens-{uuid.uuid4().hex}"
    auth = {"Authorization": f"Bearer {key}"}
    client = make_client(api_keys=key, rate_limit_per_s=0.001, rate_burst=1)
    body = {"problem": TINY_PROBLEM, "training": tiny_training(200_000)}
    idem = {**auth, "Idempotency-Key": "once"}
    first = client.post("/v1/training-jobs", json=body, headers=idem)
    assert first.status_code == 202, first.text
    try:
        again = client.post("/v1/training-jobs", json=body, headers=idem)
        assert again.status_code == 202 and again.json()["id"] == first.json()["id"], again.text
        assert again.headers["idempotent-replayed"] == "true"
        bad = {**body, "training": {**tiny_training(3000), "gradient_steps": 10**6}}
        r = client.post("/v1/training-jobs", json=bad, headers=auth)
        assert (r.status_code, _field(r)) == (422, "training.gradient_steps"), r.text
        unknown = f"/v1/training-jobs/job_{'0' * 32}?format=png"
        assert client.get(unknown, headers=auth).status_code == 404
        # and the next one that would plan is the one refused
        r = client.post("/v1/training-jobs", json=body, headers=auth)
        assert r.status_code == 429, r.text
    finally:
        client.delete(f"/v1/training-jobs/{first.json()['id']}", headers=auth)


def test_a_tenant_at_its_job_cap_is_refused_before_its_problem_is_planned(
    make_client: Any,
) -> None:
    # The cap is looked at before the lane: a problem whose search would outlive the
    # kill timeout gets 429 (the cap), not 422 (the lane stopped after planning for it).
    key = f"cap-{uuid.uuid4().hex}"
    auth = {"Authorization": f"Bearer {key}"}
    client = make_client(api_keys=key, max_active_jobs_per_tenant=1, task_timeout_s=0.3)
    first = client.post(
        "/v1/training-jobs",
        json={"problem": TINY_PROBLEM, "training": tiny_training(200_000)},
        headers=auth,
    )
    assert first.status_code == 202, first.text
    try:
        body = {"problem": many_squares(200), "training": tiny_training(1000)}
        r = client.post("/v1/training-jobs", json=body, headers=auth)
        assert r.status_code == 429, r.text
        assert r.json()["type"] == "urn:tcfpp:problem:too-many-jobs", r.text
        assert int(r.headers["retry-after"]) > 0
    finally:
        client.delete(f"/v1/training-jobs/{first.json()['id']}", headers=auth)
