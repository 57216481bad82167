"""Content negotiation for pictures: ``?format=png|svg`` or ``Accept: image/png`` /
``image/svg+xml`` on the resources that carry paths (the query wins over the header)."""

from __future__ import annotations

from typing import Any, Literal

from fastapi import Query, Request, Response

__all__ = ["IMAGE_CONTENT", "FormatQuery", "image_response", "wanted_picture"]

_MEDIA = {"image/png": "png", "image/svg+xml": "svg"}
_TYPES = {v: k for k, v in _MEDIA.items()}
_JSON = {"application/json", "application/*", "*/*", "application/problem+json"}

FormatQuery = Query(
    None,
    description="json (the default), or a picture of the plan: png or svg (as "
    "Accept: image/png or image/svg+xml)",
)
"""The ``format`` query parameter of a resource with a picture."""

IMAGE_CONTENT: dict[str, Any] = {
    media: {"schema": {"type": "string", "format": "binary"}} for media in _MEDIA
}
"""The picture media types, for a 200 response's OpenAPI ``content``."""


def wanted_picture(request: Request, fmt: Literal["json", "png", "svg"] | None) -> str | None:
    """``"png"`` or ``"svg"`` when the client asks for a picture, else ``None`` (JSON).

    The ``Accept`` header is read in order of its q-values (ties in the order given); the
    first media type we serve decides, a JSON one included.
    """
    if fmt is not None:
        return None if fmt == "json" else fmt
    ranked: list[tuple[float, int, str]] = []
    for i, part in enumerate(request.headers.get("accept", "").split(",")):
        media, *params = (p.strip() for p in part.split(";"))
        q = 1.0
        for p in params:
            if p.startswith("q="):
                try:
                    q = float(p[2:])
                except ValueError:
                    q = 0.0
        if q > 0 and media:
            ranked.append((-q, i, media.lower()))
    for _, _, media in sorted(ranked):
        if media in _MEDIA:
            return _MEDIA[media]
        if media in _JSON:
            return None
    return None


def image_response(data: bytes, fmt: str) -> Response:
    """The picture, with its media type."""
    return Response(content=data, media_type=_TYPES[fmt], headers={"Vary": "Accept"})
