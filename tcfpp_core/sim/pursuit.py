"""Pure-pursuit path tracking (Coulter 1992), used for the §6.2 evaluation.

At each step the controller

1. finds the point of the path closest to the robot, searching forward from the segment
   of the previous step over at most ``lookahead + 1 m`` of arc length (progress along the
   path is monotone, so a path passing near itself is not short-cut);
2. walks forward from that point to the first path point at straight-line distance
   ``L_d`` (the lookahead) from the robot; past the path's end the end itself is the target;
3. steers on the arc through the target: curvature ``κ = 2 sin α / l``, with ``α`` the
   target's bearing in the robot frame and ``l`` its distance (``L_d``, or less at the end);
   ``v`` = the speed and ``ω = v κ``; where that exceeds ``ω_max``, ``ω = ±ω_max`` and
   ``v = ω_max / |κ|`` (the robot slows down to keep the arc); when ``|α|`` exceeds
   ``turn_in_place_angle`` the robot turns in place (``v = 0``, ``ω = ±ω_max``).
"""

from __future__ import annotations

import math

from numba import njit

from tcfpp_core._types import FloatArray
from tcfpp_core.geometry.distance import closest_on_segment

__all__ = ["pursuit_command"]

_SEARCH_MARGIN = 1.0
"""Extra arc length [m] beyond the lookahead searched for the closest point."""


@njit(cache=True)
def pursuit_command(
    x: float,
    y: float,
    theta: float,
    path: FloatArray,
    seg: int,
    lookahead: float,
    speed: float,
    max_turn_rate: float,
    turn_in_place_angle: float,
) -> tuple[float, float, int]:
    """One pure-pursuit command for the robot at ``(x, y, θ)`` on ``path`` (``(M, 2)``).

    Args:
        seg: index of the path segment reached at the previous step (start with 0).

    Returns:
        ``(v [m/s], ω [rad/s], seg)``: the command and the updated segment index.
    """
    m = path.shape[0]
    # 1. closest point, searching forward from `seg` within a bounded arc length
    best_d2 = math.inf
    best_seg = seg
    best_t = 0.0
    arc = 0.0
    for j in range(seg, m - 1):
        t, d2 = closest_on_segment(x, y, path[j, 0], path[j, 1], path[j + 1, 0], path[j + 1, 1])
        if d2 < best_d2:
            best_d2, best_seg, best_t = d2, j, t
        arc += math.hypot(path[j + 1, 0] - path[j, 0], path[j + 1, 1] - path[j, 1])
        if arc > lookahead + _SEARCH_MARGIN:
            break
    seg = best_seg
    # 2. lookahead point: first point beyond the closest one at distance L_d from the robot
    tx = path[m - 1, 0]
    ty = path[m - 1, 1]
    r2 = lookahead * lookahead
    found = False
    for j in range(seg, m - 1):
        ax, ay = path[j, 0], path[j, 1]
        bx, by = path[j + 1, 0], path[j + 1, 1]
        t0 = best_t if j == seg else 0.0
        dx = bx - ax
        dy = by - ay
        fx = ax - x
        fy = ay - y
        qa = dx * dx + dy * dy
        if qa == 0.0:
            continue
        qb = 2.0 * (fx * dx + fy * dy)
        qc = fx * fx + fy * fy - r2
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            continue
        t = (-qb + math.sqrt(disc)) / (2.0 * qa)  # the exit point of the circle
        if t0 <= t <= 1.0:
            tx = ax + t * dx
            ty = ay + t * dy
            found = True
            break
    if not found:
        tx = path[m - 1, 0]
        ty = path[m - 1, 1]
    # 3. steer on the arc through the target
    ddx = tx - x
    ddy = ty - y
    dist = math.hypot(ddx, ddy)
    if dist < 1e-9:
        return 0.0, 0.0, seg
    alpha = (math.atan2(ddy, ddx) - theta + math.pi) % (2.0 * math.pi) - math.pi
    if abs(alpha) > turn_in_place_angle:
        return 0.0, max_turn_rate if alpha > 0.0 else -max_turn_rate, seg
    kappa = 2.0 * math.sin(alpha) / dist
    omega = speed * kappa
    if abs(omega) > max_turn_rate:
        # keep the pursuit arc's curvature: slow down instead of widening the turn
        return max_turn_rate / abs(kappa), max_turn_rate if omega > 0.0 else -max_turn_rate, seg
    return speed, omega, seg
