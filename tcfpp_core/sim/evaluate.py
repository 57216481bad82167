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

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tcfpp_core._types import FloatArray, Point, Polyline
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.problem import Frame, Problem
from tcfpp_core.sim.metrics import Metrics, per_minute
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.paths import path_length, validate_path
from tcfpp_core.sim.pursuit import pursuit_command
from tcfpp_core.sim.simulator import StepFlags, TetheredSim

__all__ = [
    "HEADING_TOLERANCE",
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

HEADING_TOLERANCE = math.radians(1.0)
"""The final turn in place stops within this of ``goal.theta`` [rad]."""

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
        track: the robot pose ``(x, y, θ)`` [m, rad] at the start and after every step,
            unrounded (not serialised): the driven track, e.g. for
            :func:`tcfpp_core.mission.state.advance`.
    """

    metrics: Metrics
    final_cable: Polyline
    trace: dict[str, Any] | None = None
    track: tuple[tuple[float, float, float], ...] = field(default=(), repr=False, compare=False)

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """``{"metrics": {...}, "final_cable": [[x, y], ...], "trace": {...} | null}``.

        With the map's ``frame`` (not the identity), every position and heading of the
        answer (``final_cable``, ``metrics.final_pose``, the trace's poses and cables) is
        given in the map frame, as the problem's input was.
        """
        out: dict[str, Any] = {
            "metrics": self.metrics.to_dict(),
            "final_cable": [list(p) for p in self.final_cable],
            "trace": self.trace,
        }
        if frame is None or frame.is_identity:
            return out
        out["final_cable"] = [list(frame.to_map((p[0], p[1]))) for p in self.final_cable]
        x, y, th = self.metrics.final_pose
        out["metrics"]["final_pose"] = [*frame.to_map((x, y)), frame.heading_to_map(th)]
        if self.trace is not None:
            steps = []
            for step in self.trace["steps"]:
                px, py, pth = step["pose"]
                steps.append(
                    {
                        **step,
                        "pose": [*frame.to_map((px, py)), frame.heading_to_map(pth)],
                        "cable": [list(frame.to_map((q[0], q[1]))) for q in step["cable"]],
                    }
                )
            out["trace"] = {**self.trace, "steps": steps}
        return out


def default_time_limit(length: float, params: SimParams) -> float:
    """Tracking time limit [s]: ``params.time_limit``, else ``3 · L_path / speed + 30``
    capped at :data:`MAX_TIME_LIMIT`."""
    if params.time_limit is not None:
        return params.time_limit
    return min(3.0 * length / params.speed + 30.0, MAX_TIME_LIMIT)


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
    length = path_length(pts)
    sim = TetheredSim(problem, params)
    max_steps = math.ceil(default_time_limit(length, params) / params.dt - 1e-9)
    recorder = None
    if record_trace:
        recorder = _TraceRecorder(sim, stride=max(1, math.ceil(max_steps / MAX_TRACE_STEPS)))
    track = [_pose(sim)]
    tally, termination = _track(sim, np.asarray(pts, dtype=np.float64), max_steps, recorder, track)
    turn_steps = 0
    if problem.goal_heading and termination == "goal":
        turn_steps = _turn_to(sim, problem.goal.theta, max_steps, tally, recorder, track)
    metrics = _metrics(problem, sim, tally, termination, length)
    if problem.goal_heading:
        err = abs(_wrap(float(sim.pose[2]) - problem.goal.theta))
        metrics = dataclasses.replace(
            metrics, turn_in_place_steps=turn_steps, goal_heading_error=err
        )
    trace = recorder.finish(sim, tally.steps) if recorder is not None else None
    return Evaluation(metrics, sim.cable, trace, tuple(track))


def _pose(sim: TetheredSim) -> tuple[float, float, float]:
    return (float(sim.pose[0]), float(sim.pose[1]), float(sim.pose[2]))


@dataclass
class _Tally:
    """Running counts of one tracking run (the raw numbers behind :class:`Metrics`)."""

    deployed_max: float
    """Largest deployed cable length so far [m]."""
    steps: int = 0
    n_co: int = 0
    n_cr: int = 0
    n_robot_obstacle: int = 0
    n_out_of_map: int = 0
    tether_events: int = 0
    stall: int = 0
    """Consecutive tether-limited steps up to now."""
    driven: float = 0.0
    """Distance driven by the robot centre [m]."""

    def add(self, flags: StepFlags, moved: float, deployed: float) -> None:
        """Count one step that moved the centre ``moved`` [m] and left ``deployed`` [m]."""
        self.steps += 1
        self.n_co += flags.cable_obstacle
        self.n_cr += flags.cable_robot
        self.n_robot_obstacle += flags.robot_obstacle
        self.n_out_of_map += flags.out_of_map
        self.driven += moved
        if flags.tether_limit:
            self.tether_events += 1
            self.stall += 1
        else:
            self.stall = 0
        self.deployed_max = max(self.deployed_max, deployed)


def _track(
    sim: TetheredSim,
    path: FloatArray,
    max_steps: int,
    recorder: _TraceRecorder | None,
    track: list[tuple[float, float, float]],
) -> tuple[_Tally, str]:
    """Drive ``sim`` along ``path`` (``(n, 2)`` [m]) with pure pursuit until the centre is
    within ``goal_tolerance`` of the last point (``"goal"``), ``max_steps`` steps are done
    (``"time_limit"``) or the full-length cable has held the robot for
    :data:`TETHER_STALL_STEPS` steps (``"tether_limit"``); the pose after each step is
    appended to ``track``."""
    params = sim.params
    ex, ey = float(path[-1, 0]), float(path[-1, 1])
    pose = sim.pose  # updated in place by every step
    tally = _Tally(deployed_max=sim.deployed_length)
    seg = 0
    while True:
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        if math.hypot(x - ex, y - ey) <= params.goal_tolerance:
            return tally, "goal"
        if tally.steps >= max_steps:
            return tally, "time_limit"
        v, w, seg = pursuit_command(
            x,
            y,
            th,
            path,
            seg,
            params.lookahead,
            params.speed,
            params.max_turn_rate,
            params.turn_in_place_angle,
        )
        flags = sim.step(v, w)
        track.append(_pose(sim))
        moved = math.hypot(float(pose[0]) - x, float(pose[1]) - y)
        tally.add(flags, moved, sim.deployed_length)
        if recorder is not None:
            recorder.after_step(sim, tally.steps, flags)
        if tally.stall >= TETHER_STALL_STEPS:
            return tally, "tether_limit"


def _wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def _turn_to(
    sim: TetheredSim,
    theta: float,
    max_steps: int,
    tally: _Tally,
    recorder: _TraceRecorder | None,
    track: list[tuple[float, float, float]],
) -> int:
    """Turn in place (``v = 0``) to heading ``theta`` [rad] at up to ``max_turn_rate``,
    the shorter way round; returns the steps taken (also counted in ``tally``)."""
    params = sim.params
    pose = sim.pose
    n = 0
    while tally.steps < max_steps:
        err = _wrap(theta - float(pose[2]))
        if abs(err) <= HEADING_TOLERANCE:
            break
        w = max(-params.max_turn_rate, min(params.max_turn_rate, err / params.dt))
        flags = sim.step(0.0, w)
        track.append(_pose(sim))
        tally.add(flags, 0.0, sim.deployed_length)
        n += 1
        if recorder is not None:
            recorder.after_step(sim, tally.steps, flags)
    return n


def _metrics(
    problem: Problem, sim: TetheredSim, tally: _Tally, termination: str, length: float
) -> Metrics:
    """The §6.2 metrics of a finished run of path length ``length`` [m]."""
    time_s = tally.steps * sim.params.dt
    fx, fy, fth = (float(v) for v in sim.pose)
    gx, gy = problem.goal.xy
    reached_goal = math.hypot(fx - gx, fy - gy) <= sim.params.goal_tolerance
    if termination == "goal" and not reached_goal:
        termination = "path_end"  # the path ended somewhere else than the goal
    return Metrics(
        path_length=length,
        n_co_per_min=per_minute(tally.n_co, time_s),
        n_cr_per_min=per_minute(tally.n_cr, time_s),
        reached_goal=reached_goal,
        time_s=time_s,
        cable_length_used=tally.deployed_max,
        tether_limit_events=tally.tether_events,
        steps=tally.steps,
        n_co_steps=tally.n_co,
        n_cr_steps=tally.n_cr,
        robot_obstacle_steps=tally.n_robot_obstacle,
        out_of_map_steps=tally.n_out_of_map,
        tracked_length=tally.driven,
        reached_path_end=termination in ("goal", "path_end"),
        termination=termination,
        final_pose=(fx, fy, fth),
    )


class _TraceRecorder:
    """Collects the trace of the module docstring: the initial state, every ``stride``-th
    step, and the last step."""

    def __init__(self, sim: TetheredSim, stride: int) -> None:
        self.stride = stride
        self.steps: list[dict[str, Any]] = [_trace_step(sim, 0.0, sim.contacts())]
        self._pending: StepFlags | None = None  # flags of the latest unrecorded step

    def after_step(self, sim: TetheredSim, step: int, flags: StepFlags) -> None:
        """Record step number ``step`` (1-based) if it falls on the stride."""
        if step % self.stride == 0:
            self.steps.append(_trace_step(sim, step * sim.params.dt, flags))
        else:
            self._pending = flags

    def finish(self, sim: TetheredSim, steps: int) -> dict[str, Any]:
        """The trace JSON after ``steps`` steps, the last step recorded if it was not."""
        if self._pending is not None and steps % self.stride != 0:
            self.steps.append(_trace_step(sim, steps * sim.params.dt, self._pending))
        return {
            "dt": sim.params.dt,
            "robot_radius": sim.radius,
            "attach_offset": sim.offset,
            "link_length": sim.params.link_length,
            "cable_length": sim.length,
            "stride": self.stride,
            "steps": self.steps,
        }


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
