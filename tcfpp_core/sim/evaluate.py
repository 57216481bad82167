"""Evaluate a path: pure-pursuit tracking by the tethered robot, with the §6.2 metrics.

:func:`evaluate_path` drives the problem's robot (start pose, initial cable) along a path
with :func:`~tcfpp_core.sim.pursuit.pursuit_command` at Δt steps and counts contacts.
Tracking stops when the robot centre is within ``goal_tolerance`` of the path's last
point (termination ``"goal"`` if that is also the problem's goal, else ``"path_end"``),
when the time limit is over, or when the robot has been held by the full-length cable for
``TETHER_STALL_STEPS`` consecutive steps.

The optional trace (``record_trace=True``) is JSON-able::

    {"dt": 0.1, "robot_radius": 0.5, "attach_offset": 0.5, "link_length": 0.2,
     "cable_length": 15.0, "stride": 1,
     "steps": [{"t": 0.0, "pose": [x, y, theta], "cable": [[x, y], ...],
                "cable_obstacle": false, "cable_robot": false,
                "robot_obstacle": false, "out_of_map": false, "tether_limit": false},
               ...]}

``steps[0]`` is the initial state (its flags evaluated without motion), then the state
after every ``stride``-th step (``stride`` = 1 unless the time limit allows more than
:data:`MAX_TRACE_STEPS` steps) and after the last step; ``t`` is the simulated time [s].
Cable nodes run base first, attachment point last.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.problem import Problem
from tcfpp_core.sim.metrics import Metrics, per_minute
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.paths import path_length, validate_path
from tcfpp_core.sim.pursuit import pursuit_command
from tcfpp_core.sim.simulator import StepFlags, TetheredSim

__all__ = [
    "MAX_TIME_LIMIT",
    "MAX_TRACE_STEPS",
    "TETHER_STALL_STEPS",
    "Evaluation",
    "default_time_limit",
    "evaluate_path",
]

MAX_TIME_LIMIT = 3600.0
"""Largest tracking time [s] (bounds the work for any input path)."""

MAX_TRACE_STEPS = 5000
"""Most entries a trace holds; longer runs record every ``stride``-th step."""

TETHER_STALL_STEPS = 20
"""Consecutive tether-limited steps (2 s at Δt = 0.1 s) after which tracking gives up."""

_ROUND = 6  # decimals kept in the trace


@dataclass(frozen=True)
class Evaluation:
    """The result of :func:`evaluate_path`.

    Attributes:
        metrics: the §6.2 metrics.
        final_cable: the cable nodes at the end, base first, attachment point last [m].
        trace: the per-step trace (format in the module docstring), if recorded.
    """

    metrics: Metrics
    final_cable: Polyline
    trace: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """``{"metrics": {...}, "final_cable": [[x, y], ...], "trace": {...} | null}``."""
        return {
            "metrics": self.metrics.to_dict(),
            "final_cable": [list(p) for p in self.final_cable],
            "trace": self.trace,
        }


def default_time_limit(length: float, params: SimParams) -> float:
    """Tracking time limit [s]: ``params.time_limit``, else ``3 · L_path / speed + 30``
    capped at :data:`MAX_TIME_LIMIT`."""
    if params.time_limit is not None:
        return params.time_limit
    return min(3.0 * length / params.speed + 30.0, MAX_TIME_LIMIT)


def _trace_step(sim: TetheredSim, t: float, flags: StepFlags) -> dict[str, Any]:
    nodes = np.round(sim.nodes[: sim.n], _ROUND).tolist()
    return {
        "t": round(t, 6),
        "pose": [round(float(v), _ROUND) for v in sim.pose],
        "cable": nodes,
        "cable_obstacle": bool(flags.cable_obstacle),
        "cable_robot": bool(flags.cable_robot),
        "robot_obstacle": bool(flags.robot_obstacle),
        "out_of_map": bool(flags.out_of_map),
        "tether_limit": bool(flags.tether_limit),
    }


def evaluate_path(
    problem: Problem,
    path: Sequence[Point],
    params: SimParams = DEFAULT_SIM,
    record_trace: bool = False,
) -> Evaluation:
    """Track ``path`` from the problem's start with pure pursuit and measure it (§6.2).

    Args:
        problem: the problem (map, robot, start pose, cable).
        path: waypoints ``[(x, y), ...]`` [m], at least two, inside the map.
        params: simulation and controller parameters.
        record_trace: also return the per-step trace (pose, cable, contact flags).

    Raises:
        InvalidPath: fewer than two points (field ``path``), a non-finite or malformed point
            or one outside the map (field ``path[i]``).
        InvalidOption: ``params`` is not a :class:`SimParams`.
    """
    if not isinstance(params, SimParams):
        raise InvalidOption("must be a SimParams (see sim_params_from_dict)", "params")
    pts = validate_path(path, problem.map, "path")
    arr = np.asarray(pts, dtype=np.float64)
    length = path_length(pts)
    sim = TetheredSim(problem, params)
    end = pts[-1]
    tol = params.goal_tolerance
    max_steps = math.ceil(default_time_limit(length, params) / params.dt - 1e-9)
    stride = max(1, math.ceil(max_steps / MAX_TRACE_STEPS))
    trace_steps: list[dict[str, Any]] | None = None
    pending: StepFlags | None = None
    if record_trace:
        trace_steps = [_trace_step(sim, 0.0, sim.contacts())]
    pose = sim.pose
    seg = 0
    steps = n_co = n_cr = n_ro = n_out = tether = stall = 0
    driven = 0.0
    used = sim.deployed_length
    termination = "time_limit"
    while True:
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        if math.hypot(x - end[0], y - end[1]) <= tol:
            termination = "goal"
            break
        if steps >= max_steps:
            break
        v, w, seg = pursuit_command(
            x,
            y,
            th,
            arr,
            seg,
            params.lookahead,
            params.speed,
            params.max_turn_rate,
            params.turn_in_place_angle,
        )
        flags = sim.step(v, w)
        steps += 1
        n_co += flags.cable_obstacle
        n_cr += flags.cable_robot
        n_ro += flags.robot_obstacle
        n_out += flags.out_of_map
        driven += math.hypot(float(pose[0]) - x, float(pose[1]) - y)
        if flags.tether_limit:
            tether += 1
            stall += 1
        else:
            stall = 0
        used = max(used, sim.deployed_length)
        if trace_steps is not None:
            if steps % stride == 0:
                trace_steps.append(_trace_step(sim, steps * params.dt, flags))
            else:
                pending = flags  # recorded at the end if this is the last step
        if stall >= TETHER_STALL_STEPS:
            termination = "tether_limit"
            break
    if trace_steps is not None and pending is not None and steps % stride != 0:
        trace_steps.append(_trace_step(sim, steps * params.dt, pending))
    time_s = steps * params.dt
    fx, fy, fth = (float(v) for v in pose)
    gx, gy = problem.goal.xy
    reached_goal = math.hypot(fx - gx, fy - gy) <= tol
    if termination == "goal" and not reached_goal:
        termination = "path_end"  # the path ended somewhere else than the goal
    metrics = Metrics(
        path_length=length,
        n_co_per_min=per_minute(n_co, time_s),
        n_cr_per_min=per_minute(n_cr, time_s),
        reached_goal=reached_goal,
        time_s=time_s,
        cable_length_used=used,
        tether_limit_events=tether,
        steps=steps,
        n_co_steps=n_co,
        n_cr_steps=n_cr,
        robot_obstacle_steps=n_ro,
        out_of_map_steps=n_out,
        tracked_length=driven,
        reached_path_end=termination in ("goal", "path_end"),
        termination=termination,
        final_pose=(fx, fy, fth),
    )
    trace = None
    if trace_steps is not None:
        trace = {
            "dt": params.dt,
            "robot_radius": sim.radius,
            "attach_offset": sim.offset,
            "link_length": params.link_length,
            "cable_length": sim.length,
            "stride": stride,
            "steps": trace_steps,
        }
    return Evaluation(metrics, sim.cable, trace)
