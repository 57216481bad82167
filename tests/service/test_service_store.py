"""The job state machine and its leases, against the real Redis (no worker needed)."""

from __future__ import annotations

import time
import uuid
from typing import Any

import pytest
import redis

from services.job_store import JobStore
from services.keys import Keys

pytestmark = pytest.mark.service


@pytest.fixture
def store(redis_url: str) -> Any:
    prefix = f"tcfpp-test-store-{uuid.uuid4().hex[:8]}:"
    client = redis.Redis.from_url(redis_url, decode_responses=True)
    yield JobStore(client, Keys(prefix), retention_s=3600, lease_timeout_s=0.5), client
    keys = list(client.scan_iter(match=prefix + "*"))
    if keys:
        client.delete(*keys)


def _create(js: JobStore, tenant: str = "t1", max_active: int = 0) -> str:
    rec, created = js.create(
        tenant=tenant,
        problem={},
        training={"total_timesteps": 10},
        reference={},
        time_limit_s=60.0,
        idempotency_key_hash=None,
        body_hash="h",
        max_active=max_active,
    )
    assert created and rec.status == "queued"
    return rec.id


def test_attempts_are_capped_and_a_lost_job_fails_with_a_reason(store: Any) -> None:
    js, _ = store
    job = _create(js)
    first = js.begin_attempt(job, holder="h:1", max_attempts=2)
    assert (first.outcome, first.attempt) == ("started", 1)
    # A second delivery while the holder is alive (fresh heartbeat) does not run.
    assert js.begin_attempt(job, holder="h:2", max_attempts=2).outcome == "busy"
    # The holder is known dead: the redelivery takes over at once.
    second = js.begin_attempt(job, holder="h:2", max_attempts=2, dead_holder="h:1")
    assert (second.outcome, second.attempt) == ("started", 2)
    # The stale first attempt can no longer write anything.
    assert js.heartbeat(job, first.token, {"timesteps": 1}) == -1
    assert not js.finish_attempt(job, "t1", first.token, "succeeded", result={"x": 1})
    # Its lease goes stale (no heartbeat for lease_timeout_s): the third delivery is over
    # the cap, so the job fails instead of running again.
    time.sleep(0.6)
    third = js.begin_attempt(job, holder="h:3", max_attempts=2)
    assert third.outcome == "exhausted"
    rec = js.get(job, "t1")
    assert rec.status == "failed"
    assert rec.error is not None and rec.error["type"] == "worker_lost"
    assert rec.attempts == 3 and rec.finished_at is not None
    assert js.count_by_state()["running"] == 0
    # Later deliveries of the same message find a finished job and do nothing.
    assert js.begin_attempt(job, holder="h:4", max_attempts=2).outcome == "terminal"


def test_heartbeat_keeps_the_lease_and_reports_cancellation(store: Any) -> None:
    js, _ = store
    job = _create(js)
    att = js.begin_attempt(job, holder="h:1", max_attempts=3)
    for _ in range(4):
        time.sleep(0.2)
        assert js.heartbeat(job, att.token) == 0
    assert js.begin_attempt(job, holder="h:2", max_attempts=3).outcome == "busy"
    assert js.cancel(job, "t1").cancel_requested is True
    assert js.get(job, "t1").status == "running"  # a running job stops at its next check
    assert js.heartbeat(job, att.token, {"timesteps": 5}) == 1
    assert js.finish_attempt(job, "t1", att.token, "cancelled")
    rec = js.get(job, "t1")
    assert rec.status == "cancelled" and rec.progress == {"timesteps": 5}


def test_cancelled_queued_job_never_starts(store: Any) -> None:
    js, _ = store
    job = _create(js)
    assert js.cancel(job, "t1").status == "cancelled"
    assert js.begin_attempt(job, holder="h:1", max_attempts=3).outcome == "terminal"
    assert js.get(job, "t1").attempts == 0


