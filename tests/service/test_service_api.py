"""The HTTP API against a real Redis and a real worker: auth, tenants, idempotency, limits,
pagination, restarts, health and metrics."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from typing import Any

import httpx
import pytest
from service_helpers import ROOT, TINY_PROBLEM, free_port, tiny_training, wait_for

from tcfpp_core.learning.params import DQNParams

pytestmark = pytest.mark.service

PROBLEM_JSON = "application/problem+json"


def _body(timesteps: int = 1000, seed: int = 0) -> dict[str, Any]:
    return {"problem": TINY_PROBLEM, "training": tiny_training(timesteps, seed=seed)}


def _assert_problem(r: Any, status: int) -> dict:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith(PROBLEM_JSON)
    body = r.json()
    assert body["status"] == status
    for key in ("type", "title", "detail", "instance"):
        assert body[key], key
    return body


def test_idempotency_key_same_body_same_job_other_body_422(client: Any, worker: Any) -> None:
    key = {"Idempotency-Key": "order-42"}
    a = client.post("/v1/training-jobs", json=_body(), headers=key)
    b = client.post("/v1/training-jobs", json=_body(), headers=key)
    assert a.status_code == b.status_code == 202
    assert a.json()["id"] == b.json()["id"]
    assert b.headers["idempotent-replayed"] == "true"
    assert a.headers["location"] == b.headers["location"]

    c = client.post("/v1/training-jobs", json=_body(seed=1), headers=key)
    body = _assert_problem(c, 422)
    assert body["errors"][0]["field"] == "Idempotency-Key"

    # Without the key, the same body is a new job.
    d = client.post("/v1/training-jobs", json=_body())
    assert d.json()["id"] != a.json()["id"]
    for job in (a.json(), d.json()):
        wait_for(client, job["id"], lambda j: j["status"] in ("succeeded", "failed"))


def test_api_keys_401_and_tenant_isolation(make_client: Any, worker: Any) -> None:
    client = make_client(api_keys="alpha-key,beta-key")
    alpha = {"Authorization": "Bearer alpha-key"}
    beta = {"Authorization": "Bearer beta-key"}

    for headers in ({}, {"Authorization": "Bearer wrong"}, {"Authorization": "Basic YTpi"}):
        r = client.get("/v1/training-jobs", headers=headers)
        _assert_problem(r, 401)
        assert r.headers["www-authenticate"] == "Bearer"
    _assert_problem(client.get("/v1/maps"), 401)
    _assert_problem(client.post("/v1/reference-paths", json=TINY_PROBLEM), 401)
    assert client.get("/healthz").status_code == 200  # operations endpoints stay open

    # The same Idempotency-Key in two tenants names two different jobs.
    key = {"Idempotency-Key": "shared"}
    ja = client.post("/v1/training-jobs", json=_body(), headers={**alpha, **key}).json()
    jb = client.post("/v1/training-jobs", json=_body(), headers={**beta, **key}).json()
    assert ja["id"] != jb["id"]

    _assert_problem(client.get(f"/v1/training-jobs/{ja['id']}", headers=beta), 404)
    _assert_problem(client.delete(f"/v1/training-jobs/{ja['id']}", headers=beta), 404)
    ids_b = [j["id"] for j in client.get("/v1/training-jobs", headers=beta).json()["items"]]
    assert ja["id"] not in ids_b and jb["id"] in ids_b

    done = wait_for(
        client, ja["id"], lambda j: j["status"] in ("succeeded", "failed"), headers=alpha
    )
    assert done["status"] == "succeeded", done["error"]
    pid = done["result"]["policy_id"]
    assert client.get(f"/v1/policies/{pid}", headers=alpha).status_code == 200
    for path in (f"/v1/policies/{pid}", f"/v1/policies/{pid}/download"):
        _assert_problem(client.get(path, headers=beta), 404)
    _assert_problem(client.post(f"/v1/policies/{pid}/rollout", headers=beta), 404)
    wait_for(client, jb["id"], lambda j: j["status"] != "queued", headers=beta)


def test_queue_limit_429_with_retry_after(make_client: Any, worker: Any) -> None:
    client = make_client(api_keys="gamma-key", max_active_jobs_per_tenant=1)
    h = {"Authorization": "Bearer gamma-key"}
    first = client.post("/v1/training-jobs", json=_body(200_000), headers=h)
    assert first.status_code == 202
    r = client.post("/v1/training-jobs", json=_body(1000), headers=h)
    _assert_problem(r, 429)
    assert int(r.headers["retry-after"]) > 0
    # Once the first job ends, the tenant may submit again.
    client.delete(f"/v1/training-jobs/{first.json()['id']}", headers=h)
    wait_for(client, first.json()["id"], lambda j: j["status"] == "cancelled", headers=h)
    again = client.post("/v1/training-jobs", json=_body(1000), headers=h)
    assert again.status_code == 202
    client.delete(f"/v1/training-jobs/{again.json()['id']}", headers=h)


def test_list_newest_first_filter_and_opaque_page_tokens(make_client: Any, ctx: Any) -> None:
    import hashlib

    client = make_client(api_keys="delta-key")
    h = {"Authorization": "Bearer delta-key"}
    tenant = "t_" + hashlib.sha256(b"delta-key").hexdigest()[:32]
    ids = []
    for i in range(7):  # records made directly in the store: no worker needed
        rec, _ = ctx.jobs.create(
            tenant=tenant,
            problem=TINY_PROBLEM,
            # as submit_job stores them: every DQN setting, no reference path yet
            training={**DQNParams(total_timesteps=10).to_dict(), "seed": i},
            reference=None,
            time_limit_s=10.0,
            idempotency_key_hash=None,
            body_hash=str(i),
            max_active=0,
        )
        ids.append(rec.id)
        time.sleep(0.002)
    for job_id in ids[::2]:
        ctx.jobs.cancel(job_id, tenant)  # queued -> cancelled

    seen: list[str] = []
    token = None
    pages = 0
    while True:
        params: dict[str, Any] = {"limit": 3}
        if token:
            params["page_token"] = token
        page = client.get("/v1/training-jobs", params=params, headers=h).json()
        seen += [j["id"] for j in page["items"]]
        pages += 1
        token = page["next_page_token"]
        if not token:
            break
    assert seen == ids[::-1]
    assert pages >= 3

    cancelled = client.get(
        "/v1/training-jobs", params={"status": "cancelled", "limit": 100}, headers=h
    ).json()
    assert [j["id"] for j in cancelled["items"]] == ids[::2][::-1]
    queued = client.get("/v1/training-jobs", params={"status": "queued"}, headers=h).json()
    assert [j["id"] for j in queued["items"]] == ids[1::2][::-1]

    for bad in ("zzz", "AAAA", "%%%", "MDAwMDAwMDAwMDAwMDAwMDA6am9iX3g"):
        r = client.get("/v1/training-jobs", params={"page_token": bad}, headers=h)
        assert _assert_problem(r, 422)["errors"][0]["field"] == "page_token"
    r = client.get("/v1/training-jobs", params={"status": "done"}, headers=h)
    _assert_problem(r, 422)


def _uvicorn(env: dict[str, str], port: int) -> subprocess.Popen[bytes]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "--factory", "api.app:create_app",
         "--host", "127.0.0.1", "--port", str(port), "--no-access-log"],
        cwd=ROOT,
        env={**os.environ, **env},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/healthz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.1)
    proc.kill()
    raise RuntimeError("uvicorn did not start")


def test_job_records_survive_an_api_process_restart(
    service_env: dict[str, str], worker: Any
) -> None:
    port = free_port()
    api = _uvicorn(service_env, port)
    base = f"http://127.0.0.1:{port}"
    try:
        job = httpx.post(f"{base}/v1/training-jobs", json=_body(), timeout=30).json()
        assert job["status"] in ("queued", "running")
    finally:
        api.send_signal(signal.SIGKILL)  # no clean shutdown at all
        api.wait(10)
    port2 = free_port()
    api2 = _uvicorn(service_env, port2)
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port2}", timeout=30) as c2:
            final = wait_for(c2, job["id"], lambda j: j["status"] in ("succeeded", "failed"))
            assert final["status"] == "succeeded", final["error"]
            assert final["created_at"] == job["created_at"]
            assert final["training"] == job["training"]
            listed = [j["id"] for j in c2.get("/v1/training-jobs").json()["items"]]
            assert job["id"] in listed
            pid = final["result"]["policy_id"]
            assert c2.get(f"/v1/policies/{pid}/download").status_code == 200
    finally:
        api2.terminate()
        api2.wait(10)


def test_readyz_needs_redis_and_a_worker(
    make_client: Any, worker: Any, service_env: dict[str, str]
) -> None:
    r = make_client().get("/readyz")
    assert r.status_code == 200, r.text
    assert r.json()["checks"]["workers"] >= 1
    # Under a prefix of its own, the broker is one that no worker reads.
    lonely = make_client(key_prefix=service_env["TCFPP_KEY_PREFIX"] + "no-workers:")
    r = lonely.get("/readyz")
    assert r.status_code == 503
    assert r.json()["checks"] == {"redis": True, "workers": 0}
    dead = make_client(redis_url="redis://127.0.0.1:1/0")
    r = dead.get("/readyz")
    assert r.status_code == 503 and r.json()["checks"]["redis"] is False
    r = dead.get("/v1/training-jobs")
    _assert_problem(r, 503)


def test_metrics_count_requests_by_route_and_jobs_by_state(client: Any) -> None:
    client.get("/v1/maps")
    client.get("/v1/training-jobs/job_" + "0" * 32)
    text = client.get("/metrics").text
    assert 'tcfpp_http_requests_total{method="GET",route="/v1/maps",status="200"} 1.0' in text
    assert (
        'tcfpp_http_requests_total{method="GET",route="/v1/training-jobs/{job_id}",'
        'status="404"} 1.0'
    ) in text
    assert 'tcfpp_http_request_duration_seconds_bucket{le="0.005",method="GET"' in text
    for state in ("queued", "running", "succeeded", "failed", "cancelled"):
        assert f'tcfpp_jobs{{state="{state}"}}' in text
    assert "tcfpp_queue_depth " in text


_CONCURRENT_PLANS = """
import threading
from services.planning import reference_path
from tcfpp_core.maps import list_maps, load_map_dict
bodies = [load_map_dict(m.name) for m in list_maps()]
def run(i):
    for k in range(30):
        reference_path(bodies[(i + k) % len(bodies)], max_obstacles=200)
threads = [threading.Thread(target=run, args=(i,)) for i in range(8)]
for t in threads: t.start()
for t in threads: t.join()
print("ok")
"""


def test_concurrent_reference_paths_in_one_process_do_not_crash_it() -> None:
    # The route runs in FastAPI's thread pool. The core shares cached prepared geometries
    # between calls and concurrent queries crashed the process (SIGSEGV) until the core
    # serialised queries on them (VisibilityGraph._geos_lock). Run in a subprocess: a
    # crash must fail this test, not kill the test run.
    r = subprocess.run(
        [sys.executable, "-c", _CONCURRENT_PLANS],
        cwd=ROOT,
        capture_output=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr.decode()[-2000:]
    assert r.stdout.strip() == b"ok"
