"""The API's contract as a client sees it: the OpenAPI document, the docs pages and their
local assets, CORS, and pictures of plans. No Redis is needed (its clients connect lazily,
and none of these requests stores anything)."""

from __future__ import annotations

import re
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api.app import create_app
from api.settings import ApiSettings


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
