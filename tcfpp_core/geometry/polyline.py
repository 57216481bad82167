"""Polylines: length and dense resampling [m].

Pure Python and numpy; the compiled length of a node array used inside the simulator is
:func:`tcfpp_core.geometry.distance.prefix_length`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from tcfpp_core._types import FloatArray, Point

__all__ = ["path_length", "resample_polyline"]


def path_length(path: Sequence[Point] | FloatArray) -> float:
    """L_path [m]: the sum of the distances between adjacent points (§6.2 of the paper).

    Summed left to right in Python floats (``math.dist`` per segment), so a path gives the
    same figure wherever it is measured; fewer than two points give 0.
    """
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(path)))


def resample_polyline(path: Sequence[Point] | FloatArray, spacing: float) -> FloatArray:
    """Points along ``path`` every ``spacing`` [m] of arc length, both ends included.

    Each segment of length ``s`` is cut into ``ceil(s / spacing)`` equal parts, so
    consecutive points are at most ``spacing`` apart and every original vertex is kept
    (zero-length segments are dropped). Returns an ``(M, 2)`` array.
    """
    pts = [np.asarray(path[0], dtype=np.float64)]
    for a, b in itertools.pairwise(path):
        pa, pb = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
        seg = float(np.hypot(*(pb - pa)))
        if seg == 0.0:
            continue
        k = max(1, math.ceil(seg / spacing - 1e-9))
        for j in range(1, k + 1):
            pts.append(pa + (pb - pa) * (j / k))
    return np.vstack(pts)
