"""``GET /v1/policies``: the caller's stored policies, newest first, page by page, against
the real Redis. The policies are written through the store, as a worker writes them."""

from __future__ import annotations

import uuid
from typing import Any

import pytest
import redis

from services.keys import Keys

pytestmark = pytest.mark.service


def _put(ctx: Any, tenant: str) -> str:
    pid = "pol_" + uuid.uuid4().hex
    ctx.policies.put(
        policy_id=pid,
        tenant=tenant,
        job_id="job_" + pid[4:],
        data=b"PK" + pid.encode(),
        metadata={"format": "sb3-zip", "algorithm": "DQN", "seed": 7},
    )
    return pid


def _all_pages(client: Any, headers: dict[str, str], limit: int) -> list[list[str]]:
    pages, token = [], None
    while True:
        params: dict[str, Any] = {"limit": limit}
        if token is not None:
            params["page_token"] = token
        r = client.get("/v1/policies", params=params, headers=headers)
        assert r.status_code == 200, r.text
        body = r.json()
        pages.append([p["id"] for p in body["items"]])
        token = body["next_page_token"]
        if token is None:
            return pages
        assert len(pages) < 20, "the pages never end"


def test_policies_are_listed_newest_first_per_tenant_page_by_page(
    make_client: Any, ctx: Any, redis_url: str
) -> None:
    a_key, b_key = f"list-a-{uuid.uuid4().hex}", f"list-b-{uuid.uuid4().hex}"
    client = make_client(api_keys=f"{a_key},{b_key}")
    alpha, beta = {"Authorization": f"Bearer {a_key}"}, {"Authorization": f"Bearer {b_key}"}
    ta, tb = ("t_" + d[:32] for d in client.app.state.key_digests)
    assert client.get("/v1/policies", headers=alpha).json() == {
        "items": [],
        "next_page_token": None,
    }

    made = [_put(ctx, ta) for _ in range(5)]
    theirs = _put(ctx, tb)
    # Two policies written in the same microsecond share their expiry: the tie is broken
    # by id, and the pages neither repeat nor skip either of them.
    r = redis.Redis.from_url(redis_url)
    key = Keys(ctx.settings.key_prefix).tenant_policies(ta)
    r.zadd(key, {made[2]: r.zscore(key, made[1])})
    tied = sorted([made[1], made[2]], reverse=True)
    newest = [made[4], made[3], *tied, made[0]]

    pages = _all_pages(client, alpha, limit=2)
    assert [len(p) for p in pages] == [2, 2, 1]
    assert [pid for p in pages for pid in p] == newest
    assert _all_pages(client, alpha, limit=5) == [newest]  # no empty page after a full one
    assert _all_pages(client, beta, limit=20) == [[theirs]]

    first = client.get("/v1/policies", params={"limit": 1}, headers=alpha).json()["items"][0]
    assert first["id"] == made[4] and first["job_id"] == "job_" + made[4][4:]
    assert first["seed"] == 7 and first["size_bytes"] == 2 + len(made[4])
    assert first["links"]["self"] == f"/v1/policies/{made[4]}"
    assert first == client.get(f"/v1/policies/{made[4]}", headers=alpha).json()

    # a deleted policy leaves the list; the others stay
    assert client.delete(f"/v1/policies/{made[3]}", headers=alpha).status_code == 204
    assert [pid for p in _all_pages(client, alpha, limit=3) for pid in p] == [
        pid for pid in newest if pid != made[3]
    ]

    # bad input names the field, and lists nothing of anyone's
    for params, field in (
        ({"page_token": "not-a-token"}, "page_token"),
        ({"page_token": "am9iXzE"}, "page_token"),
        ({"limit": 0}, "limit"),
        ({"limit": 101}, "limit"),
    ):
        r = client.get("/v1/policies", params=params, headers=alpha)
        assert r.status_code == 422, (params, r.text)
        assert r.headers["content-type"].startswith("application/problem+json")
        assert field in [e["field"] for e in r.json()["errors"]], r.text
    assert client.get("/v1/policies").status_code == 401
