"""A mission: one robot's sequence of legs on one map, the cable carried from leg to leg.

The mission is a value: every operation takes a :class:`Mission` and returns a new one,
so the service (which stores it in Redis) and the command line (which keeps it in a local
file) share these semantics exactly.

* :func:`new_mission`: a map, a robot, a cable (base, length, initial placement) and a
  start pose; the first state is the problem's (:func:`~tcfpp_core.mission.state.initial_state`).
* :func:`request_leg`: plan the next goal from the current state
  (:func:`~tcfpp_core.mission.plan.plan_leg`). A feasible leg is added, *planned*; an
  infeasible one is refused (the mission is unchanged but for the default below) and the
  answer carries the unwinding advice.
* :func:`report_progress`: the robot's driven poses (and optionally a measured cable)
  advance the state (:func:`~tcfpp_core.mission.state.advance`). They belong to the open
  leg (planned, or being driven); a report with no open leg is a move of its own, a leg
  without a goal. ``done=False`` keeps the leg open for more reports.
* **The default.** A planned leg with no report is taken as driven *at the next leg
  request*, or when a report says ``planned=True`` (:func:`drive_planned`): the simulator
  tracks the leg's guide with pure pursuit
  (:func:`~tcfpp_core.sim.evaluate.evaluate_path`) from the current state, and that track
  advances the state. A leg being driven (some reports came) is closed as reported.

Every state is kept: ``states[0]`` is the initial one, and each report (or assumed drive)
appends one, so the cable's class and length can be read over time.

**Frames.** Everything a mission takes and shows is in the map's frame (``map.frame``, a
map_server YAML's ``origin``), as for a reference path: the creation body, each leg's
goal, the reported poses and measured cable, the plans and their advice, and
``Mission.to_dict(mission.map.frame)`` and :meth:`Mission.history`. Inside, the mission
works in the grid frame of the map's geometry, and its stored form
(``Mission.to_dict()``, read back by :func:`mission_from_dict`) keeps the states and legs
in the grid frame, so that storing and reading a mission gives it back bit for bit (a
rotation there and back is exact only up to rounding). On a map without ``frame`` the two
frames coincide.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import InvalidOption, InvalidProblem, TcfppError
from tcfpp_core.homotopy.reference import HomotopyParams
from tcfpp_core.mission.plan import LegPlan, plan_leg
from tcfpp_core.mission.state import (
    CableState,
    PoseTuple,
    advance,
    cable_state_from_dict,
    initial_state,
    parse_points,
    parse_track,
    state_problem,
)
from tcfpp_core.problem import Frame, Pose, Problem, Robot, WorldMap, problem_from_dict
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams

__all__ = [
    "LEG_STATUSES",
    "MISSION_FORMAT",
    "Leg",
    "Mission",
    "Report",
    "drive_planned",
    "mission_from_dict",
    "new_mission",
    "report_progress",
    "request_leg",
]

MISSION_FORMAT = "tcfpp-mission/1"
"""The ``format`` of a mission's JSON (a local mission file, a stored record)."""

LEG_STATUSES = ("planned", "driving", "driven")
"""A leg is planned (no report yet), being driven (reports with ``done=False``) or driven."""

_NEW_KEYS = {"map", "robot", "cable", "start", "planner", "name", "description"}
_PLANNER_KEYS = {
    f.name for f in dataclasses.fields(HomotopyParams) if f.name not in ("report_expansions",)
}


@dataclass(frozen=True)
class Report:
    """One progress report of a leg.

    Attributes:
        source: ``"reported"`` (poses sent by the robot or the operator) or
            ``"assumed"`` (the planned leg's simulated tracking, see the module docstring).
        track: the driven poses ``(x, y, θ)`` [m, rad], grid frame.
        measured: a measured cable came with it.
        state: index in :attr:`Mission.states` of the state after it.
        termination: for ``"assumed"``, how the simulated tracking ended (``"goal"``,
            ``"tether_limit"``, ...).
    """

    source: str
    track: tuple[PoseTuple, ...]
    measured: bool
    state: int
    termination: str | None = None

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """The report as JSON, its track in ``frame``'s map frame (``None``: grid frame)."""
        return {
            "source": self.source,
            "track": [list(_to_map(p, frame)) for p in self.track],
            "measured": self.measured,
            "state": self.state,
            "termination": self.termination,
        }


