"""The planning lanes (``services/compute.py``) on real worker processes: kill timeout,
a dying worker, cancellation, the bounded queue and the per-tenant share."""

from __future__ import annotations

import asyncio
import os
import time
from collections.abc import Iterator

import pytest

from services.compute import ComputePool, LaneConfig, RateLimiter
from services.errors import Overloaded, RateLimited, Unavailable
from tcfpp_core.exceptions import InvalidOption, TooComplex


@pytest.fixture(scope="module")
def pool() -> Iterator[ComputePool]:
    p = ComputePool(
        light=LaneConfig(1, 1),
        heavy=LaneConfig(1, 2, nice=19),
        task_timeout_s=2.0,
        max_heavy_per_tenant=2,
    )
    p.warm()
    yield p
    p.close()


def _run(coro: object) -> object:
    return asyncio.run(coro)  # type: ignore[arg-type]


def test_a_task_returns_its_value_and_errors_keep_their_field(pool: ComputePool) -> None:
    assert _run(pool.run("light", abs, -3, tenant="t")) == 3
    with pytest.raises(InvalidOption) as err:
        _run(pool.run("light", _raise_invalid, tenant="t"))
    assert err.value.field == "k"


def _raise_invalid() -> None:
    raise InvalidOption("bad", "k")


def test_the_kill_timeout_stops_a_runaway_task(pool: ComputePool) -> None:
    t0 = time.perf_counter()
    with pytest.raises(TooComplex) as err:
        _run(pool.run("light", time.sleep, 60, tenant="t"))
    assert err.value.limit == "task_timeout_s"
    assert time.perf_counter() - t0 < 10
    assert _run(pool.run("light", abs, -1, tenant="t")) == 1  # a fresh worker serves on


def test_a_dying_worker_is_a_503_not_a_500(pool: ComputePool) -> None:
    with pytest.raises(Unavailable):
        _run(pool.run("heavy", os._exit, 9, tenant="t"))
    assert _run(pool.run("heavy", abs, -2, tenant="t")) == 2


def test_a_gone_client_cancels_the_running_task(pool: ComputePool) -> None:
    async def gone() -> bool:
        return True

    t0 = time.perf_counter()
    with pytest.raises(Unavailable, match="closed"):
        _run(pool.run("heavy", time.sleep, 60, tenant="t", disconnected=gone))
    assert time.perf_counter() - t0 < 2.0
    assert pool.in_flight("heavy") == 0
    assert _run(pool.run("heavy", abs, -4, tenant="t")) == 4


def test_a_full_lane_and_a_tenants_share_are_refused_at_once(pool: ComputePool) -> None:
    async def scenario() -> list[object]:
        slow = [
            asyncio.create_task(pool.run("heavy", time.sleep, 1.0, tenant=f"t{i}"))
            for i in range(3)  # 1 running + 2 queued: the lane is full
        ]
        await asyncio.sleep(0.2)
        out: list[object] = []
        for tenant in ("t9", "t0"):
            try:
                await pool.run("heavy", abs, 1, tenant=tenant)
            except (Overloaded, RateLimited) as exc:
                out.append(exc)
        out.extend(await asyncio.gather(*slow))
        return out

    refused_full, refused_share, *done = _run(scenario())  # type: ignore[misc]
    assert isinstance(refused_full, Overloaded) and refused_full.retry_after_s >= 1
    assert isinstance(refused_share, Overloaded)  # the lane, before the share, is full
    assert done == [None, None, None]

    async def share() -> object:
        held = [
            asyncio.create_task(pool.run("heavy", time.sleep, 0.5, tenant="same")) for _ in range(2)
        ]
        await asyncio.sleep(0.1)
        try:
            await pool.run("heavy", abs, 1, tenant="same")
        except RateLimited as exc:
            result: object = exc
        else:
            result = None
        await asyncio.gather(*held)
        return result

    assert isinstance(_run(share()), RateLimited)


def test_rate_limiter_refills_at_its_rate() -> None:
    rl = RateLimiter(rate=10.0, burst=2)
    rl.take("a")
    rl.take("a")
    with pytest.raises(RateLimited):
        rl.take("a")
    rl.take("b")
    time.sleep(0.15)
    rl.take("a")
