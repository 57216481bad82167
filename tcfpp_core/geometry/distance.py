"""Numba kernels on plain floats and arrays: point–segment distance, node-array length.

All are ``@njit(cache=True)`` and callable from other compiled kernels (the simulator's
contact tests, pure pursuit) as well as from Python.
"""

from __future__ import annotations

import math

from numba import njit

from tcfpp_core._types import FloatArray

__all__ = ["closest_on_segment", "prefix_length"]


@njit(cache=True)
def closest_on_segment(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> tuple[float, float]:
    """``(t, d²)``: the parameter ``t ∈ [0, 1]`` of the point of segment a–b closest to p,
    and its squared distance [m²] from p (a degenerate segment gives ``t = 0``)."""
    dx = bx - ax
    dy = by - ay
    den = dx * dx + dy * dy
    t = 0.0 if den == 0.0 else ((px - ax) * dx + (py - ay) * dy) / den
    t = min(1.0, max(0.0, t))
    ex = ax + t * dx - px
    ey = ay + t * dy - py
    return t, ex * ex + ey * ey


@njit(cache=True)
def prefix_length(points: FloatArray, n: int) -> float:
    """Length [m] of the polyline ``points[:n]`` (an ``(N, 2)`` array), summed in order."""
    s = 0.0
    for i in range(n - 1):
        s += math.hypot(points[i + 1, 0] - points[i, 0], points[i + 1, 1] - points[i, 1])
    return s
