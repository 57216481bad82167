"""map_server maps: a YAML file and its image (PGM), read as Nav2's map_server reads them.

YAML keys (Nav2 ``nav2_map_server/src/map_io.cpp``, ``loadMapYaml`` / ``loadMapFromFile``):

* ``image``: the image file, relative to the YAML file (required);
* ``resolution``: cell size [m] (required, positive);
* ``origin``: ``[x, y, yaw]`` of the lower-left pixel in the map frame [m, m, rad]
  (required);
* ``negate``: 0 or 1 (default 0); ``occupied_thresh`` (default 0.65) and ``free_thresh``
  (default 0.25, map_saver's defaults);
* ``mode``: ``trinary`` (default), ``scale`` or ``raw``.

Per pixel, ``p = value / maxval`` and ``occ = p`` if ``negate`` else ``1 - p``. Trinary:
``occ > occupied_thresh`` is occupied (100), ``occ < free_thresh`` free (0), else unknown
(-1). Scale: the same ends, and between them ``rint(100 (occ - free) / (occupied - free))``.
Raw: the value itself is the occupancy if in ``[0, 100]``, else unknown. The image's top row
is the grid's last row (the origin is the lower-left pixel).

The PGM reader is ours (binary ``P5`` and ASCII ``P2``, 8 or 16 bit): a few lines, and
errors that say what is wrong with the file (truncated data, bad header) instead of an
image library's generic one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.maps.mapio.grid import MAX_CELLS, OccupancyGrid
from tcfpp_core.problem import Frame

__all__ = ["MODES", "MapServerYaml", "parse_map_yaml", "read_map_server", "read_pgm"]

MODES = ("trinary", "scale", "raw")
"""map_server's modes."""

MapServerYaml = dict[str, Any]


def _num(doc: dict[str, Any], key: str, default: float | None = None) -> float:
    if key not in doc or doc[key] is None:
        if default is None:
            raise InvalidProblem("missing required field", key)
        return default
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InvalidProblem(f"must be a finite number, got {v!r}", key)
    return float(v)


def parse_map_yaml(text: str) -> MapServerYaml:
    """Check a map_server YAML document; returns its normalised keys.

    Raises:
        InvalidProblem: naming the missing or bad key (``resolution``, ``origin``, ...).
    """
    import yaml  # only when importing a map

    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InvalidProblem(f"not a YAML document: {exc}".split("\n")[0], "yaml") from None
    if not isinstance(doc, dict):
        raise InvalidProblem("must be a YAML mapping", "yaml")
    image = doc.get("image")
    if not isinstance(image, str) or not image:
        raise InvalidProblem("missing required field (the image file name)", "image")
    res = _num(doc, "resolution")
    if res <= 0:
        raise InvalidProblem(f"must be positive, got {res:g}", "resolution")
    origin = doc.get("origin")
    if not isinstance(origin, list) or len(origin) not in (2, 3):
        raise InvalidProblem("missing or not [x, y, yaw]", "origin")
    o = [_num({"origin": v}, "origin") for v in origin]
    negate = doc.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise InvalidProblem(f"must be 0 or 1, got {negate!r}", "negate")
    occ = _num(doc, "occupied_thresh", 0.65)
    free = _num(doc, "free_thresh", 0.25)
    if not 0.0 <= free <= occ <= 1.0:
        raise InvalidProblem(
            f"need 0 <= free_thresh <= occupied_thresh <= 1, got {free:g} and {occ:g}",
            "free_thresh",
        )
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise InvalidProblem(f"must be one of {list(MODES)}, got {mode!r}", "mode")
    return {
        "image": image,
        "resolution": res,
        "origin": [o[0], o[1], o[2] if len(o) == 3 else 0.0],
        "negate": int(bool(negate)),
        "occupied_thresh": occ,
        "free_thresh": free,
        "mode": mode,
    }


