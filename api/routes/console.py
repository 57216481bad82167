"""``/``: the operator console, static files that talk only to the public ``/v1`` API.

The page (``api/static/index.html``) and its script and style sheet (under ``/console/``)
have no third-party code and load nothing from another host, so the console works on a
machine without internet access.
"""

from __future__ import annotations

from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse
from fastapi.staticfiles import StaticFiles

__all__ = ["STATIC_DIR", "router", "static_files"]

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"
"""The console's files."""

router = APIRouter(tags=["console"])


@router.get("/", include_in_schema=False)
def console() -> FileResponse:
    """The console's page."""
    return FileResponse(STATIC_DIR / "index.html", media_type="text/html")


def static_files() -> StaticFiles:
    """The console's script and style sheet, mounted at ``/console``."""
    return StaticFiles(directory=STATIC_DIR)
