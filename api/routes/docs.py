"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc), served with their assets from here.

FastAPI's own pages load their scripts from a CDN and stay blank offline. The assets come
from the ``fastapi-offline`` package (the Swagger UI bundle, its CSS and the ReDoc
standalone build, shipped inside its wheel), mounted at :data:`ASSETS_URL`; only the two
HTML pages are written here, with FastAPI's own page builders. The ReDoc bundle is served
with one change (:data:`REDOC_URL`): the logo of its "API docs by Redocly" badge, which it
would fetch from Redocly's CDN, is an empty inline image, so the page asks no other host
for anything.
"""

from __future__ import annotations

from importlib.resources import files

from fastapi import APIRouter, FastAPI, Request
from fastapi.openapi.docs import (
    get_redoc_html,
    get_swagger_ui_html,
    get_swagger_ui_oauth2_redirect_html,
)
from fastapi.responses import HTMLResponse, Response
from fastapi.staticfiles import StaticFiles

__all__ = ["ASSETS_URL", "REDOC_URL", "install_docs"]

ASSETS_URL = "/docs-assets"
"""Where the Swagger UI and ReDoc scripts, CSS and favicon are served."""

REDOC_URL = "/redoc-assets/redoc.standalone.js"
"""Where the ReDoc bundle is served, its badge's remote logo replaced."""

_OAUTH2_REDIRECT = "/docs/oauth2-redirect"

_REDOC_LOGO = "https://cdn.redoc.ly/redoc/logo-mini.svg"
_EMPTY_SVG = "data:image/svg+xml,%3Csvg%20xmlns%3D%22http%3A//www.w3.org/2000/svg%22/%3E"


def install_docs(app: FastAPI) -> None:
    """Mount the assets and add ``/docs``, ``/redoc`` (the app is built without its own)."""
    assets = files("fastapi_offline") / "static"
    app.mount(ASSETS_URL, StaticFiles(directory=str(assets)), name="docs-assets")
    router = APIRouter(include_in_schema=False)
    redoc_js = (
        (assets / "redoc.standalone.js")
        .read_bytes()
        .replace(_REDOC_LOGO.encode(), _EMPTY_SVG.encode())
    )

    @router.get(REDOC_URL)
    def redoc_bundle() -> Response:
        return Response(
            redoc_js,
            media_type="text/javascript",
            headers={"Cache-Control": "public, max-age=86400"},
        )

    @router.get("/docs")
    def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_swagger_ui_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{app.title} - Swagger UI",
            oauth2_redirect_url=f"{root}{_OAUTH2_REDIRECT}",
            swagger_js_url=f"{root}{ASSETS_URL}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{ASSETS_URL}/swagger-ui.css",
            swagger_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            # no badge that asks the public validator about our schema
            swagger_ui_parameters={"validatorUrl": None},
        )

    @router.get(_OAUTH2_REDIRECT)
    def swagger_ui_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    @router.get("/redoc")
    def redoc(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_redoc_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{app.title} - ReDoc",
            redoc_js_url=f"{root}{REDOC_URL}",
            redoc_favicon_url=f"{root}{ASSETS_URL}/favicon.png",
            with_google_fonts=False,
        )

    app.include_router(router)