@dataclass(frozen=True)
class Leg:
    """One leg.

    Attributes:
        index: its position in :attr:`Mission.legs`.
        goal: its goal (grid frame), or ``None`` for a move reported without a planned leg.
        plan: the plan's JSON (:meth:`~tcfpp_core.mission.plan.LegPlan.to_dict`, map
            frame), or ``None``.
        guide: the path the default drive tracks [m] (grid frame; ``()`` without a plan).
        status: one of :data:`LEG_STATUSES`.
        reports: its progress reports, in order.
        start_state: index of the state it starts from.
    """

    index: int
    goal: Pose | None
    plan: Mapping[str, Any] | None
    guide: Polyline
    status: str
    reports: tuple[Report, ...]
    start_state: int

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """The leg as JSON, its points in ``frame``'s map frame (``None``: grid frame)."""
        fr = frame or Frame()
        goal = None if self.goal is None else fr.to_map(self.goal.xy)
        return {
            "index": self.index,
            "goal": None if goal is None else {"x": goal[0], "y": goal[1]},
            "status": self.status,
            "start_state": self.start_state,
            "end_state": self.reports[-1].state if self.reports else None,
            "driven_by": self.reports[-1].source if self.reports else None,
            "plan": None if self.plan is None else dict(self.plan),
            "guide": fr.path_to_map(self.guide),
            "reports": [r.to_dict(fr) for r in self.reports],
        }


@dataclass(frozen=True)
class Mission:
    """A mission (see the module docstring).

    Attributes:
        problem: the creation problem's JSON (map, robot, start, cable; map frame).
        map: the map (its geometry in the grid frame, ``map.frame`` places it).
        robot: the robot.
        planner: Algorithm 2's method and budgets for every leg.
        states: every state, the initial one first.
        legs: the legs, in order.
    """

    problem: Mapping[str, Any]
    map: WorldMap
    robot: Robot
    planner: HomotopyParams
    states: tuple[CableState, ...]
    legs: tuple[Leg, ...] = ()

    @property
    def state(self) -> CableState:
        """The current state."""
        return self.states[-1]

    @property
    def link_length(self) -> float | None:
        """The creation cable's own link length [m] (``cable.link_length``), or ``None``
        for the simulator's: every leg's problem and driven cable uses it."""
        cable = self.problem.get("cable")
        value = cable.get("link_length") if isinstance(cable, Mapping) else None
        return None if value is None else float(value)

    @property
    def sim(self) -> SimParams:
        """The simulation parameters of the mission's cable (its own links, if given)."""
        link = self.link_length
        return DEFAULT_SIM if link is None else dataclasses.replace(DEFAULT_SIM, link_length=link)

    @property
    def open_leg(self) -> Leg | None:
        """The last leg if it is planned or being driven."""
        if self.legs and self.legs[-1].status != "driven":
            return self.legs[-1]
        return None

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """The mission as JSON: its stored form with ``frame=None`` (states and legs in the
        grid frame; :func:`mission_from_dict` gives it back), or with their points in
        ``frame``'s map frame (``self.map.frame``: as the mission is shown). The plans
        are kept as they were answered, in the map frame."""
        out = {
            "format": MISSION_FORMAT,
            "problem": dict(self.problem),
            "planner": _planner_dict(self.planner),
            "states": [s.to_dict(frame) for s in self.states],
            "legs": [leg.to_dict(frame) for leg in self.legs],
        }
        if frame is not None:
            out["frame"] = "map"  # shown, not stored: mission_from_dict refuses it
        return out

    def history(self) -> list[dict[str, Any]]:
        """The cable over time: one row per state (pose in the map frame, class, taut,
        deployed and remaining length, and the leg that led to it)."""
        after: dict[int, int] = {}
        for leg in self.legs:
            for r in leg.reports:
                after[r.state] = leg.index
        rows = []
        for i, s in enumerate(self.states):
            rows.append(
                {
                    "state": i,
                    "leg": after.get(i),
                    "pose": list(_to_map((s.pose.x, s.pose.y, s.pose.theta), self.map.frame)),
                    "h_signature": list(s.h_signature),
                    "taut_length": s.taut_length,
                    "deployed_length": s.deployed_length,
                    "remaining_length": s.remaining_length,
                    "shape": s.shape,
                }
            )
        return rows


def _planner_dict(p: HomotopyParams) -> dict[str, Any]:
    return {k: getattr(p, k) for k in sorted(_PLANNER_KEYS)}


def _planner(data: object) -> HomotopyParams:
    if data is None:
        return HomotopyParams()
    if not isinstance(data, Mapping):
        raise InvalidOption("must be an object", "planner")
    unknown = sorted(set(data) - _PLANNER_KEYS)
    if unknown:
        raise InvalidOption(
            f"unknown field; allowed are {sorted(_PLANNER_KEYS)}", f"planner.{unknown[0]}"
        )
    try:
        return HomotopyParams(**dict(data))
    except InvalidOption as exc:
        raise InvalidOption(exc.message, f"planner.{exc.field}") from None


