"""The planning limits at the HTTP edge, strict types, malformed bodies, rate limits and
the metrics' method label, on an app in this process (TestClient; the planning lanes are
real worker processes, started on first use).

No request here is stored, so the app needs no Redis (its clients connect lazily).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api.app import create_app
from api.settings import ApiSettings
from tcfpp_core.maps import load_map_dict
from tools.attacks import many_squares, regular_polygons, wound_cable

DOTS = load_map_dict("dots-1")


def _app(**kw: Any) -> TestClient:
    settings = ApiSettings(
        redis_url="redis://127.0.0.1:6379/0",
        key_prefix="tcfpp-test-limits:",
        light_workers=1,
        heavy_workers=1,
        **kw,
    )
    return TestClient(create_app(settings), raise_server_exceptions=False)


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    with _app() as c:  # the lifespan stops the lanes' processes at the end
        yield c


def _limit(r: Any, limit: str, field: str, slug: str = "limit-exceeded") -> None:
    assert r.status_code == 422, r.text
    body = r.json()
    assert r.headers["content-type"].startswith("application/problem+json")
    assert body["type"] == f"urn:tcfpp:problem:{slug}"
    assert body["errors"][0]["limit"] == limit
    assert body["errors"][0]["field"] == field
    assert limit in body["detail"]


def test_dots1_plans_in_the_light_lane(client: TestClient) -> None:
    r = client.post("/v1/reference-paths", json=DOTS)
    assert r.status_code == 200, r.text
    assert r.json()["feasible"] is True
    assert r.headers["content-type"] == "application/json"


def test_total_vertices_over_the_limit(client: TestClient) -> None:
    _limit(
        client.post("/v1/reference-paths", json=regular_polygons(200, 32)),
        "max_total_vertices",
        "map.obstacles",
    )
    body = {"problem": regular_polygons(200, 32), "path": [[1.0, 1.0], [2.0, 1.0]]}
    _limit(client.post("/v1/evaluations", json=body), "max_total_vertices", "problem.map.obstacles")


def test_cable_nodes_over_the_limit(client: TestClient) -> None:
    _limit(
        client.post("/v1/reference-paths", json=wound_cable(30)), "max_cable_nodes", "cable.nodes"
    )


def test_map_extent_against_resolution(client: TestClient) -> None:
    big = copy.deepcopy(DOTS)
    big["map"]["width"] = 2000.0  # x 15 m at 0.1 m: 3,000,000 cells, within
    assert client.post("/v1/reference-paths", json=big).status_code != 422
    big["map"]["width"] = 3000.0  # 4,500,000 cells
    _limit(client.post("/v1/reference-paths", json=big), "max_grid_cells", "map.width")


def test_requested_candidates_over_the_limit(client: TestClient) -> None:
    from services.limits import PlanningLimits, check_candidates
    from tcfpp_core.exceptions import LimitExceeded

    with pytest.raises(LimitExceeded) as err:
        check_candidates(501, PlanningLimits())
    assert (err.value.limit, err.value.field) == ("max_candidates", "k")
    check_candidates(500, PlanningLimits())
    r = client.post("/v1/reference-paths?k=501", json=DOTS)  # the query's bound says so too
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "k"


def test_a_search_past_its_memory_budget_is_422_too_complex() -> None:
    # a cable just too short: every class up to the bound is enumerated, and there are
    # very many of them between 80 squares
    problem = many_squares(80)
    problem["cable"]["length"] = 70.0
    with _app(max_search_bytes=1 << 20, plan_deadline_s=60.0) as c:
        r = c.post("/v1/reference-paths", json=problem)
    _limit(r, "max_search_bytes", "body", slug="too-complex")


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (("map", "width"), "15", "map.width"),
        (("map", "width"), True, "map.width"),
        (("cable", "length"), "12", "cable.length"),
        (("start", "x"), False, "start.x"),
    ],
)
def test_strict_types_no_coercion(client: TestClient, path: tuple, value: Any, field: str) -> None:
    body = copy.deepcopy(DOTS)
    body[path[0]][path[1]] = value
    r = client.post("/v1/reference-paths", json=body)
    assert r.status_code == 422, r.text
    assert field in [e["field"] for e in r.json()["errors"]]


def test_an_integer_is_a_number(client: TestClient) -> None:
    body = copy.deepcopy(DOTS)
    body["map"]["width"] = int(body["map"]["width"])
    assert client.post("/v1/reference-paths", json=body).status_code == 200


@pytest.mark.parametrize(
    "raw",
    [
        b'{"map": "\xff\xfe"}',
        b"[" * 100_000 + b"]" * 100_000,
        b'{"map": {"width": ' + b"9" * 5000 + b"}}",
    ],
    ids=["invalid-utf8", "nesting-100k", "integer-5000-digits"],
)
def test_malformed_bodies_get_the_malformed_json_type(client: TestClient, raw: bytes) -> None:
    r = client.post(
        "/v1/reference-paths", content=raw, headers={"content-type": "application/json"}
    )
    assert r.status_code == 400, r.text
    assert r.json()["type"] == "urn:tcfpp:problem:malformed-json"


def test_invented_methods_share_one_metrics_label(client: TestClient) -> None:
    for i in range(60):
        client.request(f"INVENTED{i}", "/v1/reference-paths")
    text = client.get("/metrics").text
    methods = {
        line.split('method="', 1)[1].split('"', 1)[0]
        for line in text.splitlines()
        if line.startswith("tcfpp_http_requests_total{")
    }
    assert "OTHER" in methods
    assert not any(m.startswith("INVENTED") for m in methods)


def test_rate_limit_per_tenant_answers_429_with_retry_after() -> None:
    with _app(rate_limit_per_s=0.01, rate_burst=2, api_keys=["alpha", "beta"]) as c:
        a = {"Authorization": "Bearer alpha"}
        codes = [c.post("/v1/reference-paths", json=DOTS, headers=a).status_code for _ in range(3)]
        assert codes == [200, 200, 429]
        r = c.post("/v1/reference-paths", json=DOTS, headers=a)
        assert r.status_code == 429 and int(r.headers["retry-after"]) >= 1
        assert r.json()["type"] == "urn:tcfpp:problem:rate-limited"
        # another tenant has its own bucket
        b = {"Authorization": "Bearer beta"}
        assert c.post("/v1/reference-paths", json=DOTS, headers=b).status_code == 200


def test_a_full_lane_answers_503_with_retry_after() -> None:
    import threading

    with _app(heavy_queue=0, max_heavy_per_tenant=10, plan_deadline_s=30.0) as c:
        slow = json.dumps(many_squares(120, seed=5))
        first: dict[str, Any] = {}

        def heavy() -> None:
            first["r"] = c.post(
                "/v1/reference-paths", content=slow, headers={"content-type": "application/json"}
            )

        t = threading.Thread(target=heavy)
        t.start()
        deadline = 0
        while c.app.state.compute.in_flight("heavy") == 0 and deadline < 200:  # type: ignore[attr-defined]
            threading.Event().wait(0.05)
            deadline += 1
        r = c.post("/v1/reference-paths", json=many_squares(120, seed=6))
        assert r.status_code == 503, r.text
        assert r.json()["type"] == "urn:tcfpp:problem:overloaded"
        assert int(r.headers["retry-after"]) >= 1
        # the light lane is not affected
        assert c.post("/v1/reference-paths", json=DOTS).status_code == 200
        t.join(120)
        assert first["r"].status_code in (200, 422)


def test_simulated_cable_links_over_the_limit(client: TestClient) -> None:
    from services.limits import PlanningLimits

    assert PlanningLimits().max_cable_links == 20_000
    fine = copy.deepcopy(DOTS)
    fine["cable"]["length"] = 150.0
    fine["cable"]["link_length"] = 0.01  # 15,000 links: within
    assert client.post("/v1/reference-paths", json=fine).status_code == 200
    fine["cable"]["length"] = 250.0  # 25,000 links
    _limit(client.post("/v1/reference-paths", json=fine), "max_cable_links", "cable.link_length")
    body = {"problem": fine, "path": [[1.5, 7.5], [2.0, 7.5]]}
    _limit(
        client.post("/v1/evaluations", json=body), "max_cable_links", "problem.cable.link_length"
    )
    # with the simulator's 0.2 m links it is the length that is too long
    long = copy.deepcopy(DOTS)
    long["cable"]["length"] = 4001.0
    _limit(client.post("/v1/reference-paths", json=long), "max_cable_links", "cable.length")
    long["cable"]["link_length"] = 1.0  # 4,001 links of 1 m
    assert client.post("/v1/reference-paths", json=long).status_code == 200
    short = copy.deepcopy(DOTS)
    short["cable"]["length"] = 21.0  # 105 links of 0.2 m
    with _app(max_cable_links=100) as small:  # TCFPP_MAX_CABLE_LINKS
        _limit(small.post("/v1/reference-paths", json=short), "max_cable_links", "cable.length")
