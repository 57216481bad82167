"""The API's contract as a client sees it: the OpenAPI document, the docs pages and their
local assets, CORS, and pictures of plans. No Redis is needed (its clients connect lazily,
and none of these requests stores anything)."""

from __future__ import annotations

import io
import itertools
import re
import xml.etree.ElementTree as ET
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient
from PIL import Image

from api.app import create_app
from api.settings import ApiSettings
from tcfpp_core.maps import load_map_dict


def _client(**overrides: Any) -> TestClient:
    settings = ApiSettings(
        redis_url="redis://127.0.0.1:6379/0", key_prefix="tcfpp-test-contract:", **overrides
    )
    return TestClient(create_app(settings), raise_server_exceptions=False)


@pytest.fixture(scope="module")
def client() -> TestClient:
    return _client()


@pytest.mark.parametrize("page", ["/docs", "/redoc"])
def test_docs_pages_load_every_asset_from_the_service_itself(client: TestClient, page: str) -> None:
    r = client.get(page)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    refs = re.findall(r"""(?:src|href|spec-url)=["']([^"']+)["']""", r.text)
    refs += re.findall(r"""url:\s*['"]([^'"]+)['"]""", r.text)
    assert not [u for u in refs if re.match(r"(https?:)?//", u)], refs
    assert "/openapi.json" in refs
    scripts = [u for u in refs if u.endswith(".js")]
    assert scripts, r.text
    for url in refs:
        asset = client.get(url)
        assert asset.status_code == 200, url
        assert len(asset.content) > 1000, url  # a real bundle, not a stub


# ---------------------------------------------------------------------------------------
# Pictures
# ---------------------------------------------------------------------------------------


def _pixels(png: bytes) -> np.ndarray:
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _world_to_pixel(img: np.ndarray, problem: dict[str, Any]) -> Any:
    """The world → pixel map, found in the picture itself: the bounding box of the
    obstacles' grey fill is the bounding box of the obstacles' rectangles."""
    grey = (np.abs(img - 115) <= 6).all(axis=2)
    # rows and columns crossing an obstacle's fill; anti-aliased text has a few such pixels
    rows = np.nonzero(grey.sum(axis=1) >= 20)[0]
    cols = np.nonzero(grey.sum(axis=0) >= 20)[0]
    obstacles = problem["map"]["obstacles"]
    x0 = min(o["min"][0] for o in obstacles)
    x1 = max(o["max"][0] for o in obstacles)
    y0 = min(o["min"][1] for o in obstacles)
    y1 = max(o["max"][1] for o in obstacles)
    c0, c1, r0, r1 = cols.min(), cols.max(), rows.min(), rows.max()

    def to_px(x: float, y: float) -> tuple[float, float]:
        col = c0 + (x - x0) / (x1 - x0) * (c1 - c0)
        row = r1 - (y - y0) / (y1 - y0) * (r1 - r0)  # image rows grow downwards
        return row, col

    return to_px, (r0, r1, c0, c1)


def _red(img: np.ndarray) -> np.ndarray:
    return (img[..., 0] > 200) & (img[..., 1] < 70) & (img[..., 2] < 70)


def _dense(path: list[list[float]], step: float = 0.1) -> list[tuple[float, float]]:
    out = []
    for (ax, ay), (bx, by) in itertools.pairwise(path):
        n = max(1, int(np.hypot(bx - ax, by - ay) / step))
        out += [(ax + (bx - ax) * i / n, ay + (by - ay) * i / n) for i in range(n)]
    return [*out, tuple(path[-1])]  # type: ignore[list-item]


