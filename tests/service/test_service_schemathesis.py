"""Property-based requests generated from our OpenAPI document (schemathesis): never a 500,
and every answer, the error answers included, conforms to the document: a declared status,
a declared content type, a body that validates against its schema.

Bounded: a few examples per operation. The app under test has a key prefix of its own
with no worker reading its queue, a tiny timestep limit and few obstacles, so a generated
body that happens to be valid costs nothing; its keys are deleted afterwards.
"""

from __future__ import annotations

import uuid
from collections.abc import Iterator
from typing import Any

import pytest
import redis
import schemathesis
from hypothesis import HealthCheck, settings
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
