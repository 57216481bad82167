"""RFC 9457 problem responses: the one place that maps errors to HTTP.

Every error answer is ``application/problem+json`` with ``type``, ``title``, ``status``,
``detail``, ``instance`` and, for bad input, ``errors: [{field, message}]`` naming each
offending field as a dotted path (``problem.cable.nodes[0]``).
"""

from __future__ import annotations

import logging
from typing import Any

import redis
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from services.errors import (
    Conflict,
    IdempotencyMismatch,
    NotFound,
    Overloaded,
    QueueFull,
    QuotaExceeded,
    RateLimited,
    ServiceError,
    Unavailable,
)
from tcfpp_core.exceptions import InfeasibleGoal, LimitExceeded, NoPath, TcfppError, TooComplex

__all__ = ["PROBLEM_JSON", "ApiError", "install_error_handlers", "problem_response"]

PROBLEM_JSON = "application/problem+json"
_TYPE = "urn:tcfpp:problem:"

_log = logging.getLogger(__name__)


class ApiError(Exception):
    """An HTTP-level error raised by the edge itself (auth, content type, body size)."""

    def __init__(
        self,
        status: int,
        slug: str,
        title: str,
        detail: str,
        *,
        field: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(detail)
        self.status, self.slug, self.title, self.detail = status, slug, title, detail
        self.field = field
        self.headers = headers or {}


def problem_response(
    request: Request | None,
    status: int,
    slug: str,
    title: str,
    detail: str,
    *,
    errors: list[dict[str, Any]] | None = None,
    headers: dict[str, str] | None = None,
    instance: str | None = None,
) -> JSONResponse:
    """A problem+json response."""
    body: dict[str, Any] = {
        "type": _TYPE + slug,
        "title": title,
        "status": status,
        "detail": detail,
        "instance": instance or (request.url.path if request is not None else None),
    }
    if errors is not None:
        body["errors"] = errors
    return JSONResponse(body, status_code=status, media_type=PROBLEM_JSON, headers=headers)


def _loc_to_field(loc: tuple[Any, ...] | list[Any]) -> str:
    parts = list(loc)
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:]
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        elif str(p).startswith(("function-", "tagged-union")) or p in ("rectangle", "polygon"):
            continue  # pydantic's union branch names are not fields
        else:
            out += ("." if out else "") + str(p)
    return out or "body"


def _validation(request: Request, exc: RequestValidationError) -> JSONResponse:
    errs = exc.errors()
    if any(e.get("type") == "json_invalid" for e in errs):
        e = next(e for e in errs if e.get("type") == "json_invalid")
        detail = f"the body is not valid JSON: {e.get('ctx', {}).get('error', e.get('msg'))}"
        return problem_response(
            request,
            400,
            "malformed-json",
            "Malformed JSON",
            detail,
            errors=[{"field": "body", "message": detail}],
        )
    items = [{"field": _loc_to_field(e.get("loc", ())), "message": e.get("msg", "")} for e in errs]
    detail = "; ".join(f"{i['field']}: {i['message']}" for i in items[:5])
    return problem_response(request, 422, "invalid-input", "Invalid input", detail, errors=items)


def _core(request: Request, exc: TcfppError) -> JSONResponse:
    if isinstance(exc, LimitExceeded | TooComplex):
        too_complex = isinstance(exc, TooComplex)
        body_errors = [{"field": exc.field or "body", "message": exc.message, "limit": exc.limit}]
        resp = problem_response(
            request,
            422,
            "too-complex" if too_complex else "limit-exceeded",
            "Too complex to plan within the limits" if too_complex else "Limit exceeded",
            str(exc),
            errors=body_errors,
        )
        return resp
    if isinstance(exc, InfeasibleGoal):
        slug, title = "infeasible-goal", "Goal unreachable with this cable"
    elif isinstance(exc, NoPath):
        slug, title = "no-path", "No collision-free path"
    else:
        slug, title = "invalid-input", "Invalid input"
    field = exc.field or "body"
    return problem_response(
        request, 422, slug, title, str(exc), errors=[{"field": field, "message": exc.message}]
    )