def _creation_problem(data: Mapping[str, Any]) -> Problem:
    start = data.get("start")
    goal = dict(start) if isinstance(start, Mapping) else start
    if isinstance(goal, dict):
        goal.pop("theta", None)
    body = {k: v for k, v in data.items() if k not in ("planner",)}
    return problem_from_dict({**body, "goal": goal})


def new_mission(data: object) -> Mission:
    """A new mission from ``{"map", "robot"?, "cable": {"base", "length", "nodes"?,
    "link_length"?}, "start": {"x", "y", "theta"?}, "planner"?: {HomotopyParams fields},
    "name"?, "description"?}``.

    Raises:
        InvalidProblem: naming the field (``cable.nodes[3]``, ``start``, ...).
        InvalidOption: a bad planner option (``planner.<field>``).
    """
    if not isinstance(data, Mapping):
        raise InvalidProblem("the mission must be a JSON object", "body")
    unknown = sorted(set(data) - _NEW_KEYS)
    if unknown:
        raise InvalidProblem(f"unknown field; allowed fields are {sorted(_NEW_KEYS)}", unknown[0])
    if "start" not in data:
        raise InvalidProblem("missing required field", "start")
    planner = _planner(data.get("planner"))
    problem = _creation_problem(data)
    body = {k: v for k, v in data.items() if k != "planner"}
    first = initial_state(problem, max_expansions=planner.max_expansions)
    return Mission(body, problem.map, problem.robot, planner, (first,))


def mission_from_dict(data: Mapping[str, Any]) -> Mission:
    """A mission from its JSON (:meth:`Mission.to_dict`).

    Raises:
        InvalidProblem: not a mission of this format (field ``format``), or a bad
            creation problem.
    """
    if not isinstance(data, Mapping) or data.get("format") != MISSION_FORMAT:
        raise InvalidProblem(f"not a mission file (format {MISSION_FORMAT!r})", "format")
    if data.get("frame") == "map":
        raise InvalidProblem(
            "this is a mission as shown (its positions in the map frame), not a mission "
            "file; use the mission file itself",
            "frame",
        )
    try:
        body = data["problem"]
        problem = _creation_problem(body)
        planner = _planner(data.get("planner"))
        states = tuple(cable_state_from_dict(s) for s in data["states"])
        legs = tuple(_leg_from_dict(d) for d in data["legs"])
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, TcfppError):
            raise
        raise InvalidProblem(f"malformed mission: {exc!r}", "mission") from None
    return Mission(body, problem.map, problem.robot, planner, states, legs)


def _leg_from_dict(d: Mapping[str, Any]) -> Leg:
    g = d["goal"]
    return Leg(
        index=int(d["index"]),
        goal=None if g is None else Pose(float(g["x"]), float(g["y"])),
        plan=d["plan"],
        guide=tuple((float(x), float(y)) for x, y in d["guide"]),
        status=str(d["status"]),
        reports=tuple(
            Report(
                source=str(r["source"]),
                track=tuple((float(a), float(b), float(c)) for a, b, c in r["track"]),
                measured=bool(r["measured"]),
                state=int(r["state"]),
                termination=r.get("termination"),
            )
            for r in d["reports"]
        ),
        start_state=int(d["start_state"]),
    )


def _parse_goal(goal: object, frame: Frame) -> Pose:
    """The goal ``{x, y}`` of the map frame (or a :class:`Pose` of it), in the grid frame."""
    if isinstance(goal, Pose):
        x, y = goal.x, goal.y
    elif isinstance(goal, Mapping):
        for k in ("x", "y"):
            v = goal.get(k)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise InvalidProblem("must be a number", f"goal.{k}")
        x, y = float(goal["x"]), float(goal["y"])
    else:
        raise InvalidProblem("must be an object {x, y}", "goal")
    gx, gy = frame.to_grid((x, y))
    return Pose(gx, gy)


