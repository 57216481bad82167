"""The tethered robot: robot (Eq. 5) + cable (Eq. 6–7) + contacts (Eq. 8–9), one step at a time.

:class:`TetheredSim` is shared by the Gymnasium environment and pure-pursuit tracking. One
:meth:`TetheredSim.step` is one fused numba kernel call:

1. the robot moves by Eq. 5 with the command ``(v, ω)`` for Δt;
2. the cable follows (:func:`~tcfpp_core.sim.cable.cable_step`: Eq. 6, pay-out, Eq. 7),
   its last node at the attachment point ``(x, y) − d_att (cos θ, sin θ)``;
3. if the cable is taut at full length (the last node cannot stay at the robot) the step
   is *clipped*: the largest fraction of the command that keeps the cable attached is
   applied (bisection to within 2^-10 of the step), and the step is reported as a
   tether-limit event (the robot cannot go farther);
4. contacts are evaluated on the resulting state: robot–obstacle, leaving the map,
   cable–obstacle (Eq. 8) and cable–robot (Eq. 9).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from tcfpp_core._types import FloatArray, Point, Polyline
from tcfpp_core.geometry.distance import prefix_length
from tcfpp_core.problem import Pose, Problem
from tcfpp_core.sim.cable import build_chain, cable_step, chain_capacity
from tcfpp_core.sim.contacts import (
    IntArray,
    ObstacleArrays,
    cable_obstacle_contact,
    cable_robot_contact,
    robot_collision,
)
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.robot import motion_step, wrap_angle

__all__ = ["StepFlags", "TetheredSim", "attach_point"]


class StepFlags(NamedTuple):
    """What happened in one step (all evaluated after the motion)."""

    tether_limit: bool
    """The cable was taut at full length: the step was rejected."""
    robot_obstacle: bool
    """The robot disc overlaps an obstacle."""
    out_of_map: bool
    """The robot disc crosses the map edge."""
    cable_obstacle: bool
    """Eq. 8 holds for some cable segment and obstacle."""
    cable_robot: bool
    """Eq. 9 holds for some node 0 … N-2."""


def attach_point(x: float, y: float, theta: float, offset: float) -> Point:
    """The cable attachment point [m]: ``offset`` behind the centre along the heading."""
    return (x - offset * math.cos(theta), y - offset * math.sin(theta))


_CLIP_ITERATIONS = 10
"""Bisection steps used to clip a tether-limited step to its largest feasible fraction."""


@njit(cache=True)
def _step(
    pose: FloatArray,
    nodes: FloatArray,
    scratch: FloatArray,
    n: int,
    v: float,
    omega: float,
    dt: float,
    radius: float,
    offset: float,
    link: float,
    length: float,
    rects: FloatArray,
    poly_verts: FloatArray,
    poly_offsets: IntArray,
    width: float,
    height: float,
    excluded: int,
) -> tuple[int, bool, bool, bool, bool, bool]:
    # Full step first; only when it is tether-limited, bisect the largest feasible fraction
    # of the command (fraction 0, standing still, always keeps the cable attached).
    lo = 0.0
    hi = 1.0
    frac = 1.0
    limited = False
    for it in range(_CLIP_ITERATIONS + 2):
        x, y, th = motion_step(pose[0], pose[1], pose[2], frac * v, frac * omega, dt)
        c = math.cos(th)
        s = math.sin(th)
        for i in range(n):
            scratch[i, 0] = nodes[i, 0]
            scratch[i, 1] = nodes[i, 1]
        m, lim = cable_step(scratch, n, x - offset * c, y - offset * s, link, length, -c, -s)
        if it == 0:
            limited = lim
        if it == _CLIP_ITERATIONS + 1 or (not lim and it == 0):
            break  # commit this (feasible) state
        if lim:
            hi = frac
        else:
            lo = frac
        frac = 0.5 * (lo + hi) if it < _CLIP_ITERATIONS else lo
    n_new = n
    if not (limited and frac == 0.0):  # else: no feasible motion, robot and cable stay
        pose[0] = x
        pose[1] = y
        pose[2] = th
        for i in range(m):
            nodes[i, 0] = scratch[i, 0]
            nodes[i, 1] = scratch[i, 1]
        n_new = m
    x = pose[0]
    y = pose[1]
    hit, out = robot_collision(x, y, radius, rects, poly_verts, poly_offsets, width, height)
    co = cable_obstacle_contact(nodes, n_new, rects, poly_verts, poly_offsets)
    cr = cable_robot_contact(nodes, n_new, x, y, radius, excluded)
    return n_new, limited, hit, out, co, cr


class TetheredSim:
    """A robot and its cable in a problem's map, stepped with velocity commands.

    Args:
        problem: the planning problem; its start pose and cable are the initial state.
        params: simulation parameters (with the cable's own link length when it gives
            one: :meth:`SimParams.for_cable`; ``self.params`` holds what is simulated).

    The initial cable is ``problem.cable_polyline`` with its last point replaced by the
    attachment point (Scenario 1: the straight segment base → attachment point), resampled
    by :func:`~tcfpp_core.sim.cable.build_chain`.
    """

    def __init__(self, problem: Problem, params: SimParams = DEFAULT_SIM) -> None:
        self.problem = problem
        params = params.for_cable(problem.cable)  # the cable's own links win
        self.params = params
        self.radius = float(problem.robot.radius)
        self.offset = float(params.attach_distance(self.radius))
        self.obstacles = ObstacleArrays.from_map(problem.map)
        s = problem.start
        att = attach_point(s.x, s.y, s.theta, self.offset)
        poly: list[Point] = [*problem.cable_polyline[:-1], att]
        self._init_nodes, self._init_n, self.length = build_chain(
            poly, params.link_length, problem.cable.length
        )
        self._link = float(params.link_length)
        self._excluded = int(params.cr_excluded_nodes)
        self._max_cap = chain_capacity(self.length, self._link)
        self.pose = np.zeros(3, dtype=np.float64)
        self.nodes = self._init_nodes.copy()
        self._scratch = np.zeros_like(self._init_nodes)
        self.n = self._init_n
        self.reset()

    def reset(self) -> None:
        """Back to the problem's start pose and initial cable."""
        s = self.problem.start
        self.pose[:] = (s.x, s.y, wrap_angle(s.theta))
        self.nodes[: self._init_n] = self._init_nodes[: self._init_n]
        self.n = self._init_n

    def _ensure_room(self, v: float, omega: float) -> None:
        # One step pulls the attachment point at most (|v| + |ω| d_att) Δt, paying out at
        # most that / ℓ + 1 nodes; grow the node arrays (doubling) before they could fill.
        need = self.n + int((abs(v) + abs(omega) * self.offset) * self.params.dt / self._link) + 3
        cap = self.nodes.shape[0]
        if need <= cap or cap >= self._max_cap:
            return
        new_cap = min(max(2 * cap, need), self._max_cap)
        for name in ("nodes", "_scratch"):
            old = getattr(self, name)
            grown = np.zeros((new_cap, 2), dtype=np.float64)
            grown[:cap] = old
            setattr(self, name, grown)

    def step(self, v: float, omega: float) -> StepFlags:
        """Apply ``(v [m/s], ω [rad/s])`` for one Δt; return the step's flags."""
        v = float(v)
        omega = float(omega)
        self._ensure_room(v, omega)
        o = self.obstacles
        n, limited, hit, out, co, cr = _step(
            self.pose,
            self.nodes,
            self._scratch,
            self.n,
            v,
            omega,
            self.params.dt,
            self.radius,
            self.offset,
            self.params.link_length,
            self.length,
            o.rects,
            o.poly_verts,
            o.poly_offsets,
            o.width,
            o.height,
            self._excluded,
        )
        self.n = n
        return StepFlags(limited, hit, out, co, cr)

    def contacts(self) -> StepFlags:
        """The flags of the current state (no motion; ``tether_limit`` is False)."""
        o = self.obstacles
        x, y = float(self.pose[0]), float(self.pose[1])
        hit, out = robot_collision(
            x, y, self.radius, o.rects, o.poly_verts, o.poly_offsets, o.width, o.height
        )
        co = cable_obstacle_contact(self.nodes, self.n, o.rects, o.poly_verts, o.poly_offsets)
        cr = cable_robot_contact(self.nodes, self.n, x, y, self.radius, self._excluded)
        return StepFlags(False, bool(hit), bool(out), bool(co), bool(cr))

    @property
    def robot_pose(self) -> Pose:
        """The current pose."""
        return Pose(float(self.pose[0]), float(self.pose[1]), float(self.pose[2]))

    @property
    def cable(self) -> Polyline:
        """The current cable nodes, base first, attachment point last."""
        return tuple((float(x), float(y)) for x, y in self.nodes[: self.n])

    @property
    def cable_array(self) -> FloatArray:
        """A copy of the current nodes as an ``(N, 2)`` array."""
        return self.nodes[: self.n].copy()

    @property
    def deployed_length(self) -> float:
        """The deployed cable length [m]."""
        return float(prefix_length(self.nodes, self.n))
