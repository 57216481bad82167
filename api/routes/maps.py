"""``/v1/maps``: the bundled benchmark problems."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Path

from services import planning
from services.errors import NotFound
from tcfpp_core.exceptions import InvalidOption

router = APIRouter(prefix="/v1/maps", tags=["maps"])


@router.get("", summary="List the bundled maps")
def list_maps() -> list[dict[str, Any]]:
    """Name, family, scenario and description of every bundled problem."""
    return planning.list_maps()


@router.get("/{name}", summary="One bundled map, as a problem")
def get_map(name: str = Path(max_length=100)) -> dict[str, Any]:
    """The problem JSON, ready for ``POST /v1/reference-paths``; 404 for an unknown name."""
    try:
        return planning.get_map(name)
    except InvalidOption as exc:
        raise NotFound(exc.message, "name") from None