def test_reaper_returns_a_lost_running_job_once_per_lost_heartbeat(store: Any) -> None:
    js, _ = store
    job = _create(js)
    js.mark_dispatched(job)
    js.begin_attempt(job, holder="h:1", max_attempts=3)
    assert js.lost_jobs() == []  # fresh heartbeat
    time.sleep(0.6)
    assert js.lost_jobs() == [job]
    assert js.lost_jobs() == []  # already published again; not flooded
    nxt = js.begin_attempt(job, holder="h:2", max_attempts=3)
    assert nxt.outcome == "started" and nxt.attempt == 2


def test_finished_records_expire_and_leave_the_active_sets(store: Any) -> None:
    js, client = store
    job = _create(js, max_active=2)
    _create(js, max_active=2)
    from services.errors import QueueFull

    with pytest.raises(QueueFull):
        _create(js, max_active=2)
    att = js.begin_attempt(job, holder="h:1", max_attempts=3)
    assert js.finish_attempt(job, "t1", att.token, "succeeded", result={"ok": True})
    ttl = client.ttl(Keys(js._k.prefix).job(job))
    assert 0 < ttl <= 3600
    _create(js, max_active=2)  # a slot was freed
    assert js.count_by_state()["succeeded"] == 1


def test_a_job_the_broker_refused_fails_and_frees_its_idempotency_key(ctx: Any) -> None:
    from service_helpers import TINY_PROBLEM, tiny_training

    from services.errors import Unavailable
    from services.jobs import submit_job

    class Refusing:
        def enqueue(self, job_id: str, **_: Any) -> None:
            raise ConnectionError("broker down")

    class Accepting:
        def __init__(self) -> None:
            self.sent: list[str] = []

        def enqueue(self, job_id: str, **_: Any) -> None:
            self.sent.append(job_id)

    body = {"problem": TINY_PROBLEM, "training": tiny_training(300)}
    tenant = f"t_{uuid.uuid4().hex[:8]}"
    with pytest.raises(Unavailable):
        submit_job(ctx, Refusing(), tenant=tenant, body=body, idempotency_key="k", max_active=5)
    (failed,) = ctx.jobs.page(tenant, status=None, limit=10, after=None)[0]
    assert failed.status == "failed" and failed.error["type"] == "dispatch_failed"
    ok = Accepting()
    view, created = submit_job(ctx, ok, tenant=tenant, body=body, idempotency_key="k", max_active=5)
    assert created and view["id"] != failed.id and ok.sent == [view["id"]]
    ctx.jobs.cancel(view["id"], tenant)


def test_reaper_publishes_a_queued_job_whose_message_was_never_sent(store: Any) -> None:
    js, _ = store
    job = _create(js)  # recorded, but the API died before publishing it
    assert js.lost_jobs(undispatched_after_s=60) == []
    assert js.lost_jobs(undispatched_after_s=0) == [job]
    js.mark_dispatched(job)
    assert js.lost_jobs(undispatched_after_s=0) == []


def test_requeue_lost_jobs_publishes_each_lost_job_once_with_its_limits(redis_url: str) -> None:
    from services.context import ServiceContext
    from services.recovery import requeue_lost_jobs
    from services.settings import ServiceSettings

    class Recording:
        def __init__(self) -> None:
            self.sent: list[tuple[str, float, float]] = []

        def enqueue(self, job_id: str, *, soft_time_limit_s: float, time_limit_s: float) -> None:
            self.sent.append((job_id, soft_time_limit_s, time_limit_s))

    prefix = f"tcfpp-test-recovery-{uuid.uuid4().hex[:8]}:"
    ctx = ServiceContext.from_settings(ServiceSettings(redis_url=redis_url, key_prefix=prefix))
    try:
        lost, published = _create(ctx.jobs), _create(ctx.jobs)
        ctx.jobs.mark_dispatched(published)
        rec = Recording()
        assert requeue_lost_jobs(ctx, rec, undispatched_after_s=0) == [lost]
        margin = ctx.settings.hard_limit_margin_s
        assert rec.sent == [(lost, 60.0, 60.0 + margin)]
        # marked published: the next sweep leaves it alone
        assert requeue_lost_jobs(ctx, rec, undispatched_after_s=0) == []
        assert len(rec.sent) == 1
    finally:
        keys = list(ctx.redis.scan_iter(match=prefix + "*"))
        if keys:
            ctx.redis.delete(*keys)
