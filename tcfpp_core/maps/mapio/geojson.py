"""GeoJSON maps: a FeatureCollection of Polygons and MultiPolygons, in metres.

Every Polygon (each part of a MultiPolygon) is an obstacle, in feature order (ids are
1-based in that order); a polygon's own holes are filled (a hole inside an obstacle is not
reachable). One feature may be the free-space boundary: ``"properties": {"role":
"boundary"}``; its exterior ring is ``map.boundary`` and its holes are obstacles too.

Coordinates are the map frame's [m] (a local metric frame, not longitude/latitude; RFC
7946's WGS 84 is not assumed). The grid frame of the problem is the axis-aligned box of
everything, with its lower-left corner as the frame's origin (no rotation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import shapely
from shapely.geometry import Polygon as ShapelyPolygon

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.maps.mapio.grid import ImportedMap
from tcfpp_core.problem import MAX_OBSTACLES, MAX_POLYGON_VERTICES, Frame

__all__ = ["read_geojson"]


def _ring(raw: object, where: str) -> list[tuple[float, float]]:
    if isinstance(raw, str | bytes) or not isinstance(raw, Sequence) or len(raw) < 4:
        raise InvalidProblem("must be a closed ring of at least 4 positions", where)
    out = []
    for i, p in enumerate(raw):
        if isinstance(p, str | bytes) or not isinstance(p, Sequence) or len(p) < 2:
            raise InvalidProblem("must be a position [x, y]", f"{where}[{i}]")
        x, y = p[0], p[1]
        for v in (x, y):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidProblem("must be finite numbers [m]", f"{where}[{i}]")
        out.append((float(x), float(y)))
    return out


def _polygons(geom: object, where: str) -> list[list[list[tuple[float, float]]]]:
    if not isinstance(geom, Mapping):
        raise InvalidProblem("must be a geometry object", where)
    kind = geom.get("type")
    coords = geom.get("coordinates")
    if kind == "Polygon":
        polys = [coords]
    elif kind == "MultiPolygon":
        if not isinstance(coords, Sequence):
            raise InvalidProblem("must be a list of polygons", f"{where}.coordinates")
        polys = list(coords)
    else:
        raise InvalidProblem(f"must be a Polygon or MultiPolygon, got {kind!r}", f"{where}.type")
    out = []
    for i, rings in enumerate(polys):
        w = f"{where}.coordinates" + (f"[{i}]" if kind == "MultiPolygon" else "")
        if isinstance(rings, str | bytes) or not isinstance(rings, Sequence) or not rings:
            raise InvalidProblem("must be a list of rings", w)
        out.append([_ring(r, f"{w}[{j}]") for j, r in enumerate(rings)])
    return out


def read_geojson(doc: object) -> ImportedMap:
    """The map of a decoded GeoJSON FeatureCollection (see the module doc).

    Raises:
        InvalidProblem: naming the offending feature (``features[3].geometry``, ...).
    """
    if not isinstance(doc, Mapping) or doc.get("type") != "FeatureCollection":
        raise InvalidProblem("must be a GeoJSON FeatureCollection", "type")
    feats = doc.get("features")
    if isinstance(feats, str | bytes) or not isinstance(feats, Sequence):
        raise InvalidProblem("must be a list of features", "features")
    obstacles: list[tuple[ShapelyPolygon, str]] = []
    boundary: ShapelyPolygon | None = None
    for i, f in enumerate(feats):
        where = f"features[{i}]"
        if not isinstance(f, Mapping):
            raise InvalidProblem("must be a Feature object", where)
        props = f.get("properties") or {}
        role = props.get("role") if isinstance(props, Mapping) else None
        for k, rings in enumerate(_polygons(f.get("geometry"), f"{where}.geometry")):
            poly = ShapelyPolygon(rings[0])
            if not poly.is_valid or poly.area <= 0:
                raise InvalidProblem("polygon is not simple", f"{where}.geometry")
            if role == "boundary":
                if boundary is not None or k > 0:
                    raise InvalidProblem("only one boundary polygon is allowed", where)
                boundary = poly
                obstacles.extend((ShapelyPolygon(h), where) for h in rings[1:])
            else:
                obstacles.append((poly, where))
    if len(obstacles) > MAX_OBSTACLES:
        raise InvalidProblem(f"at most {MAX_OBSTACLES} obstacles are accepted", "features")
    shapes = [p for p, _ in obstacles] + ([boundary] if boundary is not None else [])
    if not shapes:
        raise InvalidProblem("no polygon: nothing to plan in", "features")
    x0, y0, x1, y1 = shapely.union_all(shapes).bounds
    frame = Frame("map", x0, y0, 0.0)
    out_obs = []
    info = []
    for poly, where in obstacles:
        local = _shift(poly, x0, y0)
        n = len(local.exterior.coords) - 1
        if n > MAX_POLYGON_VERTICES:
            raise InvalidProblem(
                f"polygon has {n} vertices, the limit is {MAX_POLYGON_VERTICES}",
                f"{where}.geometry",
            )
        out_obs.append(
            {"type": "polygon", "vertices": [list(p) for p in local.exterior.coords[:-1]]}
        )
        c = local.centroid if local.contains(local.centroid) else local.point_on_surface()
        info.append({"id": len(out_obs), "anchor": [c.x + x0, c.y + y0], "area": poly.area})
    out_map: dict[str, Any] = {"width": x1 - x0, "height": y1 - y0, "obstacles": out_obs}
    if boundary is not None:
        out_map["boundary"] = [list(p) for p in _shift(boundary, x0, y0).exterior.coords[:-1]]
    out_map["frame"] = frame.to_dict()
    return ImportedMap(out_map, info, {"format": "geojson", "features": len(feats)})


def _shift(poly: ShapelyPolygon, x0: float, y0: float) -> ShapelyPolygon:
    return ShapelyPolygon([(x - x0, y - y0) for x, y in poly.exterior.coords])
