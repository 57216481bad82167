"""Scenario 2 problems (deployed cable) generated as the paper's §6.2 describes.

For each bundled Scenario 1 map (``dots-1..5``, ``complex-1..5``):

1. run a Scenario 1 simulation: the robot tracks, with pure pursuit and unreeling the
   cable (:func:`~tcfpp_core.sim.evaluate.evaluate_path`), the training guide of the
   map's reference class (:func:`~tcfpp_core.learning.guide.guide_path`: Algorithm 2's
   class drawn with 0.5 m to spare, the path a TCFPP run trains along);
2. record the final robot pose and cable;
3. make them the initial state of a Scenario 2 problem (``cable.nodes``);
4. assign the next goal (the paper gives no rule; ours): the point of a 0.25 m grid
   farthest from the robot that

   * is at least ``r + 0.1`` m from every obstacle, ``r + 0.5`` m from the walls and
     ``r + 2`` m from the laid cable, and at least 2 m from the robot;
   * has a feasible reference path for the deployed cable;
   * is not a trip back along the cable: at most 0.5 m of that reference path runs
     within ``r + 0.2`` m of the laid cable, leaving out the cable's last metre (the
     route starts at the cable's end);
5. turn the robot on the spot, with the paper's turn action, to face the point 1 m along
   that reference path; the cable follows as in any simulated step (settled as below);
6. keep the goal only if tracking the leg's training guide from there reaches it: the
   cable is not taut, so its full length can stop the robot short of a goal whose taut
   cable fits (Algorithm 2's test).

Why these choices (``docs/simulation.md`` §8 has the history and the figures): routes
that start back along the laid cable, or a start facing the wall the Scenario 1 run
ended at, make a crash the best policy under the paper's reward and γ = 0.9 (the first
stretch is all turn and cable–robot penalties, the goal is far beyond a 10-step
horizon), and no DQN run reached the goal on such problems.

Steps 2, 3 and 5 are the missions' own update of the cable state,
:func:`tcfpp_core.mission.state.advance`: the tracked (or turned) poses are replayed
through the simulator's cable model, which gives the simulator's cable bit for bit, and
the cable is *settled* (:func:`~tcfpp_core.mission.settle.settle_cable`): it must not cross
an obstacle's interior (:func:`~tcfpp_core.problem.problem_from_dict` rejects it; the
position-based model lets a dragged cable cut corners), so nodes inside an obstacle move to
the nearest point 1 mm outside it, and a segment still crossing one is rerouted along the
obstacle's boundary offset by 1 mm, the shorter way round.

Files: ``tcfpp_core/maps/data/scenario2/<map>-s2.json``. Regenerate from the repository
root with ``python -m tools.mapgen.scenario2`` (about 3 minutes; ``--check`` compares
instead of writing). This module writes files but prints nothing unless run as a script.
It is a tool, not part of the installed package: it imports the core, never the reverse.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import LineString
from shapely.geometry import Point as ShapelyPoint
from shapely.ops import substring

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidProblem, TcfppError
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.reference import compute_reference_path
from tcfpp_core.learning.guide import guide_path
from tcfpp_core.maps import load_problem
from tcfpp_core.mission.settle import settle_cable
from tcfpp_core.mission.state import CableState, PoseTuple, advance, initial_state
from tcfpp_core.problem import Problem, Robot, problem_from_dict, problem_to_dict
from tcfpp_core.sim.evaluate import Evaluation, evaluate_path
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.robot import ACTIONS
from tcfpp_core.sim.simulator import TetheredSim
from tools.mapgen._writer import BUNDLED_DATA, write_or_check

__all__ = [
    "SCENARIO2_SOURCES",
    "build_all",
    "build_scenario2",
    "main",
    "settle_cable",
]

SCENARIO2_SOURCES: tuple[str, ...] = tuple(
    f"{fam}-{i}" for fam in ("dots", "complex") for i in range(1, 6)
)
"""The Scenario 1 maps each Scenario 2 problem is generated from (paper §6.2, Table 2)."""

_DATA = BUNDLED_DATA / "scenario2"
_GRID = 0.25  # candidate goal grid [m]
_OBSTACLE_CLEARANCE = 0.1  # goal clearance beyond the robot radius [m]
_WALL_CLEARANCE = 0.5  # goal clearance from the map's walls beyond the robot radius [m]
_CABLE_CLEARANCE = 2.0  # goal distance from the laid cable beyond the robot radius [m]
_MIN_TRAVEL = 2.0  # the next goal is at least this far from the robot [m]
_OVER_CABLE_WIDTH = 0.2  # the route is "over the cable" within r + this of it [m]
_MAX_OVER_CABLE = 0.5  # most route length over the laid cable [m]
_ATTACHED = 1.0  # cable length at the robot left out of that (one robot diameter) [m]
_FACE_AHEAD = 1.0  # the robot turns to face the point this far along the route [m]
_MAX_CANDIDATES = 4000
_DECIMALS = 6


def _radius_only(problem: Problem) -> Problem:
    """The problem without the clearance margin: the legs follow the paper's reference
    path (the shortest of its class for the robot's radius), as when they were drawn."""
    return dataclasses.replace(problem, robot=Robot(problem.robot.radius, 0.0))


def _reference(problem: Problem) -> Polyline | None:
    result = compute_reference_path(_radius_only(problem))
    return result.reference_path if result.feasible else None


def _guide(problem: Problem) -> Polyline | None:
    """The training guide of the problem's reference class (what a TCFPP run trains along
    and what the generator tracks), or ``None`` if no class is feasible."""
    result = compute_reference_path(_radius_only(problem))
    if not result.feasible or result.reference_path is None:
        return None
    return guide_path(problem, result.h_signature or (), result.reference_path)


def _shortened(problem: Problem, slack: float, need: float) -> float:
    """The cable length [m] of a leg whose cable is ``slack`` times ``need``, the taut
    length [m] its reference class needs at the goal (rounded up to 0.1 m), and at least
    the deployed length plus one link."""
    deployed = path_length(problem.cable_polyline)
    return math.ceil(10 * max(slack * need, deployed + 0.2)) / 10


def _route_over_cable(route: Polyline, cable: Polyline, width: float) -> float:
    """Length [m] of ``route`` that runs within ``width`` of ``cable``, leaving out the
    cable's last :data:`_ATTACHED` m (the route starts at the cable's end, so it is always
    near that part)."""
    line = LineString(cable)
    laid = substring(line, 0.0, max(line.length - _ATTACHED, 0.0))
    return float(LineString(route).intersection(laid.buffer(width)).length)


def _face_route(problem: Problem, route: Polyline) -> CableState:
    """The state after the robot turns on the spot, with the paper's turn action
    (ω = ±2 rad/s), to face the point :data:`_FACE_AHEAD` m along ``route``."""
    sim = TetheredSim(problem)
    track: list[PoseTuple] = [(problem.start.x, problem.start.y, float(sim.pose[2]))]
    line = LineString(route)
    target = line.interpolate(min(_FACE_AHEAD, line.length))
    turn_rate = ACTIONS[2][1]  # the "turn left" action's ω [rad/s]
    step = turn_rate * sim.params.dt  # one turn step [rad]
    for _ in range(math.ceil(math.pi / step) + 1):
        x, y, th = (float(v) for v in sim.pose)
        err = math.remainder(math.atan2(target.y - y, target.x - x) - th, 2 * math.pi)
        if abs(err) <= step / 2:
            break
        sim.step(0.0, math.copysign(turn_rate, err))
        track.append((float(sim.pose[0]), float(sim.pose[1]), float(sim.pose[2])))
    return advance(initial_state(problem), track, problem.map, problem.robot)


def _round(v: float) -> float:
    return round(v, _DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0


def _candidates(problem: Problem, cable: Polyline) -> list[Point]:
    r = problem.robot.radius
    w, h = problem.map.width, problem.map.height
    line = LineString(cable)
    robot = problem.start.xy
    out: list[tuple[float, Point]] = []
    lo = r + _WALL_CLEARANCE
    nx, ny = math.floor((w - 2 * lo) / _GRID), math.floor((h - 2 * lo) / _GRID)
    for i in range(nx + 1):
        for j in range(ny + 1):
            p = (_round(lo + i * _GRID), _round(lo + j * _GRID))
            if math.dist(p, robot) < _MIN_TRAVEL:
                continue
            sp = ShapelyPoint(p)
            if line.distance(sp) < r + _CABLE_CLEARANCE:
                continue
            if any(s.distance(sp) < r + _OBSTACLE_CLEARANCE for s in problem.map.shapes):
                continue
            # farthest first; ties broken by the point itself, so the order is total
            out.append((-math.dist(p, robot), p))
    out.sort()
    return [p for _, p in out[:_MAX_CANDIDATES]]


def build_scenario2(
    name: str,
    *,
    source: Problem | None = None,
    accept: Callable[[Problem, Polyline, Evaluation], bool] | None = None,
    out_name: str | None = None,
    note: str = "",
    limit: int | None = None,
    max_over_cable: float = _MAX_OVER_CABLE,
    shuffle_seed: int | None = None,
    first_leg: str = "guide",
    cable_slack: float | None = None,
    sim: SimParams = DEFAULT_SIM,
) -> dict[str, Any]:
    """The Scenario 2 problem JSON generated from the bundled Scenario 1 map ``name``.

    Args:
        name: the Scenario 1 map.
        source: that map's problem, if it is not bundled (yet); else it is loaded.
        accept: a further test of a candidate leg, given the leg, its reference path and
            the tracking of its guide (with the trace): the harder group's rule.
        out_name: the problem's name (default ``<name>-s2``).
        note: a sentence added to the description.
        limit: try at most this many goals (farthest first); ``None``: all of them.
        max_over_cable: most route length over the laid cable [m] (the harder group lets
            the route run along the cable for longer).
        shuffle_seed: try the goals in a random order drawn from this seed instead of
            farthest first (so that ``limit`` goals spread over the map).
        first_leg: the path the Scenario 1 run tracks to lay the cable: ``"guide"`` (the
            training guide, 0.5 m to spare) or ``"reference"`` (Algorithm 2's shortest
            path of the class, clearance the robot's radius only: the cable is laid close
            round the obstacles, as after the paper's own Scenario 1 runs).
        cable_slack: give each candidate leg a cable this many times the taut length its
            reference class needs at the goal (at least the deployed length plus 0.2 m),
            instead of the Scenario 1 map's: a cable that runs nearly taut by the goal.
        sim: the simulation settings of the candidate leg's guide tracking, the one that
            ``accept`` judges (the harder group tracks with the paper's unit links); the
            Scenario 1 run that lays the cable keeps the defaults.

    Raises:
        InvalidProblem: the Scenario 1 tracking did not reach its goal, or no next goal
            passes the checks (field ``name``); an unknown ``first_leg`` (field
            ``first_leg``).
    """
    p1 = source if source is not None else load_problem(name)
    if first_leg not in ("guide", "reference"):
        raise InvalidProblem("must be 'guide' or 'reference'", "first_leg")
    s1_path = _guide(p1) if first_leg == "guide" else _reference(p1)
    if s1_path is None:
        raise InvalidProblem(f"{name} has no feasible reference path", "name")
    ev = evaluate_path(p1, s1_path)
    if not ev.metrics.reached_goal:
        raise InvalidProblem(f"the Scenario 1 tracking of {name} did not reach its goal", "name")
    after = advance(initial_state(p1), ev.track, p1.map, p1.robot)
    x, y, th = after.pose.x, after.pose.y, after.pose.theta
    cable = after.nodes
    base = problem_to_dict(p1)
    base["name"] = out_name or f"{name}-s2"
    base["start"] = {"x": _round(x), "y": _round(y), "theta": _round(th)}
    base["cable"]["nodes"] = [[_round(a), _round(b)] for a, b in cable]
    # the deployed cable may exceed nothing: keep the Scenario 1 cable length
    staged = problem_from_dict({**base, "goal": {"x": p1.start.x, "y": p1.start.y}})
    goals = _candidates(staged, staged.cable.nodes or cable)
    if shuffle_seed is not None:
        perm = np.random.default_rng(shuffle_seed).permutation(len(goals))
        goals = [goals[int(k)] for k in perm]
    for gx, gy in goals[:limit]:
        data = {**base, "goal": {"x": gx, "y": gy}}
        data["description"] = (
            f"Scenario 2 from {name}: start pose and deployed cable are the final state of a "
            f"Scenario 1 pure-pursuit tracking of the training guide of {name}'s reference "
            f"class, then a turn on the spot to face the next goal's route; the next goal "
            f"({gx:g}, {gy:g}) is the admissible free point farthest from the robot that "
            "keeps clear of the obstacles, the walls and the cable, whose reference path "
            "does not run back along the cable, and which tracking reaches." + note
        )
        try:
            prob = problem_from_dict(data)
            ref = compute_reference_path(_radius_only(prob))
            route = ref.reference_path if ref.feasible else None
            if route is not None and cable_slack is not None and ref.required_cable_length:
                cut = _shortened(prob, cable_slack, ref.required_cable_length)
                data["cable"] = {**data["cable"], "length": cut}
                prob = problem_from_dict(data)
                route = _reference(prob)
        except TcfppError:
            continue
        width = prob.robot.radius + _OVER_CABLE_WIDTH
        if route is None or _route_over_cable(route, cable, width) > max_over_cable:
            continue
        try:
            faced = _face_route(prob, route)
            fx, fy, fth = faced.pose.x, faced.pose.y, faced.pose.theta
            data["start"] = {"x": _round(fx), "y": _round(fy), "theta": _round(fth)}
            nodes = [[_round(a), _round(b)] for a, b in faced.nodes]
            data["cable"] = {**data["cable"], "nodes": nodes}
            leg = problem_from_dict(data)
            guide = _guide(leg)
            if guide is None:
                continue
            ev = evaluate_path(leg, guide, sim, record_trace=accept is not None)
            if not ev.metrics.reached_goal:
                continue  # the cable's full length stops the robot short of the goal
            if accept is not None and not accept(leg, route, ev):
                continue
        except TcfppError:
            continue
        order = ["name", "description", "map", "robot", "start", "goal", "cable"]
        return {k: data[k] for k in order}
    raise InvalidProblem(f"no admissible next goal for {name}", "name")


def build_all() -> list[dict[str, Any]]:
    """Every Scenario 2 problem, in :data:`SCENARIO2_SOURCES` order."""
    return [build_scenario2(n) for n in SCENARIO2_SOURCES]


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or with ``--check`` compare) ``maps/data/scenario2/<map>-s2.json``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--check", action="store_true", help="compare, do not write")
    ap.add_argument("--out", type=Path, default=_DATA, help="output folder")
    args = ap.parse_args(argv)
    stale = write_or_check(build_all(), args.out, check=args.check)
    if stale:
        sys.stderr.write(f"stale scenario 2 files: {', '.join(stale)}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
