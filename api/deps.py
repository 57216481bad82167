"""FastAPI dependencies: the service context, the caller's tenant, the content type."""

from __future__ import annotations

import hashlib
import hmac
from typing import Annotated

from fastapi import Depends, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer

from api.errors import ApiError
from api.settings import ApiSettings
from services.context import ServiceContext
from services.dispatch import Dispatcher

__all__ = [
    "ANONYMOUS_TENANT",
    "Ctx",
    "Dispatch",
    "Settings",
    "Tenant",
    "get_tenant",
    "require_json",
]

ANONYMOUS_TENANT = "anonymous"
"""The single tenant when no API key is configured."""

_bearer = HTTPBearer(auto_error=False, description="An API key from TCFPP_API_KEYS.")


def _ctx(request: Request) -> ServiceContext:
    ctx: ServiceContext = request.app.state.ctx
    return ctx


def _settings(request: Request) -> ApiSettings:
    s: ApiSettings = request.app.state.settings
    return s


def _dispatch(request: Request) -> Dispatcher:
    d: Dispatcher = request.app.state.dispatcher
    return d


Ctx = Annotated[ServiceContext, Depends(_ctx)]
Settings = Annotated[ApiSettings, Depends(_settings)]
Dispatch = Annotated[Dispatcher, Depends(_dispatch)]


def get_tenant(
    request: Request,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> str:
    """The caller's tenant: the digest of its API key (or the anonymous tenant).

    Every configured key is compared, in constant time, against the presented one, so the
    time taken says nothing about which key (or how much of one) matched.
    """
    digests: list[str] = request.app.state.key_digests
    if not digests:
        return ANONYMOUS_TENANT
    unauthorized = ApiError(
        401,
        "unauthorized",
        "Unauthorized",
        "send an API key as 'Authorization: Bearer <key>'",
        headers={"WWW-Authenticate": "Bearer"},
    )
    if credentials is None or not credentials.credentials:
        raise unauthorized
    presented = hashlib.sha256(credentials.credentials.encode("utf-8")).hexdigest()
    match = None
    for d in digests:
        if hmac.compare_digest(presented, d):
            match = d
    if match is None:
        raise unauthorized
    return "t_" + match[:32]


Tenant = Annotated[str, Depends(get_tenant)]


def require_json(request: Request) -> None:
    """415 unless the body is JSON (``application/json`` or ``+json``)."""
    ctype = request.headers.get("content-type", "")
    media = ctype.split(";", 1)[0].strip().lower()
    if media == "application/json" or media.endswith("+json"):
        return
    raise ApiError(
        415,
        "unsupported-media-type",
        "Unsupported media type",
        f"the body must be application/json, got {media or 'no content type'!r}",
        field="Content-Type",
    )
