"""ASGI middleware: the body-size limit and the request metrics."""

from __future__ import annotations

import json
import time
from typing import Any

import orjson
from prometheus_client import Counter, Histogram
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from api.errors import PROBLEM_JSON

__all__ = ["KNOWN_METHODS", "BodyLimitMiddleware", "MetricsMiddleware"]

KNOWN_METHODS = frozenset(
    {"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "TRACE", "CONNECT"}
)
"""HTTP methods that keep their own metrics label; any other is counted as ``OTHER``, so
invented methods cannot add series without bound."""


def _is_json(scope: Scope) -> bool:
    for name, value in scope.get("headers", []):
        if name == b"content-type":
            media = value.split(b";", 1)[0].strip().lower()
            return media == b"application/json" or media.endswith(b"+json")
    return False


def _json_error(body: bytes) -> str | None:
    """Why ``body`` is not JSON the app can take, or ``None``."""
    try:
        orjson.loads(body)
        return None
    except orjson.JSONDecodeError as exc:
        first = str(exc)
    # orjson is strict JSON; Python's json also takes NaN and Infinity, which the app
    # answers with a 422 naming the field. Whatever else orjson refused fails here too
    # (as ValueError or RecursionError), but cleanly.
    try:
        json.loads(body)
        return None
    except (ValueError, RecursionError):
        return first


async def _send_problem(
    send: Send,
    path: str,
    status: int,
    title: str,
    detail: str,
    slug: str = "body-too-large",
) -> None:
    body = json.dumps(
        {
            "type": f"urn:tcfpp:problem:{slug}",
            "title": title,
            "status": status,
            "detail": detail,
            "instance": path,
            "errors": [{"field": "body", "message": detail}],
        }
    ).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", PROBLEM_JSON.encode()),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


class BodyLimitMiddleware:
    """413 for a body above ``max_bytes``, by its Content-Length or as it streams in; 400
    malformed-json for a JSON body that does not parse.

    The body is buffered (it is at most ``max_bytes``) and replayed to the app, so an
    oversized chunked body is refused before the app sees any of it. A JSON body is
    parsed once here with orjson, which refuses what Python's ``json`` would turn into a
    500 or a generic 400 deep inside the framework: invalid UTF-8, nesting deeper than
    1,024 levels (``json`` recurses until ``RecursionError``), integers too large for a
    double (``json`` parses 4,300 digits, then ``ValueError``). ``per_path`` gives
    other limits for exact paths (``POST /v1/maps`` takes map images).
    """

    def __init__(
        self, app: ASGIApp, max_bytes: int, per_path: dict[str, int] | None = None
    ) -> None:
        self.app = app
        self.default_max_bytes = max_bytes
        self.per_path = dict(per_path or {})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        max_bytes = self.per_path.get(scope.get("path", ""), self.default_max_bytes)
        detail = f"the request body is larger than {max_bytes} bytes"
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_big = int(value) > max_bytes
                except ValueError:
                    too_big = False
                if too_big:
                    await _send_problem(send, scope["path"], 413, "Body too large", detail)
                    return
        chunks: list[bytes] = []
        size = 0
        more = True
        while more:
            msg = await receive()
            if msg["type"] != "http.request":
                break
            chunk = msg.get("body", b"")
            size += len(chunk)
            if size > max_bytes:
                await _send_problem(send, scope["path"], 413, "Body too large", detail)
                return
            chunks.append(chunk)
            more = msg.get("more_body", False)
        body = b"".join(chunks)
        if body and _is_json(scope):
            why = _json_error(body)
            if why is not None:
                detail = f"the body is not valid JSON: {why}"
                await _send_problem(
                    send, scope["path"], 400, "Malformed JSON", detail, slug="malformed-json"
                )
                return
        replayed = False

        async def replay() -> Message:
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class MetricsMiddleware:
    """Counts requests by method, route template and status, and times them."""

    def __init__(self, app: ASGIApp, requests: Counter, latency: Histogram) -> None:
        self.app = app
        self.requests = requests
        self.latency = latency

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        t0 = time.perf_counter()
        status = 500

        async def send_wrapper(msg: Message) -> None:
            nonlocal status
            if msg["type"] == "http.response.start":
                status = int(msg["status"])
            await send(msg)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            route: Any = scope.get("route")
            template = getattr(route, "path", None) or "<unmatched>"
            method = scope.get("method", "")
            if method not in KNOWN_METHODS:
                method = "OTHER"
            self.latency.labels(method, template).observe(time.perf_counter() - t0)
            self.requests.labels(method, template, str(status)).inc()