def _header_tokens(data: bytes, count: int) -> tuple[list[int], int]:
    """The first ``count`` integer tokens after the magic number, skipping ``#`` comments,
    and the offset just past the single whitespace that ends the header."""
    tokens: list[int] = []
    i, n = 2, len(data)
    while len(tokens) < count:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i < n and data[i : i + 1] == b"#":
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while j < n and data[j : j + 1].isdigit():
            j += 1
        if j == i:
            raise InvalidProblem("truncated or malformed PGM header", "image")
        tokens.append(int(data[i:j]))
        i = j
    if i >= n or not data[i : i + 1].isspace():
        raise InvalidProblem("truncated or malformed PGM header", "image")
    return tokens, i + 1


def read_pgm(data: bytes) -> tuple[npt.NDArray[np.float64], int]:
    """A PGM image as ``(rows, cols)`` values (top row first), and its maxval.

    Raises:
        InvalidProblem: (field ``image``) not a PGM, truncated, or too large
            (more than :data:`~tcfpp_core.maps.mapio.grid.MAX_CELLS` pixels).
    """
    magic = data[:2]
    if magic not in (b"P5", b"P2"):
        raise InvalidProblem("not a PGM image (expected magic P5 or P2)", "image")
    (w, h, maxval), off = _header_tokens(data, 3)
    if w <= 0 or h <= 0 or not 0 < maxval < 65536:
        raise InvalidProblem(f"bad PGM size {w}x{h} or maxval {maxval}", "image")
    if w * h > MAX_CELLS:
        raise InvalidProblem(
            f"image too large: {w}x{h} = {w * h} pixels, the limit is {MAX_CELLS}", "image"
        )
    if magic == b"P5":
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        need = w * h * dtype.itemsize
        if len(data) - off < need:
            raise InvalidProblem(
                f"truncated PGM: {len(data) - off} bytes of pixel data, {w}x{h} needs {need}",
                "image",
            )
        arr = np.frombuffer(data, dtype=dtype, count=w * h, offset=off)
    else:
        vals = data[off:].split()
        if len(vals) < w * h:
            raise InvalidProblem(
                f"truncated PGM: {len(vals)} pixel values, {w}x{h} needs {w * h}", "image"
            )
        try:
            arr = np.asarray([int(v) for v in vals[: w * h]])
        except ValueError:
            raise InvalidProblem("malformed ASCII PGM pixel value", "image") from None
    if int(arr.max(initial=0)) > maxval:
        raise InvalidProblem(f"pixel value above maxval {maxval}", "image")
    return arr.reshape(h, w).astype(np.float64), maxval


def read_map_server(yaml_text: str, image: bytes) -> tuple[OccupancyGrid, dict[str, Any]]:
    """The occupancy grid of a map_server map (see the module doc), and its YAML keys.

    Args:
        yaml_text: the YAML document.
        image: the bytes of the image file it names.
    """
    meta = parse_map_yaml(yaml_text)
    pixels, maxval = read_pgm(image)
    p = pixels / float(maxval)
    occ = p if meta["negate"] else 1.0 - p
    hi, lo = meta["occupied_thresh"], meta["free_thresh"]
    mode = meta["mode"]
    out = np.full(p.shape, -1, dtype=np.int8)
    if mode == "raw":
        ok = (pixels >= 0) & (pixels <= 100)
        out[ok] = pixels[ok].astype(np.int8)
    else:
        out[occ > hi] = 100
        out[occ < lo] = 0
        if mode == "scale":
            mid = (occ >= lo) & (occ <= hi)
            span = hi - lo
            if span > 0:
                out[mid] = np.rint((occ[mid] - lo) / span * 100.0).astype(np.int8)
    x, y, yaw = meta["origin"]
    grid = OccupancyGrid(
        np.ascontiguousarray(out[::-1]), meta["resolution"], Frame("map", x, y, yaw)
    )
    return grid, meta
