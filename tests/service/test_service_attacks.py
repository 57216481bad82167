"""Expensive but well-formed requests against a real ``tcfpp serve``: none takes it down.

One ``tcfpp serve`` (API only, on the session's Redis, three API keys given as a JSON
list) serves the module. For each attack the test states its bounds and checks them:

* a 4xx or 503 within a stated time (or a 200, where the request is legitimate);
* never a 500;
* peak memory, sampled by RSS every 50 ms while the attack runs: the API process under
  ``API_RSS_BOUND``, the API with its planning processes under ``TREE_RSS_BOUND``
  (before these bounds, one such request held 5 GB);
* ``dots-1`` still plans afterwards, within ``LIGHT_BOUND_S``.

Times are generous upper bounds for a loaded 2-core machine, not measurements; the
figures are in ``docs/service.md`` (``benchmarks/http_load.py --isolation``).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import psutil
import pytest
from service_helpers import free_port, start_serve, stop_serve

from tcfpp_core.maps import load_map_dict
from tools.attacks import many_squares, regular_polygons, wound_cable

pytestmark = pytest.mark.service

KEYS = ["alpha-key", "beta-key", "gamma-key"]
DOTS = load_map_dict("dots-1")
DEADLINE_S = 4.0
"""The planning deadline the server under test runs with (TCFPP_PLAN_DEADLINE_S)."""
TASK_TIMEOUT_S = 15.0
"""Its kill timeout (TCFPP_TASK_TIMEOUT_S)."""

API_RSS_BOUND = 400 * 2**20
TREE_RSS_BOUND = 2560 * 2**20
LIGHT_BOUND_S = 2.0
REFUSAL_BOUND_S = 3.0


@dataclass
class Serve:
    proc: subprocess.Popen[bytes]
    url: str
    log: Path

    def client(self, key: str = KEYS[0], timeout: float = 60.0) -> httpx.Client:
        return httpx.Client(
            base_url=self.url, timeout=timeout, headers={"Authorization": f"Bearer {key}"}
        )


class PeakRss(threading.Thread):
    """Samples the RSS of a process and of its children every 50 ms."""

    def __init__(self, pid: int) -> None:
        super().__init__(daemon=True)
        self.root = psutil.Process(pid)
        self.api_peak = 0
        self.tree_peak = 0
        self._done = threading.Event()

    def run(self) -> None:
        while not self._done.is_set():
            try:
                api = self.root.memory_info().rss
                tree = api
                for c in self.root.children(recursive=True):
                    with contextlib.suppress(psutil.Error):
                        tree += c.memory_info().rss
            except psutil.Error:
                return
            self.api_peak = max(self.api_peak, api)
            self.tree_peak = max(self.tree_peak, tree)
            self._done.wait(0.05)

    def __enter__(self) -> PeakRss:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._done.set()
        self.join(5)
        assert self.api_peak < API_RSS_BOUND, f"API RSS peak {self.api_peak / 2**20:.0f} MiB"
        assert self.tree_peak < TREE_RSS_BOUND, f"tree RSS peak {self.tree_peak / 2**20:.0f} MiB"


@pytest.fixture(scope="module")
def serve(service_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory) -> Iterator[Serve]:
    port = free_port()
    log = tmp_path_factory.mktemp("attacks") / "serve.log"
    env = {k: v for k, v in os.environ.items() if not k.startswith("TCFPP_")}
    env.update(
        service_env,
        TCFPP_PORT=str(port),
        TCFPP_API_KEYS=json.dumps(KEYS),
        TCFPP_PLAN_DEADLINE_S=str(DEADLINE_S),
        TCFPP_TASK_TIMEOUT_S=str(TASK_TIMEOUT_S),
        TCFPP_LIGHT_WORKERS="2",
    )
    proc = start_serve(env, port, log)
    url = f"http://127.0.0.1:{port}"
    s = Serve(proc, url, log)
    with s.client() as c:  # warm both light workers
        for _ in range(4):
            assert c.post("/v1/reference-paths", json=DOTS).status_code == 200
    yield s
    stop_serve(proc)
    assert "Traceback" not in log.read_text(), log.read_text()[-3000:]


def _dots_ok(s: Serve) -> float:
    """``dots-1`` plans; returns the time it took [s]."""
    with s.client() as c:
        t0 = time.perf_counter()
        r = c.post("/v1/reference-paths", json=DOTS)
        dt = time.perf_counter() - t0
    assert r.status_code == 200, r.text
    assert r.json()["feasible"] is True
    assert dt < LIGHT_BOUND_S, f"dots-1 took {dt:.2f} s"
    return dt


def _problem(r: httpx.Response, status: int, slug: str) -> dict[str, Any]:
    assert r.status_code == status, r.text[:500]
    assert r.headers["content-type"].startswith("application/problem+json")
    body: dict[str, Any] = r.json()
    assert body["type"] == f"urn:tcfpp:problem:{slug}", body
    return body


def _in_flight(s: Serve, lane: str) -> int:
    text = httpx.get(s.url + "/metrics", timeout=5).text
    for line in text.splitlines():
        if line.startswith(f'tcfpp_compute_in_flight{{lane="{lane}"}}'):
            return int(float(line.split()[-1]))
    raise AssertionError("no tcfpp_compute_in_flight gauge")


def test_json_list_of_keys_gives_each_key_its_tenant(serve: Serve) -> None:
    for key in KEYS:
        with serve.client(key) as c:
            assert c.get("/v1/training-jobs").status_code == 200
    for wrong in ('["alpha-key"', '"beta-key"]'):
        with serve.client(wrong) as c:
            assert c.get("/v1/training-jobs").status_code == 401


def test_wound_cable_on_200_squares_is_refused_by_its_node_limit(serve: Serve) -> None:
    body = json.dumps(wound_cable(30)).encode()
    assert len(body) > 50_000  # the 56 kB request of the report
    with PeakRss(serve.proc.pid), serve.client() as c:
        t0 = time.perf_counter()
        r = c.post(
            "/v1/reference-paths", content=body, headers={"content-type": "application/json"}
        )
        dt = time.perf_counter() - t0
    err = _problem(r, 422, "limit-exceeded")["errors"][0]
    assert (err["field"], err["limit"]) == ("cable.nodes", "max_cable_nodes")
    assert dt < REFUSAL_BOUND_S
    _dots_ok(serve)


def test_wound_cable_within_the_limits_ends_within_its_budget(serve: Serve) -> None:
    # 642 cable nodes, 792 vertices: within every limit, so the search budget decides.
    with PeakRss(serve.proc.pid), serve.client() as c:
        t0 = time.perf_counter()
        r = c.post("/v1/reference-paths", json=wound_cable(10, 64))
        dt = time.perf_counter() - t0
    if r.status_code != 200:
        err = _problem(r, 422, "too-complex")["errors"][0]
        assert err["limit"] in ("max_search_bytes", "deadline_s", "task_timeout_s")
    assert dt < TASK_TIMEOUT_S + 5.0
    _dots_ok(serve)


def test_200_regular_32_gons_are_refused_by_the_vertex_limit(serve: Serve) -> None:
    body = json.dumps(regular_polygons(200, 32)).encode()
    assert len(body) > 100_000
    with PeakRss(serve.proc.pid), serve.client() as c:
        t0 = time.perf_counter()
        r = c.post(
            "/v1/reference-paths", content=body, headers={"content-type": "application/json"}
        )
        dt = time.perf_counter() - t0
    err = _problem(r, 422, "limit-exceeded")["errors"][0]
    assert (err["field"], err["limit"]) == ("map.obstacles", "max_total_vertices")
    assert "6400" in err["message"]
    assert dt < REFUSAL_BOUND_S
    _dots_ok(serve)


def test_a_heavy_request_does_not_hold_up_a_light_one(serve: Serve) -> None:
    out: dict[str, httpx.Response] = {}

    def heavy() -> None:
        with serve.client(KEYS[1]) as c:
            out["r"] = c.post("/v1/reference-paths", json=many_squares(200, seed=11))

    with PeakRss(serve.proc.pid):
        t = threading.Thread(target=heavy)
        t.start()
        deadline = time.monotonic() + 10
        while _in_flight(serve, "heavy") == 0:
            assert time.monotonic() < deadline
            time.sleep(0.05)
        light = [_dots_ok(serve) for _ in range(5)]
        t0 = time.perf_counter()
        assert httpx.get(serve.url + "/healthz", timeout=5).status_code == 200
        assert time.perf_counter() - t0 < 0.5
        busy = _in_flight(serve, "heavy")
        t.join(TASK_TIMEOUT_S + 30)
    assert busy == 1, "the heavy request finished before the light ones were timed"
    assert max(light) < LIGHT_BOUND_S
    assert out["r"].status_code in (200, 422), out["r"].text[:300]


def test_45_concurrent_heavy_requests_get_refused_quickly_not_queued(serve: Serve) -> None:
    results: list[tuple[int, float, str | None]] = []
    lock = threading.Lock()

    def one(i: int) -> None:
        key = KEYS[i % len(KEYS)]
        if i % 2:
            body: dict[str, Any] = {
                "problem": many_squares(150, seed=100 + i),
                "path": [[1.0, 1.0], [60.0, 1.0]] * 200,
            }
            route = "/v1/evaluations"
        else:
            body, route = many_squares(150, seed=100 + i), "/v1/reference-paths"
        with serve.client(key, timeout=120) as c:
            t0 = time.perf_counter()
            r = c.post(route, json=body)
            dt = time.perf_counter() - t0
        with lock:
            results.append((r.status_code, dt, r.headers.get("retry-after")))

    with PeakRss(serve.proc.pid):
        threads = [threading.Thread(target=one, args=(i,)) for i in range(45)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        light = _dots_ok(serve)
        t0 = time.perf_counter()
        assert httpx.get(serve.url + "/healthz", timeout=5).status_code == 200
        health = time.perf_counter() - t0
        for t in threads:
            t.join(180)
    codes = [c for c, _, _ in results]
    assert len(codes) == 45 and 500 not in codes
    assert set(codes) <= {200, 422, 429, 503}, codes
    refused = [(c, dt, ra) for c, dt, ra in results if c in (429, 503)]
    assert len(refused) >= 20  # the heavy lane holds 1 running + 8 queued
    assert all(ra is not None and int(ra) >= 1 for _, _, ra in refused)
    assert max(dt for _, dt, _ in refused) < REFUSAL_BOUND_S + 2.0
    assert light < LIGHT_BOUND_S and health < 0.5
    _dots_ok(serve)


def test_abandoned_heavy_requests_are_dropped(serve: Serve) -> None:
    with PeakRss(serve.proc.pid):
        for i in range(3):
            with serve.client(KEYS[2], timeout=0.5) as c, pytest.raises(httpx.ReadTimeout):
                c.post("/v1/reference-paths", json=many_squares(200, seed=300 + i))
        # the server notices within its poll interval and kills the running task
        deadline = time.monotonic() + 5.0
        while _in_flight(serve, "heavy"):
            assert time.monotonic() < deadline, "abandoned tasks still computing"
            time.sleep(0.1)
    _dots_ok(serve)
    # and the heavy lane serves the next caller at once (a fresh worker process)
    with serve.client(KEYS[2]) as c:
        t0 = time.perf_counter()
        r = c.post("/v1/evaluations", json={"problem": DOTS, "path": [[1.5, 7.5], [3.0, 7.5]]})
        assert r.status_code == 200, r.text
        assert time.perf_counter() - t0 < 20.0


def test_four_large_maps_keep_memory_bounded(serve: Serve) -> None:
    with PeakRss(serve.proc.pid) as peak, serve.client() as c:
        for seed in range(4):
            r = c.post("/v1/reference-paths", json=many_squares(100, seed=500 + seed))
            assert r.status_code in (200, 422), r.text[:300]
    assert peak.api_peak < API_RSS_BOUND
    _dots_ok(serve)


def test_invented_http_methods_add_no_metrics_series(serve: Serve) -> None:
    def series() -> set[str]:
        """The label sets of the request metrics (a histogram's buckets are one)."""
        text = httpx.get(serve.url + "/metrics", timeout=5).text
        out = set()
        for ln in text.splitlines():
            if ln.startswith("tcfpp_http"):
                labels = re.findall(r'(\w+)="([^"]*)"', ln)
                out.add(",".join(f"{k}={v}" for k, v in labels if k != "le"))
        return out

    with serve.client() as c:
        c.request("PROPFIND", "/v1/maps")  # known to the HTTP parser, not to the API
        series()  # so that /metrics itself is counted already
        before = series()
        for i in range(300):
            r = c.request(["PROPFIND", "MKCOL", "PURGE", f"X{i}"][i % 4], f"/v1/maps/{i}")
            assert r.status_code < 500
    added = series() - before
    assert len(added) <= 4, sorted(added)[:10]
    assert all("method=OTHER" in s for s in added), added
    _dots_ok(serve)


@pytest.mark.parametrize(
    "raw",
    [b'{"map": "\xff"}', b"[" * 100_000 + b"]" * 100_000, b'{"cable": ' + b"7" * 5000 + b"}"],
    ids=["invalid-utf8", "nesting-100k", "integer-5000-digits"],
)
def test_malformed_bodies_get_the_malformed_json_type(serve: Serve, raw: bytes) -> None:
    with serve.client() as c:
        t0 = time.perf_counter()
        r = c.post("/v1/reference-paths", content=raw, headers={"content-type": "application/json"})
        assert time.perf_counter() - t0 < 1.0
    _problem(r, 400, "malformed-json")
    _dots_ok(serve)


def test_tiny_radii_answer_alike_and_coercion_is_refused(serve: Serve) -> None:
    with serve.client() as c:
        answers = []
        for radius in (1e-12, 1e-9):
            r = c.post("/v1/reference-paths", json={**DOTS, "robot": {"radius": radius}})
            assert r.status_code == 200
            answers.append(r.json())
        assert answers[0]["feasible"] is True and answers[0]["proof"] is None
        for key in ("feasible", "proof", "h_signature", "complete"):
            assert answers[0][key] == answers[1][key], key
        assert answers[0]["length"] == pytest.approx(answers[1]["length"], abs=1e-6)
        for value in ("15", True):
            bad = {**DOTS, "map": {**DOTS["map"], "width": value}}
            err = _problem(c.post("/v1/reference-paths", json=bad), 422, "invalid-input")
            assert "map.width" in [e["field"] for e in err["errors"]]