def _service(request: Request, exc: ServiceError) -> JSONResponse:
    errors = [{"field": exc.field, "message": exc.message}] if exc.field else None
    if isinstance(exc, NotFound):
        return problem_response(request, 404, "not-found", "Not found", exc.message, errors=errors)
    if isinstance(exc, IdempotencyMismatch):
        return problem_response(
            request,
            422,
            "idempotency-key-reused",
            "Idempotency-Key reused",
            exc.message,
            errors=errors,
        )
    if isinstance(exc, Conflict):
        return problem_response(
            request,
            409,
            "conflict",
            "Conflict",
            exc.message,
            errors=errors,
            headers={"Retry-After": "1"},
        )
    if isinstance(exc, RateLimited):
        return problem_response(
            request,
            429,
            "rate-limited",
            "Too many requests",
            exc.message,
            headers={"Retry-After": str(exc.retry_after_s)},
        )
    if isinstance(exc, Overloaded):
        return problem_response(
            request,
            503,
            "overloaded",
            "Planning capacity exhausted",
            exc.message,
            headers={"Retry-After": str(exc.retry_after_s)},
        )
    if isinstance(exc, QueueFull):
        return problem_response(
            request,
            429,
            "too-many-jobs",
            "Too many unfinished jobs",
            exc.message,
            headers={"Retry-After": str(exc.retry_after_s)},
        )
    if isinstance(exc, QuotaExceeded):
        return problem_response(
            request,
            507,
            "storage-quota-exceeded",
            "Policy storage quota exceeded",
            exc.message,
            errors=errors,
        )
    if isinstance(exc, Unavailable):
        return problem_response(
            request,
            503,
            "unavailable",
            "Service unavailable",
            exc.message,
            headers={"Retry-After": "5"},
        )
    return problem_response(request, 400, "bad-request", "Bad request", exc.message, errors=errors)


def _api(request: Request, exc: ApiError) -> JSONResponse:
    errors = [{"field": exc.field, "message": exc.detail}] if exc.field else None
    return problem_response(
        request, exc.status, exc.slug, exc.title, exc.detail, errors=errors, headers=exc.headers
    )


def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    titles = {404: "Not found", 405: "Method not allowed", 415: "Unsupported media type"}
    title = titles.get(exc.status_code, "HTTP error")
    slug = title.lower().replace(" ", "-")
    return problem_response(
        request, exc.status_code, slug, title, str(exc.detail), headers=dict(exc.headers or {})
    )


def _redis(request: Request, exc: Exception) -> JSONResponse:
    _log.warning("redis unavailable: %s", exc)
    return problem_response(
        request,
        503,
        "unavailable",
        "Service unavailable",
        "the job store does not answer",
        headers={"Retry-After": "5"},
    )


def _redis_full(request: Request, exc: Exception) -> JSONResponse:
    _log.warning("redis refused a write: %s", exc)
    return problem_response(
        request,
        503,
        "store-full",
        "Service unavailable",
        "the job store is full (its memory limit is reached); nothing was written",
        headers={"Retry-After": "30"},
    )


def _redis_reply(request: Request, exc: Exception) -> JSONResponse:
    # A write refused inside a Lua script arrives as a script error quoting the OOM reply.
    if "OOM command not allowed" in str(exc):
        return _redis_full(request, exc)
    return _unexpected(request, exc)


def _unexpected(request: Request, exc: Exception) -> JSONResponse:
    _log.exception("unhandled error on %s", request.url.path)
    return problem_response(
        request, 500, "internal-error", "Internal error", "an unexpected error occurred"
    )


def install_error_handlers(app: FastAPI) -> None:
    """Register every handler on ``app``."""
    app.add_exception_handler(RequestValidationError, _validation)  # type: ignore[arg-type]
    app.add_exception_handler(TcfppError, _core)  # type: ignore[arg-type]
    app.add_exception_handler(ServiceError, _service)  # type: ignore[arg-type]
    app.add_exception_handler(ApiError, _api)  # type: ignore[arg-type]
    app.add_exception_handler(StarletteHTTPException, _http)  # type: ignore[arg-type]
    app.add_exception_handler(redis.ConnectionError, _redis)
    app.add_exception_handler(redis.TimeoutError, _redis)
    app.add_exception_handler(redis.exceptions.OutOfMemoryError, _redis_full)
    app.add_exception_handler(redis.ResponseError, _redis_reply)
    app.add_exception_handler(redis.exceptions.BusyLoadingError, _redis)
    app.add_exception_handler(Exception, _unexpected)
