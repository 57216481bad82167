"""Position-based cable: a chain of nodes updated by Eq. 6 and Eq. 7 of the paper (§5.2).

The cable is ``N`` nodes ``x_0 … x_{N-1}``: ``x_0`` is the base (fixed), ``x_{N-1}`` the
attachment point at the robot's rear. Links ``1 … N-2`` (between ``x_i`` and ``x_{i+1}``,
``i ≥ 1``) have the constant length ℓ (``SimParams.link_length``; the paper's unit link).
Link 0, between the base and ``x_1``, is the *paying-out link*: its length ``l_0`` lies in
``[0, ℓ]`` while cable remains on the reel, and the reel at the base pays out a new node
whenever the robot pulls ``x_1`` farther than ℓ from the base. Deployed length is
``l_0 + (N-2)·ℓ`` and never exceeds the cable length ``L``.

One step (:func:`cable_step`):

1. ``x_{N-1}`` ← the new attachment point; Eq. 6 (pass from the robot end)
   ``x_i ← x_{i+1} + ℓ (x_i − x_{i+1}) / |x_i − x_{i+1}|`` for ``i = N-2 … 1``;
2. take-up: while the chain folds back at ``x_1`` (``(x_1 − base)·(x_2 − x_1) < 0``: the
   robot pushed its cable back past the base), the reel takes ``x_1`` up (it is removed);
   pay-out: while ``|x_1 − base| > ℓ`` and another full link fits in ``L``, a node is
   inserted on the segment ``x_1 → base`` at distance ℓ from ``x_1``;
3. Eq. 7 (pass from the fixed base): ``x_0`` = base, link 0 clipped to its largest
   length ``L − (N-2)·ℓ``, then ``x_i ← x_{i-1} + ℓ (x_i − x_{i-1}) / |x_i − x_{i-1}|`` for
   ``i = 2 … N-1``.

While cable remains on the reel step 3 moves nothing (every link already has its length):
it only acts when the whole length is out and taut, where it pulls ``x_{N-1}`` back from
the robot. :func:`cable_step` reports that as *tether-limited*; the caller then clips the
robot's step (see :mod:`tcfpp_core.sim.simulator`). The reel is passive: it pays out when
pulled and takes up only cable pushed back to it (Eq. 6 keeps links rigid, so a robot
driving into its cable pushes the chain along itself rather than buckling it).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from tcfpp_core._types import FloatArray, Point

__all__ = ["TETHER_TOLERANCE", "build_chain", "cable_step", "chain_capacity"]

TETHER_TOLERANCE = 1e-7
"""Largest gap [m] between the last node and the attachment point after Eq. 7 that still
counts as "attached"; a larger gap means the cable is taut at full length."""


_INITIAL_SPARE = 256


def chain_capacity(length: float, link: float) -> int:
    """Most nodes a chain of total ``length`` [m] with links ``link`` [m] can hold."""
    return math.ceil(length / link) + 3


@njit(cache=True)
def cable_step(
    nodes: FloatArray,
    n: int,
    attach_x: float,
    attach_y: float,
    link: float,
    length: float,
    rear_x: float,
    rear_y: float,
) -> tuple[int, bool]:
    """Advance the chain ``nodes[:n]`` in place by one step (Eq. 6, pay-out, Eq. 7).

    Args:
        nodes: ``(capacity, 2)`` node positions [m]; ``nodes[0]`` is the base.
        n: number of nodes in use (≥ 2).
        attach_x, attach_y: the new attachment point [m] (robot rear).
        link: link length ℓ [m].
        length: cable length L [m].
        rear_x, rear_y: unit vector pointing backwards from the robot, used as the link
            direction when two nodes coincide (direction undefined).

    Returns:
        ``(n, limited)``: the new node count, and whether the cable is taut at full length
        (the last node could not stay at the attachment point).
    """
    cap = nodes.shape[0]
    # Eq. 6: from the robot end towards the base; node 0 is fixed and skipped.
    nodes[n - 1, 0] = attach_x
    nodes[n - 1, 1] = attach_y
    for i in range(n - 2, 0, -1):
        dx = nodes[i, 0] - nodes[i + 1, 0]
        dy = nodes[i, 1] - nodes[i + 1, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d < 1e-12:
            dx, dy, d = rear_x, rear_y, 1.0
        nodes[i, 0] = nodes[i + 1, 0] + link * dx / d
        nodes[i, 1] = nodes[i + 1, 1] + link * dy / d
    bx = nodes[0, 0]
    by = nodes[0, 1]
    # Take-up: Eq. 6 keeps every link at ℓ, so a robot driving into its cable pushes the
    # chain along itself; where the chain folds back at node 1 (pushed past the base), the
    # reel takes node 1 up. Without this the pushed cable would slide through the base.
    while (
        n > 2
        and (nodes[1, 0] - bx) * (nodes[2, 0] - nodes[1, 0])
        + (nodes[1, 1] - by) * (nodes[2, 1] - nodes[1, 1])
        < 0.0
    ):
        for j in range(1, n - 1):
            nodes[j, 0] = nodes[j + 1, 0]
            nodes[j, 1] = nodes[j + 1, 1]
        n -= 1
    dx = nodes[1, 0] - bx
    dy = nodes[1, 1] - by
    d = math.sqrt(dx * dx + dy * dy)
    # Pay-out: the reel inserts nodes while the paying-out link is longer than a link and
    # one more full link still fits in the cable length.
    while d > link and (n - 1) * link < length and n < cap:
        for j in range(n, 1, -1):
            nodes[j, 0] = nodes[j - 1, 0]
            nodes[j, 1] = nodes[j - 1, 1]
        nodes[1, 0] = nodes[2, 0] - link * dx / d
        nodes[1, 1] = nodes[2, 1] - link * dy / d
        n += 1
        dx = nodes[1, 0] - bx
        dy = nodes[1, 1] - by
        d = math.sqrt(dx * dx + dy * dy)
    # Eq. 7: from the fixed base towards the robot.
    l0max = length - (n - 2) * link
    if d > l0max:
        nodes[1, 0] = bx + l0max * dx / d
        nodes[1, 1] = by + l0max * dy / d
    for i in range(2, n):
        dx = nodes[i, 0] - nodes[i - 1, 0]
        dy = nodes[i, 1] - nodes[i - 1, 1]
        d = math.sqrt(dx * dx + dy * dy)
        if d < 1e-12:
            dx, dy, d = -rear_x, -rear_y, 1.0
        nodes[i, 0] = nodes[i - 1, 0] + link * dx / d
        nodes[i, 1] = nodes[i - 1, 1] + link * dy / d
    gx = nodes[n - 1, 0] - attach_x
    gy = nodes[n - 1, 1] - attach_y
    limited = math.sqrt(gx * gx + gy * gy) > TETHER_TOLERANCE
    return n, limited


def _circle_hit(p: Point, a: Point, b: Point, r: float) -> float | None:
    """Largest ``t ∈ [0, 1]`` with ``|a + t(b − a) − p| = r``, or ``None``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - p[0], a[1] - p[1]
    qa = dx * dx + dy * dy
    if qa == 0.0:
        return None
    qb = 2.0 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - r * r
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return None
    t = (-qb + math.sqrt(disc)) / (2.0 * qa)
    return t if 0.0 <= t <= 1.0 else None