def test_accept_png_on_a_reference_path_draws_that_path(client: TestClient) -> None:
    problem = load_map_dict("dots-1")
    answer = client.post("/v1/reference-paths", json=problem).json()
    ref = answer["reference_path"]
    r = client.post("/v1/reference-paths", json=problem, headers={"Accept": "image/png"})
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = _pixels(r.content)
    # the same problem without a path: what the picture adds is the path
    bare = _pixels(client.get("/v1/maps/dots-1", headers={"Accept": "image/png"}).content)
    assert img.shape == bare.shape
    to_px, (r0, r1, c0, c1) = _world_to_pixel(bare, problem)
    new_red = _red(img) & ~_red(bare)
    # every point along the answer's path is drawn in red within 2 px (but where the start
    # marker covers it) ...
    for x, y in _dense(ref):
        if np.hypot(x - ref[0][0], y - ref[0][1]) < 0.3:
            continue
        row, col = to_px(x, y)
        window = new_red[round(row) - 2 : round(row) + 3, round(col) - 2 : round(col) + 3]
        assert window.any(), (x, y, row, col)
    # ... and the red the path added inside the map lies on that path (within 4 px)
    samples = np.array([to_px(x, y) for x, y in _dense(ref, 0.02)])
    rows, cols = np.nonzero(new_red)
    inside = (rows >= r0 - 40) & (rows <= r1 + 40) & (cols >= c0 - 40) & (cols <= c1 + 40)
    pts = np.stack([rows[inside], cols[inside]], axis=1)
    assert len(pts) > 200
    dist = np.sqrt(((pts[:, None, :] - samples[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    assert (dist <= 4.0).mean() > 0.97, np.percentile(dist, [50, 90, 99])
    # a path through the other row would not match: the check can fail
    other = [[1.5, 7.5], [2.8, 6.4], [12.2, 6.4], [13.5, 7.5]]
    misses = 0
    for x, y in _dense(other)[5:-5]:
        row, col = to_px(x, y)
        misses += not new_red[
            round(row) - 2 : round(row) + 3, round(col) - 2 : round(col) + 3
        ].any()
    assert misses > 50


def test_pictures_are_negotiated_by_query_or_accept(client: TestClient) -> None:
    problem = load_map_dict("two-bars-1")
    url = "/v1/reference-paths"
    svg = client.post(url + "?format=svg", json=problem)
    assert svg.status_code == 200 and svg.headers["content-type"].startswith("image/svg+xml")
    root = ET.fromstring(svg.content)
    assert root.tag.endswith("svg") and len(root.findall(".//{http://www.w3.org/2000/svg}path"))
    as_svg = client.post(url, json=problem, headers={"Accept": "image/svg+xml"})
    assert as_svg.headers["content-type"].startswith("image/svg+xml")
    # the query wins; JSON preferred by q-value; no Accept is JSON
    assert (
        client.post(url + "?format=json", json=problem, headers={"Accept": "image/png"})
        .headers["content-type"]
        .startswith("application/json")
    )
    prefers_json = {"Accept": "image/png;q=0.5, application/json"}
    assert client.post(url, json=problem, headers=prefers_json).json()["feasible"] is True
    assert client.post(url, json=problem).json()["feasible"] is True
    # a bad format is a problem naming the field
    bad = client.post(url + "?format=gif", json=problem)
    assert bad.status_code == 422 and bad.json()["errors"][0]["field"] == "format"


def test_an_evaluation_picture_shows_the_path_and_its_tracking(client: TestClient) -> None:
    problem = load_map_dict("dots-1")
    path = [[1.5, 7.5], [2.8, 6.4], [12.2, 6.4], [13.5, 7.5]]
    r = client.post(
        "/v1/evaluations", json={"problem": problem, "path": path}, headers={"Accept": "image/png"}
    )
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    img = _pixels(r.content)
    bare = _pixels(client.get("/v1/maps/dots-1?format=png").content)
    to_px, _ = _world_to_pixel(bare, problem)
    new_red = _red(img) & ~_red(bare)
    # the tracked path (dashed, on top) and the snapshots hide the path in places
    hits = []
    for x, y in _dense(path, 0.25)[2:-2]:
        row, col = to_px(x, y)
        hits.append(new_red[round(row) - 4 : round(row) + 5, round(col) - 4 : round(col) + 5].any())
    assert np.mean(hits) > 0.85, np.mean(hits)
    # the tracked path (blue, dashed) is drawn too
    blue = (img[..., 2] > 150) & (img[..., 0] < 80) & (img[..., 1] > 90) & (img[..., 1] < 150)
    assert blue.sum() > blue.size * 0.0005


def test_an_infeasible_reference_path_is_pictured_without_a_path(client: TestClient) -> None:
    problem = load_map_dict("dots-1")
    problem["cable"]["length"] = 10.0
    answer = client.post("/v1/reference-paths", json=problem).json()
    assert answer["feasible"] is False
    r = client.post("/v1/reference-paths?format=png", json=problem)
    assert r.status_code == 200
    img, bare = _pixels(r.content), _pixels(client.get("/v1/maps/dots-1?format=png").content)
    _, (r0, r1, c0, c1) = _world_to_pixel(bare, problem)
    added = _red(img) & ~_red(bare)
    assert not added[r0:r1, c0:c1].any()


def test_unknown_map_picture_is_404_problem(client: TestClient) -> None:
    r = client.get("/v1/maps/nope?format=png")
    assert r.status_code == 404
    assert r.headers["content-type"].startswith("application/problem+json")


# ---------------------------------------------------------------------------------------
# The OpenAPI document
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def openapi(client: TestClient) -> dict[str, Any]:
    r = client.get("/openapi.json")
    assert r.status_code == 200
    doc: dict[str, Any] = r.json()
    return doc


def _operations(doc: dict[str, Any]) -> list[tuple[str, str, dict[str, Any]]]:
    return [(m, p, op) for p, item in doc["paths"].items() for m, op in item.items()]


def test_operation_ids_are_named_by_hand(openapi: dict[str, Any]) -> None:
    ids = [op["operationId"] for _, _, op in _operations(openapi)]
    assert len(ids) == len(set(ids))
    # FastAPI's generated ids look like create_reference_path_v1_reference_paths_post
    assert not [i for i in ids if re.search(r"_(get|post|put|delete|patch)$|_v1_", i)], ids
    assert {"plan_reference_path", "evaluate_path", "submit_training_job", "get_map"} <= set(ids)


def _undescribed(schema: dict[str, Any], where: str) -> list[str]:
    out = []
    for name, prop in schema.get("properties", {}).items():
        if not prop.get("description"):
            out.append(f"{where}.{name}")
    return out


def test_every_field_and_parameter_is_described(openapi: dict[str, Any]) -> None:
    missing = []
    for name, schema in openapi["components"]["schemas"].items():
        missing += _undescribed(schema, name)
    for method, path, op in _operations(openapi):
        for p in op.get("parameters", []):
            if not p.get("description"):
                missing.append(f"{method} {path} {p['name']}")
    assert not missing, missing


def _resolve(doc: dict[str, Any], node: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in node:
        node = doc["components"]["schemas"][node["$ref"].rsplit("/", 1)[1]]
    return node


def _free_form(doc: dict[str, Any]) -> list[str]:
    """``Schema.field`` of every answer field typed as an object of anything."""
    out = []
    for name, schema in doc["components"]["schemas"].items():
        if not name.endswith("Out") and name != "ProblemDetails":
            continue
        for field, prop in schema.get("properties", {}).items():
            for alt in prop.get("anyOf", [prop]):
                node = alt.get("items", alt) if alt.get("type") == "array" else alt
                if node.get("type") == "object" and not node.get("properties"):
                    extra = node.get("additionalProperties", True)
                    if extra is True or extra == {}:
                        out.append(f"{name}.{field}")
    return out


def test_every_response_is_typed(openapi: dict[str, Any]) -> None:
    loose = []
    for method, path, op in _operations(openapi):
        for status, response in op["responses"].items():
            for media, body in response.get("content", {}).items():
                if media.startswith("image/") or media in ("application/zip", "text/plain"):
                    assert body["schema"] == {"type": "string", "format": "binary"} or (
                        media == "text/plain"
                    )
                    continue
                if media == "text/event-stream":  # a stream of events, each one typed
                    for event in body["schema"]["oneOf"]:
                        data = event["properties"]["data"]
                        assert data["contentMediaType"] == "application/json", event
                        if not _resolve(openapi, data["contentSchema"]).get("properties"):
                            loose.append(f"{method} {path} {status} {media} {event['title']}")
                    continue
                schema = body.get("schema", {})
                if schema.get("type") == "array":
                    schema = schema["items"]
                # a union (GET /v1/maps/{name}: a bundled problem or a stored map) is typed
                # when every alternative is
                for alt in schema.get("anyOf", [schema]):
                    if not _resolve(openapi, alt).get("properties"):
                        loose.append(f"{method} {path} {status} {media}")
    assert not loose, loose
    # no free-form object inside an answer either, but these two, described as copies
    free = sorted(_free_form(openapi))
    assert free == ["LegJobOut.job", "MissionOut.problem"], free
    job = openapi["components"]["schemas"]["TrainingJobOut"]["properties"]
    refs = {k: str(job[k]) for k in ("result", "error", "reference_path", "progress")}
    assert "JobResultOut" in refs["result"] and "JobErrorOut" in refs["error"]
    assert "ReferencePathOut" in refs["reference_path"]


@pytest.mark.parametrize("status", ["401", "404", "409", "413", "415", "422", "429", "503"])
def test_errors_are_declared_as_problem_json(openapi: dict[str, Any], status: str) -> None:
    for method, path, op in _operations(openapi):
        if not path.startswith("/v1/"):
            continue
        response = op["responses"].get(status)
        assert response is not None, (method, path, status)
        content = response["content"]
        assert list(content) == ["application/problem+json"], (method, path, status)
        assert content["application/problem+json"]["schema"]["$ref"].endswith("/ProblemDetails")
        assert content["application/problem+json"]["example"]["status"] == int(status)


def test_examples_are_the_bundled_maps(openapi: dict[str, Any]) -> None:
    op = openapi["paths"]["/v1/reference-paths"]["post"]
    examples = op["requestBody"]["content"]["application/json"]["examples"]
    assert examples["dots-1"]["value"] == load_map_dict("dots-1")
    assert examples["dots-1-s2"]["value"] == load_map_dict("dots-1-s2")
    answer = op["responses"]["200"]["content"]["application/json"]["example"]
    assert answer["feasible"] is True and answer["reference_path"][0] == [1.5, 7.5]
    got = openapi["paths"]["/v1/maps/{name}"]["get"]["responses"]["200"]["content"]
    assert got["application/json"]["example"] == load_map_dict("dots-1")


def test_yen_is_advertised_only_where_it_is_accepted(openapi: dict[str, Any]) -> None:
    def enums(node: Any) -> list[list[Any]]:
        if isinstance(node, dict):
            own = [node["enum"]] if "enum" in node else []
            return own + [e for v in node.values() for e in enums(v)]
        if isinstance(node, list):
            return [e for v in node for e in enums(v)]
        return []

    assert ["default"] in enums(openapi)
    assert not [e for e in enums(openapi) if "yen" in e]
    r = _client().post("/v1/reference-paths?method=yen", json=load_map_dict("two-bars-1"))
    assert r.status_code == 422 and r.json()["errors"][0]["field"] == "method"
    with_yen = _client(allow_yen=True)
    doc = with_yen.get("/openapi.json").json()
    params = doc["paths"]["/v1/reference-paths"]["post"]["parameters"]
    method = next(p for p in params if p["name"] == "method")
    assert method["schema"]["enum"] == ["default", "yen"]
    assert any(p["name"] == "k" for p in params)


# ---------------------------------------------------------------------------------------
# CORS
# ---------------------------------------------------------------------------------------


def test_cors_is_off_by_default(client: TestClient) -> None:
    r = client.options(
        "/v1/maps",
        headers={"Origin": "https://console.example.org", "Access-Control-Request-Method": "GET"},
    )
    assert "access-control-allow-origin" not in r.headers
    assert (
        "access-control-allow-origin"
        not in client.get("/v1/maps", headers={"Origin": "https://console.example.org"}).headers
    )


def test_cors_allows_the_listed_origins_only(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("TCFPP_CORS_ALLOWED_ORIGINS", "https://console.example.org, http://x:1")
    assert ApiSettings().cors_allowed_origins == ["https://console.example.org", "http://x:1"]
    c = _client(cors_allowed_origins=["https://console.example.org"])
    pre = c.options(
        "/v1/reference-paths",
        headers={
            "Origin": "https://console.example.org",
            "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "content-type, authorization",
        },
    )
    assert pre.status_code == 200
    assert pre.headers["access-control-allow-origin"] == "https://console.example.org"
    got = c.get("/v1/maps", headers={"Origin": "https://console.example.org"})
    assert got.headers["access-control-allow-origin"] == "https://console.example.org"
    other = c.get("/v1/maps", headers={"Origin": "https://evil.example.com"})
    assert "access-control-allow-origin" not in other.headers
    denied = c.options(
        "/v1/maps",
        headers={"Origin": "https://evil.example.com", "Access-Control-Request-Method": "GET"},
    )
    assert denied.status_code == 400


def test_an_evaluation_simulates_the_cables_own_links(client: TestClient) -> None:
    problem = load_map_dict("dots-1")
    path = [[1.5, 7.5], [2.8, 6.4], [12.2, 6.4], [13.5, 7.5]]
    got = {}
    for link in (None, 1.0):
        if link is not None:
            problem["cable"]["link_length"] = link
        body = {"problem": problem, "path": path, "record_trace": True}
        r = client.post("/v1/evaluations", json=body)
        assert r.status_code == 200, r.text
        got[link] = r.json()
    assert got[None]["trace"]["link_length"] == 0.2
    assert got[1.0]["trace"]["link_length"] == 1.0
    gaps = np.hypot(*np.diff(np.array(got[1.0]["final_cable"]), axis=0).T)
    assert gaps.max() == pytest.approx(1.0) and len(got[None]["final_cable"]) > 3 * len(gaps)
