"""Map use cases: import a map file, store it per tenant, and plan on a stored map.

An import (map_server YAML + image, OccupancyGrid JSON, GeoJSON) is computed by
:mod:`tcfpp_core.maps.mapio` and returned as ``{"map", "obstacles", "source"}``. A stored
map is named by its id; a problem may then carry ``"map_id"`` instead of ``"map"``, and
:func:`resolve_map_id` puts the stored ``map`` in its place before the core sees it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from services.context import ServiceContext
from tcfpp_core.exceptions import InvalidOption, InvalidProblem, TcfppError

__all__ = [
    "grid_params",
    "image_name",
    "import_map",
    "list_stored",
    "resolve_map_id",
    "store_map",
]

_OPTIONS = {"unknown_is_free", "min_obstacle_area", "simplify_tolerance", "occupied_threshold"}


def grid_params(options: Mapping[str, Any] | None) -> Any:
    """The core's ``GridImportParams`` from decoded options (unset ones: defaults)."""
    from tcfpp_core.maps.mapio import GridImportParams

    opts = {k: v for k, v in (options or {}).items() if v is not None}
    unknown = sorted(set(opts) - _OPTIONS)
    if unknown:
        raise InvalidOption(f"unknown option; allowed: {sorted(_OPTIONS)}", unknown[0])
    try:
        return GridImportParams(**opts)
    except TcfppError as exc:
        raise InvalidOption(exc.message, exc.field) from None
    except TypeError as exc:  # a value of the wrong type
        raise InvalidOption(str(exc), None) from None


def image_name(yaml_text: str) -> str:
    """The image file a map_server YAML names (field ``image`` if missing)."""
    from tcfpp_core.maps.mapio.mapserver import parse_map_yaml

    name: str = parse_map_yaml(yaml_text)["image"]
    return name


def import_map(
    *,
    yaml_text: str | None = None,
    image: bytes | Callable[[str], bytes] | None = None,
    doc: object = None,
    options: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Import a map: a map_server YAML and its image (bytes, or a loader given the image
    name the YAML holds), or a decoded JSON document (OccupancyGrid or GeoJSON).

    Raises:
        InvalidProblem: naming the offending field of the input.
        InvalidOption: a bad import option.
    """
    from tcfpp_core.maps import mapio

    params = grid_params(options)
    if yaml_text is not None:
        if image is None:
            raise InvalidProblem("the map_server image is missing", "image")
        data = image(image_name(yaml_text)) if callable(image) else image
        return mapio.import_map_server(yaml_text, data, params).to_dict()
    return mapio.import_json(doc, params).to_dict()


def store_map(
    ctx: ServiceContext, *, tenant: str, name: str, doc: dict[str, Any]
) -> dict[str, Any]:
    """Store an imported map (after checking that it is a valid problem map)."""
    _check_map(doc["map"], ctx.settings.max_obstacles)
    rec, created = ctx.maps.put(tenant=tenant, name=name, doc=doc)
    return {**rec.summary(), "created": created, **rec.doc}


def _check_map(map_obj: dict[str, Any], max_obstacles: int) -> None:
    from tcfpp_core.problem import map_from_dict

    map_from_dict(map_obj, max_obstacles=max_obstacles)


def list_stored(ctx: ServiceContext, *, tenant: str) -> list[dict[str, Any]]:
    """The tenant's stored maps (summaries)."""
    return [r.summary() for r in ctx.maps.list(tenant)]


def get_stored(ctx: ServiceContext, *, tenant: str, map_id: str) -> dict[str, Any]:
    """One stored map with its import JSON; ``NotFound`` (field ``map_id``) if unknown."""
    rec = ctx.maps.get(map_id, tenant)
    return {**rec.summary(), **rec.doc}


def resolve_map_id(ctx: ServiceContext, *, tenant: str, problem: dict[str, Any]) -> dict[str, Any]:
    """``problem`` with its ``map_id`` replaced by the stored map (unchanged without one).

    Raises:
        InvalidProblem: both ``map`` and ``map_id`` given (field ``map_id``).
        NotFound: no such stored map (field ``map_id``).
    """
    if problem.get("map_id") is None:
        problem.pop("map_id", None)
        return problem
    if problem.get("map") is not None:
        raise InvalidProblem("give either map or map_id, not both", "map_id")
    map_id = problem["map_id"]
    if not isinstance(map_id, str):
        raise InvalidProblem("must be a string", "map_id")
    rec = ctx.maps.get(map_id, tenant)
    out = {k: v for k, v in problem.items() if k != "map_id"}
    out["map"] = rec.doc["map"]
    return out