def build_chain(
    polyline: Sequence[Point], link: float, length: float
) -> tuple[FloatArray, int, float]:
    """Resample a cable polyline (base first, robot last) into a chain.

    Nodes are placed from the robot end: each next node is the first point farther along
    the polyline (towards the base) at straight-line distance exactly ℓ from the previous
    one, so links 1 … N-2 have length ℓ and every node lies on the polyline. The base is
    node 0; the remainder is the paying-out link (length in ``(0, ℓ]``).

    Returns:
        ``(nodes, n, length_eff)``: a ``(capacity, 2)`` array, the node count, and the
        effective cable length, ``max(length, deployed length)`` (a deployed cable may be
        a little longer than ``length`` once its last point is moved to the robot's rear).
    """
    pts = [(float(x), float(y)) for x, y in polyline]
    # Drop repeated points, which carry no direction.
    clean = [pts[0]]
    for p in pts[1:]:
        if p != clean[-1]:
            clean.append(p)
    rev = clean[::-1]  # robot first
    out: list[Point] = [rev[0]]
    cur = rev[0]
    seg = 0  # current point lies on segment rev[seg] -> rev[seg + 1]
    base = rev[-1]
    while True:
        # (a tolerance so that a base exactly ℓ away does not become a zero-length link)
        if math.dist(cur, base) <= link * (1.0 + 1e-9):
            break
        found = False
        for j in range(seg, len(rev) - 1):
            a, b = (cur if j == seg else rev[j]), rev[j + 1]
            t = _circle_hit(cur, a, b, link)
            if t is not None:
                nxt = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
                if math.dist(nxt, cur) >= link * (1.0 - 1e-12):
                    out.append(nxt)
                    cur, seg, found = nxt, j, True
                    break
        if not found:  # pragma: no cover - the base is farther than ℓ, so a hit exists
            break
    out.append(base)
    chain = out[::-1]
    n = len(chain)
    deployed = math.dist(chain[0], chain[1]) + (n - 2) * link if n > 1 else 0.0
    length_eff = max(length, deployed)
    # Room for ~50 m of pay-out; TetheredSim grows the array as the cable pays out.
    cap = max(min(chain_capacity(length_eff, link), n + _INITIAL_SPARE), n + 1)
    nodes = np.zeros((cap, 2), dtype=np.float64)
    nodes[:n] = np.asarray(chain, dtype=np.float64)
    return nodes, n, length_eff