def drive_planned(mission: Mission) -> Mission:
    """Take the open leg as driven: a planned one by the simulated tracking of its guide
    (see the module docstring), one being driven as reported so far. No open leg: the
    mission unchanged."""
    leg = mission.open_leg
    if leg is None:
        return mission
    if leg.status == "driving" or leg.goal is None or not leg.guide:
        return _replace_leg(mission, dataclasses.replace(leg, status="driven"))
    state = mission.state
    problem = state_problem(
        state, leg.goal, mission.map, mission.robot, link_length=mission.link_length
    )
    ev = evaluate_path(problem, leg.guide)
    after = advance(
        state,
        ev.track,
        mission.map,
        mission.robot,
        sim=mission.sim,
        max_expansions=mission.planner.max_expansions,
    )
    report = Report("assumed", ev.track, False, len(mission.states), ev.metrics.termination)
    done = dataclasses.replace(leg, status="driven", reports=(*leg.reports, report))
    return _replace_leg(dataclasses.replace(mission, states=(*mission.states, after)), done)


def _replace_leg(mission: Mission, leg: Leg) -> Mission:
    legs = list(mission.legs)
    legs[leg.index] = leg
    return dataclasses.replace(mission, legs=tuple(legs))


def request_leg(
    mission: Mission, goal: object, *, h_signature: Sequence[int] | None = None
) -> tuple[Mission, LegPlan, Leg | None]:
    """Close the open leg (:func:`drive_planned`), then plan ``goal`` from the current state.

    Returns:
        ``(mission, plan, leg)``: ``leg`` is the added leg, ``None`` when the plan is
        infeasible (the plan then carries the advice, and the mission only the closed leg).

    Raises:
        InvalidProblem: a bad goal (``goal``, ``goal.x``).
        InvalidOption: a bad class (``h_signature[i]``).
        NoPath: the goal is not connected to the robot, or no path of the class.
    """
    target = _parse_goal(goal, mission.map.frame)
    mission = drive_planned(mission)
    plan = plan_leg(
        mission.state,
        target,
        mission.map,
        mission.robot,
        params=mission.planner,
        h_signature=h_signature,
    )
    if not plan.feasible:
        return mission, plan, None
    leg = Leg(
        index=len(mission.legs),
        goal=target,
        plan=plan.to_dict(),
        guide=plan.guide or (),
        status="planned",
        reports=(),
        start_state=len(mission.states) - 1,
    )
    return dataclasses.replace(mission, legs=(*mission.legs, leg)), plan, leg


def report_progress(
    mission: Mission,
    poses: Sequence[PoseTuple] | Sequence[Pose] | None = None,
    *,
    measured_cable: Sequence[Point] | None = None,
    done: bool = True,
    planned: bool = False,
) -> Mission:
    """Advance the mission by a report (see the module docstring).

    Args:
        mission: the mission.
        poses: the driven poses ``[x, y, θ]`` [m, rad] in the map frame, starting at the
            robot.
        measured_cable: the cable measured at the end of the poses (base first) [m], map
            frame.
        done: the report ends its leg.
        planned: instead of poses, the robot drove the open leg's plan
            (:func:`drive_planned`).

    Raises:
        InvalidPath: a bad track or measured cable (``poses[i]``, ``measured_cable[i]``),
            or neither / both of ``poses`` and ``planned`` (``poses``).
    """
    if planned:
        if poses is not None or measured_cable is not None:
            raise InvalidOption("planned=true takes no poses and no measured cable", "planned")
        if mission.open_leg is None:
            raise InvalidOption("there is no open leg whose plan could be driven", "planned")
        return drive_planned(mission)
    if poses is None:
        raise InvalidOption("give the driven poses, or planned=true", "poses")
    fr = mission.map.frame
    track = parse_track(poses, mission.map, frame=fr)
    cable = (
        None if measured_cable is None else parse_points(measured_cable, "measured_cable", frame=fr)
    )
    after = advance(
        mission.state,
        track,
        mission.map,
        mission.robot,
        measured_cable=cable,
        sim=mission.sim,
        max_expansions=mission.planner.max_expansions,
    )
    index = len(mission.states)
    report = Report("reported", tuple(track), cable is not None, index)
    states = (*mission.states, after)
    status = "driven" if done else "driving"
    leg = mission.open_leg
    if leg is None:
        leg = Leg(len(mission.legs), None, None, (), status, (report,), index - 1)
        return dataclasses.replace(mission, states=states, legs=(*mission.legs, leg))
    leg = dataclasses.replace(leg, status=status, reports=(*leg.reports, report))
    return _replace_leg(dataclasses.replace(mission, states=states), leg)


def _to_map(p: PoseTuple, frame: Frame | None) -> PoseTuple:
    """A grid-frame pose in ``frame``'s map frame (``None``: unchanged)."""
    if frame is None or frame.is_identity:
        return p
    x, y = frame.to_map((p[0], p[1]))
    return (x, y, frame.heading_to_map(p[2]))
