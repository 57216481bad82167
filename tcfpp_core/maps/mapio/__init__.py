"""Map import: map_server YAML + PGM, nav_msgs/OccupancyGrid JSON, GeoJSON (``docs/real-maps.md``).

Every reader ends in an :class:`~tcfpp_core.maps.mapio.grid.ImportedMap`, whose ``map`` is
a ``problem.map`` object (grid-frame geometry, free-space boundary, frame). The core reads
no file: the edges pass the bytes or the decoded JSON.
"""

from __future__ import annotations

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.maps.mapio.geojson import read_geojson
from tcfpp_core.maps.mapio.grid import (
    MAX_CELLS,
    GridImportParams,
    ImportedMap,
    OccupancyGrid,
    grid_to_map,
)
from tcfpp_core.maps.mapio.mapserver import read_map_server
from tcfpp_core.maps.mapio.occupancy_json import read_occupancy_grid

__all__ = [
    "MAX_CELLS",
    "GridImportParams",
    "ImportedMap",
    "OccupancyGrid",
    "grid_to_map",
    "import_json",
    "import_map_server",
    "read_geojson",
    "read_map_server",
    "read_occupancy_grid",
]


def import_map_server(
    yaml_text: str, image: bytes, params: GridImportParams | None = None
) -> ImportedMap:
    """A map_server map (the YAML text and the bytes of its image) as a planning map."""
    grid, meta = read_map_server(yaml_text, image)
    return grid_to_map(grid, params, {"format": "map_server", **meta})


def import_json(doc: object, params: GridImportParams | None = None) -> ImportedMap:
    """A decoded JSON map: a GeoJSON FeatureCollection or a nav_msgs/OccupancyGrid.

    Raises:
        InvalidProblem: neither (field ``type``), or naming the offending field.
    """
    if isinstance(doc, dict) and doc.get("type") == "FeatureCollection":
        return read_geojson(doc)
    if isinstance(doc, dict) and "info" in doc:
        grid = read_occupancy_grid(doc)
        return grid_to_map(grid, params, {"format": "occupancy_grid"})
    raise InvalidProblem(
        "not a map: expected a GeoJSON FeatureCollection or a nav_msgs/OccupancyGrid "
        "(with 'info' and 'data')",
        "type",
    )
