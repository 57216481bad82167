"""Generator of the warehouse benchmark map (``tests/data/maps/warehouse.{yaml,pgm}``).

A 30 m x 50 m map_server map at 0.05 m (600 x 1000 cells, trinary PGM): an outer wall
0.25 m thick with unknown space beyond a bevelled corner, three columns of fifteen
shelving rows (6-6.5 m x 0.8 m, 2.2 m cross aisles, 3.5 m main aisles), square pillars
(0.4 m) in the main aisles, single-cell posts between them, and a few round columns and
an L-shaped dock (non-rectangular blobs): 100+ obstacles. Deterministic:
``python -m tools.mapgen.warehouse`` rewrites the files, ``--check`` compares them with
the committed ones.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import numpy.typing as npt

__all__ = ["RESOLUTION", "SIZE", "main", "warehouse_pixels"]

RESOLUTION = 0.05
"""Cell size [m]."""

SIZE = (30.0, 50.0)
"""Width and height [m]."""

FOLDER = Path(__file__).resolve().parents[2] / "tests" / "data" / "maps"

_FREE, _OCC, _UNKNOWN = 254, 0, 205

YAML = """image: warehouse.pgm
resolution: 0.050000
origin: [-5.000000, -10.000000, 0.000000]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
"""


def warehouse_pixels() -> npt.NDArray[np.uint8]:
    """The image, top row first (``(1000, 600)`` uint8)."""
    res = RESOLUTION
    w, h = round(SIZE[0] / res), round(SIZE[1] / res)
    occ = np.zeros((h, w), dtype=bool)  # row 0 at y = 0 (flipped on output)
    unknown = np.zeros((h, w), dtype=bool)

    def rect(x0: float, y0: float, x1: float, y1: float) -> None:
        occ[round(y0 / res) : round(y1 / res), round(x0 / res) : round(x1 / res)] = True

    def disc(cx: float, cy: float, r: float) -> None:
        yy, xx = np.mgrid[0:h, 0:w]
        occ[((xx + 0.5) * res - cx) ** 2 + ((yy + 0.5) * res - cy) ** 2 <= r * r] = True

    t = 0.25
    rect(0, 0, SIZE[0], t)
    rect(0, SIZE[1] - t, SIZE[0], SIZE[1])
    rect(0, 0, t, SIZE[1])
    rect(SIZE[0] - t, 0, SIZE[0], SIZE[1])
    # a bevelled corner (top right): the wall runs diagonally, unknown beyond it
    yy, xx = np.mgrid[0:h, 0:w]
    x, y = (xx + 0.5) * res, (yy + 0.5) * res
    d = (x - 24.0) + (y - 44.0)
    occ[(d >= 6.0) & (d < 6.0 + 0.35)] = True
    unknown[d >= 6.0 + 0.35] = True
    # shelving: three columns of 15 rows
    for x0, x1 in ((2.0, 8.0), (11.5, 18.0), (21.5, 28.0)):
        for k in range(15):
            y0 = 3.0 + 3.0 * k
            if x0 == 21.5 and y0 > 40.0:
                continue  # the bevelled corner
            rect(x0, y0, x1, y0 + 0.8)
    # pillars in the main aisles, and between them posts of one cell (a sign, a bollard):
    # every gap is either closed or at least 1.7 m wide
    for k in range(15):
        yc = 2.4 + 3.0 * k
        for xc in (9.75, 19.75):
            rect(xc - 0.2, yc - 0.2, xc + 0.2, yc + 0.2)
            yp = yc + 1.5
            rect(xc, yp, xc + RESOLUTION, yp + RESOLUTION)
    # round columns and an L-shaped dock near the bottom wall
    for cx in (6.0, 15.5, 25.0):
        disc(cx, 1.4, 0.25)
    rect(26.0, 46.0, 27.0, 46.6)
    rect(26.0, 46.0, 26.6, 47.2)
    img = np.full((h, w), _FREE, dtype=np.uint8)
    img[unknown] = _UNKNOWN
    img[occ] = _OCC
    return np.ascontiguousarray(img[::-1])


def _pgm(img: npt.NDArray[np.uint8]) -> bytes:
    h, w = img.shape
    return f"P5\n# tcfpp warehouse benchmark map\n{w} {h}\n255\n".encode() + img.tobytes()


def main(argv: list[str] | None = None) -> int:
    """Write (or ``--check``) ``warehouse.yaml`` and ``warehouse.pgm``."""
    ap = argparse.ArgumentParser(prog="python -m tools.mapgen.warehouse")
    ap.add_argument("--check", action="store_true", help="compare with the committed files")
    args = ap.parse_args(argv)
    files = {
        FOLDER / "warehouse.yaml": YAML.encode(),
        FOLDER / "warehouse.pgm": _pgm(warehouse_pixels()),
    }
    if args.check:
        stale = [p.name for p, data in files.items() if not p.exists() or p.read_bytes() != data]
        if stale:
            print(f"stale: {', '.join(stale)}", file=sys.stderr)
            return 1
        return 0
    FOLDER.mkdir(parents=True, exist_ok=True)
    for p, data in files.items():
        p.write_bytes(data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
