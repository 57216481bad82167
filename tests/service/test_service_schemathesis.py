"""Property-based requests generated from our OpenAPI document (schemathesis): never a 500,
and every answer, the error answers included, conforms to the document: a declared status,
a declared content type, a body that validates against its schema.

Bounded: a few examples per operation. The app under test has a key prefix of its own
with no worker reading its queue, a tiny timestep limit and few obstacles, so a generated
body that happens to be valid costs nothing; its keys are deleted afterwards.

A second run sends the planning operations large problems: schemathesis's bodies with
their obstacle list and deployed cable replaced by generated ones up to the server's
limits (200 obstacles of up to 256 vertices, 1,000 cable nodes and beyond), against an
app with the default limits and a short planning deadline.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from typing import Any

import pytest
import redis
import schemathesis
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import (
    content_type_conformance,
    response_schema_conformance,
    status_code_conformance,
)
from service_helpers import REDIS_HOST, REDIS_PORT

from api.app import create_app
from api.settings import ApiSettings

pytestmark = pytest.mark.service

_PREFIX = f"tcfpp-test-fuzz-{uuid.uuid4().hex[:8]}:"
_URL = f"redis://{REDIS_HOST}:{REDIS_PORT}/0"

# /readyz is rightly 503 here (no worker reads this app's queue); /metrics takes no input.
_SKIPPED = {"/readyz", "/metrics"}

app = create_app(
    ApiSettings(
        redis_url=_URL,
        key_prefix=_PREFIX,
        queue="fuzz",
        max_timesteps=500,
        max_obstacles=8,
        max_active_jobs_per_tenant=3,
    )
)
schema = schemathesis.openapi.from_asgi("/openapi.json", app)

_CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
]


@pytest.fixture(scope="module", autouse=True)
def _cleanup() -> Iterator[None]:
    yield
    r = redis.Redis.from_url(_URL)
    keys = list(r.scan_iter(match=_PREFIX + "*", count=500))
    if keys:
        r.delete(*keys)


@schema.parametrize()
@settings(
    max_examples=10,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    derandomize=True,
)
def test_generated_requests_never_get_a_server_error(case: Any) -> None:
    if case.path in _SKIPPED:
        return
    response = case.call()
    assert response.status_code < 500, (case.method, case.path, response.text[:500])
    if response.status_code >= 400:
        assert response.headers["content-type"][0].startswith("application/problem+json")
    case.validate_response(response, checks=_CHECKS)


large_app = create_app(
    ApiSettings(
        redis_url=_URL,
        key_prefix=_PREFIX,
        queue="fuzz",
        max_timesteps=500,
        plan_deadline_s=2.0,
        task_timeout_s=20.0,
        light_workers=1,
        heavy_workers=1,
        heavy_queue=2,
    )
)


def _without_examples(node: Any) -> Any:
    if isinstance(node, dict):
        return {
            k: _without_examples(v) for k, v in node.items() if k not in ("example", "examples")
        }
    if isinstance(node, list):
        return [_without_examples(v) for v in node]
    return node


# This test's bodies come from its own strategies (schemathesis refuses to combine them
# with the document's examples), so its app serves the document without examples.
large_app.openapi_schema = _without_examples(large_app.openapi())
large_schema = schemathesis.openapi.from_asgi("/openapi.json", large_app).include(
    path_regex="^/v1/(reference-paths|evaluations)$"
)

_coord = st.floats(min_value=-1.0, max_value=70.0, allow_nan=False)
_point = st.tuples(_coord, _coord).map(list)
_rectangle = st.tuples(_coord, _coord, st.floats(0.01, 3.0), st.floats(0.01, 3.0)).map(
    lambda t: {"type": "rectangle", "min": [t[0], t[1]], "max": [t[0] + t[2], t[1] + t[3]]}
)
_polygon = st.lists(_point, min_size=3, max_size=256).map(
    lambda v: {"type": "polygon", "vertices": v}
)
_obstacles = st.one_of(
    st.lists(_rectangle, min_size=50, max_size=200),
    st.lists(st.one_of(_rectangle, _polygon), min_size=1, max_size=200),
)
_nodes = st.one_of(st.none(), st.lists(_point, min_size=2, max_size=1200))


@large_schema.parametrize()
@large_schema.given(obstacles=_obstacles, nodes=_nodes)
@settings(
    max_examples=8,
    deadline=None,
    suppress_health_check=list(HealthCheck),
    derandomize=True,
)
def test_large_generated_problems_never_get_a_server_error(
    case: Any, obstacles: list[Any], nodes: list[Any] | None
) -> None:
    body = case.body
    problem = body.get("problem") if isinstance(body, dict) and "problem" in body else body
    if isinstance(problem, dict) and isinstance(problem.get("map"), dict):
        problem["map"]["obstacles"] = obstacles
        if isinstance(problem.get("cable"), dict):
            if nodes is None:
                problem["cable"].pop("nodes", None)
            else:
                problem["cable"]["nodes"] = nodes
    response = case.call()
    assert response.status_code < 500, (case.method, case.path, response.text[:500])
    if response.status_code >= 400:
        assert response.headers["content-type"][0].startswith("application/problem+json")
