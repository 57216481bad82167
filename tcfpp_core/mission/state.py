"""The cable state carried from leg to leg, and its update from a driven track.

A tethered robot that visits goal after goal leaves, after every leg, the cable where the
next leg starts (the paper's Scenario 2, §3 and §6.2). :class:`CableState` is that state:
the robot's pose, the deployed cable and its homotopy class, and the taut length of that
class. :func:`advance` updates it from the track the robot drove:

* **class.** The cable is fixed at the base and its far end follows the robot, without
  ever passing through an obstacle, so the cable after the leg is homotopic to the cable
  before it followed by the robot's track: ``h(cable') = h(cable) ◇ h(track)`` (§2.1). This
  holds whatever the cable's shape, so the class is always computed this way;
* **shape.** A measured cable polyline when there is one; else the simulator's: the
  position-based cable (Eq. 6–7, :func:`~tcfpp_core.sim.cable.cable_step`) is moved with
  the attachment point of every pose of the track, then settled out of the obstacles
  (:mod:`~tcfpp_core.mission.settle`);
* **taut length.** The length of the shortest base→robot path of the class for a point
  (radius 0) on the raw obstacles: the cable pulled tight, as in Algorithm 2
  (:mod:`~tcfpp_core.homotopy.reference`);
* **remaining length.** ``cable.length`` minus the taut length: how much farther the
  cable lets the robot go.

Replaying the simulator's own track gives back the simulator's cable bit for bit: each
pose goes through the same kernel with the same inputs as in
:class:`~tcfpp_core.sim.simulator.TetheredSim` (a step the tether held fully, with no
motion, is skipped there and here). A sparse track (a robot reporting once a second) is
subdivided into steps no longer than one simulator step at full speed and turn rate
(``speed · Δt``, ``max_turn_rate · Δt``: 0.1 m and 0.2 rad by default), moving linearly in
position and along the shorter arc in heading.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import shapely
from numba import njit
from shapely.geometry import LineString

from tcfpp_core._types import FloatArray, HSignature, Point, Polyline
from tcfpp_core.exceptions import InvalidPath, InvalidProblem, NoPath
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.hsearch import DEFAULT_MAX_EXPANSIONS, shortest_path_in_class
from tcfpp_core.homotopy.signature import concat, h_signature
from tcfpp_core.mission.settle import settle_cable
from tcfpp_core.problem import (
    Cable,
    Frame,
    Pose,
    Problem,
    Robot,
    WorldMap,
    problem_from_dict,
    problem_to_dict,
)
from tcfpp_core.sim.cable import build_chain, cable_step, chain_capacity
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams
from tcfpp_core.sim.robot import wrap_angle
from tcfpp_core.sim.simulator import attach_point

__all__ = [
    "SHAPES",
    "CableState",
    "PoseTuple",
    "advance",
    "cable_state_from_dict",
    "first_crossing",
    "initial_state",
    "parse_points",
    "parse_track",
    "state_problem",
]

PoseTuple: TypeAlias = tuple[float, float, float]
"""A pose ``(x [m], y [m], θ [rad])``."""

SHAPES = ("initial", "simulated", "measured", "taut")
"""Where a state's cable shape comes from: the mission's initial placement, the simulator,
a measurement, or (when the simulated shape contradicts the class, see :func:`advance`)
the taut cable of the class."""

_MAX_TRACK = 100_000
"""Most poses one driven track may hold (after subdivision as well)."""


@dataclass(frozen=True)
class CableState:
    """The robot and its cable between two legs, in the grid frame (:meth:`to_dict` gives
    it in the map's frame).

    Attributes:
        pose: the robot's pose [m, rad].
        base: the cable's fixed end [m].
        length: the cable length L [m].
        nodes: the deployed cable, base first, attachment point (within the robot's
            radius of ``pose``) last [m].
        h_signature: the cable's class, base to the robot's centre.
        taut_length: length of the shortest base→robot path of that class, for a point
            on the raw obstacles [m] (an upper bound, the deployed length, when its search
            ran out of budget: ``taut_exact`` is then false).
        taut_exact: ``taut_length`` is the exact shortest length.
        shape: where ``nodes`` came from, one of :data:`SHAPES`.
    """

    pose: Pose
    base: Point
    length: float
    nodes: Polyline
    h_signature: HSignature
    taut_length: float
    taut_exact: bool = True
    shape: str = "initial"

    @property
    def remaining_length(self) -> float:
        """``length − taut_length`` [m]: how much farther the cable lets the robot go."""
        return self.length - self.taut_length

    @property
    def deployed_length(self) -> float:
        """Length of ``nodes`` [m]."""
        return path_length(self.nodes)

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """The state as JSON, its points and heading in ``frame``'s map frame (``None``:
        the grid frame, the stored form, unrounded: ``cable_state_from_dict`` gives it
        back)."""
        fr = frame or Frame()
        x, y = fr.to_map(self.pose.xy)
        return {
            "pose": [x, y, fr.heading_to_map(self.pose.theta)],
            "cable": {
                "base": list(fr.to_map(self.base)),
                "length": self.length,
                "nodes": fr.path_to_map(self.nodes),
                "h_signature": list(self.h_signature),
                "taut_length": self.taut_length,
                "taut_exact": self.taut_exact,
                "remaining_length": self.remaining_length,
                "deployed_length": self.deployed_length,
                "shape": self.shape,
            },
        }


def cable_state_from_dict(data: Mapping[str, Any]) -> CableState:
    """Inverse of :meth:`CableState.to_dict` in the grid frame (for stored states; no
    validation)."""
    c = data["cable"]
    x, y, th = (float(v) for v in data["pose"])
    return CableState(
        pose=Pose(x, y, th),
        base=(float(c["base"][0]), float(c["base"][1])),
        length=float(c["length"]),
        nodes=tuple((float(a), float(b)) for a, b in c["nodes"]),
        h_signature=tuple(int(v) for v in c["h_signature"]),
        taut_length=float(c["taut_length"]),
        taut_exact=bool(c["taut_exact"]),
        shape=str(c["shape"]),
    )


def _closed(nodes: Sequence[Point], centre: Point) -> Polyline:
    """The cable closed to the robot's centre (the class is taken base to centre; the
    closing segment lies in the robot's free disc)."""
    pts = tuple(nodes)
    return pts if pts[-1] == centre else (*pts, centre)


def _taut(
    wmap: WorldMap, base: Point, centre: Point, h: HSignature, deployed: float, budget: int
) -> tuple[float, bool]:
    try:
        path = shortest_path_in_class(wmap, 0.0, base, centre, h, max_expansions=budget)
    except NoPath:
        # Only when the budget ran out: the deployed cable realises the class, so its
        # length bounds the taut one.
        return deployed, False
    return path_length(path), True


def initial_state(problem: Problem, *, max_expansions: int = DEFAULT_MAX_EXPANSIONS) -> CableState:
    """The state of a problem: its start pose and its cable (straight from the base in
    Scenario 1, ``cable.nodes`` in Scenario 2)."""
    nodes = problem.cable_polyline
    h = h_signature(_closed(nodes, problem.start.xy), problem.map.anchors)
    taut, exact = _taut(
        problem.map, problem.cable.base, problem.start.xy, h, path_length(nodes), max_expansions
    )
    return CableState(
        pose=problem.start,
        base=problem.cable.base,
        length=problem.cable.length,
        nodes=nodes,
        h_signature=h,
        taut_length=taut,
        taut_exact=exact,
        shape="initial",
    )


def state_problem(
    state: CableState,
    goal: Pose,
    wmap: WorldMap,
    robot: Robot,
    *,
    link_length: float | None = None,
) -> Problem:
    """The planning problem of the next leg: from the state's pose, with its cable (links
    of ``link_length`` [m] when the mission's cable gives its own), to ``goal``.

    Raises:
        InvalidProblem: the goal is not a free position of the robot (field ``goal``).
    """
    draft = Problem(
        map=wmap,
        start=state.pose,
        goal=goal,
        cable=Cable(state.base, state.length, state.nodes, link_length),
        robot=robot,
    )
    # One validation path for every problem (goal clearance, the cable's rules).
    return problem_from_dict(problem_to_dict(draft))


def _number(v: object, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
        raise InvalidPath("must be a number", where)
    f = float(v)
    if not math.isfinite(f):
        raise InvalidPath("must be a finite number", where)
    return f


def parse_track(
    track: object, wmap: WorldMap, field: str = "poses", *, frame: Frame | None = None
) -> list[PoseTuple]:
    """A driven track given as input: ``[[x, y, θ], ...]`` or :class:`Pose` objects, in
    the grid frame; with ``frame``, given in its map frame and returned in the grid frame.

    Raises:
        InvalidPath: not a list of poses, a pose that is not three finite numbers
            (``field[i]``), or a position outside the map (``field[i]``).
    """
    if isinstance(track, str | bytes) or not isinstance(track, Sequence | np.ndarray):
        raise InvalidPath("must be a list of [x, y, theta] poses", field)
    if len(track) == 0:
        raise InvalidPath("must hold at least one pose", field)
    if len(track) > _MAX_TRACK:
        raise InvalidPath(f"at most {_MAX_TRACK} poses are accepted", field)
    out: list[PoseTuple] = []
    for i, p in enumerate(track):
        where = f"{field}[{i}]"
        if isinstance(p, Pose):
            vals = [p.x, p.y, p.theta]
        elif isinstance(p, str | bytes) or not isinstance(p, Sequence | np.ndarray) or len(p) != 3:
            raise InvalidPath("must be [x, y, theta] ([m], [m], [rad])", where)
        else:
            vals = [_number(c, where) for c in p]
        x, y, th = (float(v) for v in vals)
        if frame is not None:
            (gx, gy), gth = frame.to_grid((x, y)), frame.heading_to_grid(th)
        else:
            gx, gy, gth = x, y, th
        if not (0.0 <= gx <= wmap.width and 0.0 <= gy <= wmap.height):
            raise InvalidPath(f"({x:g}, {y:g}) lies outside the map", where)
        out.append((gx, gy, gth))
    return out


def parse_points(
    points: object, field: str, *, frame: Frame | None = None
) -> list[tuple[float, float]]:
    """Points given as input, ``[[x, y], ...]`` (a measured cable), in the grid frame;
    with ``frame``, given in its map frame and returned in the grid frame.

    Raises:
        InvalidPath: not a list of pairs of finite numbers (``field``, ``field[i]``).
    """
    if isinstance(points, str | bytes) or not isinstance(points, Sequence):
        raise InvalidPath("must be a list of [x, y] points", field)
    out = []
    for i, q in enumerate(points):
        if isinstance(q, str | bytes) or not isinstance(q, Sequence) or len(q) != 2:
            raise InvalidPath("must be a pair [x, y] of numbers", f"{field}[{i}]")
        x, y = (float(_number(c, f"{field}[{i}]")) for c in q)
        out.append(frame.to_grid((x, y)) if frame is not None else (x, y))
    return out


def first_crossing(wmap: WorldMap, pts: Sequence[Point]) -> tuple[int, int] | None:
    """``(segment index, obstacle index)`` of the first segment of ``pts`` entering an
    obstacle's interior, or ``None``."""
    if len(pts) < 2 or not wmap.shapes:
        return None
    line = LineString(pts)
    hit = [k for k, s in enumerate(wmap.shapes) if line.intersection(s).length > 1e-6]
    if not hit:
        return None
    segs = shapely.linestrings([[a, b] for a, b in itertools.pairwise(pts)])
    for i, seg in enumerate(segs):
        for k in hit:
            if seg.intersection(wmap.shapes[k]).length > 1e-6:
                return i, k
    return None


def _substeps(prev: PoseTuple, nxt: PoseTuple, max_step: float, max_turn: float) -> list[PoseTuple]:
    """The poses after ``prev`` up to ``nxt`` (included), no step longer than ``max_step``
    [m] or turning more than ``max_turn`` [rad]; ``[nxt]`` itself when it is one step."""
    d = math.dist(prev[:2], nxt[:2])
    turn = math.remainder(nxt[2] - prev[2], 2.0 * math.pi)
    k = max(1, math.ceil(d / max_step - 1e-9), math.ceil(abs(turn) / max_turn - 1e-9))
    if k == 1:
        return [nxt]
    out = [
        (
            prev[0] + (nxt[0] - prev[0]) * j / k,
            prev[1] + (nxt[1] - prev[1]) * j / k,
            prev[2] + turn * j / k,
        )
        for j in range(1, k)
    ]
    out.append(nxt)
    return out


@njit(cache=True)
def _replay(
    nodes: FloatArray,
    n: int,
    poses: FloatArray,
    start: FloatArray,
    offset: float,
    link: float,
    length: float,
) -> tuple[int, int]:
    # The same kernel call, with the same inputs, as a TetheredSim step that lands on the
    # pose: attachment point from the pose's heading, Eq. 6, pay-out, Eq. 7.
    scratch = np.empty_like(nodes)
    px = start[0]
    py = start[1]
    pth = start[2]
    for j in range(poses.shape[0]):
        x = poses[j, 0]
        y = poses[j, 1]
        th = poses[j, 2]
        c = math.cos(th)
        s = math.sin(th)
        for i in range(n):
            scratch[i, 0] = nodes[i, 0]
            scratch[i, 1] = nodes[i, 1]
        m, lim = cable_step(scratch, n, x - offset * c, y - offset * s, link, length, -c, -s)
        if lim:
            if x == px and y == py and th == pth:
                continue  # the simulator commits nothing for a fully held step
            return n, j
        for i in range(m):
            nodes[i, 0] = scratch[i, 0]
            nodes[i, 1] = scratch[i, 1]
        n = m
        px = x
        py = y
        pth = th
    return n, -1


_MAX_RESEEDS = 20
"""Most times one track may find the simulated cable at full length (each costs a search)."""


def _simulate_cable(
    state: CableState,
    dense: list[PoseTuple],
    index: list[int],
    wmap: WorldMap,
    radius: float,
    sim: SimParams,
    max_expansions: int,
) -> tuple[Polyline, int]:
    """The cable after moving its end with every pose of ``dense`` (``index[j]``: the
    input pose that ``dense[j]`` belongs to, for errors), and how many times it was laid
    taut.

    The model's reel is passive, so its cable lies slack along the route driven and can
    run out of length where a real cable, pulled, would straighten round the obstacles.
    A pose of the track that the model's cable cannot reach was reached by the robot, so
    there the cable is laid taut in its class (the shortest base→robot path), and the
    replay goes on from it; a pose even the taut cable cannot reach is an error.
    """
    offset = sim.attach_distance(radius)
    link = sim.link_length
    p = state.pose
    here = np.array([p.x, p.y, wrap_angle(p.theta)], dtype=np.float64)
    att = attach_point(p.x, p.y, float(here[2]), offset)
    chain, n, length = build_chain([*state.nodes[:-1], att], link, state.length)
    nodes = np.zeros((chain_capacity(length, link), 2), dtype=np.float64)
    nodes[:n] = chain[:n]
    poses = np.asarray(dense, dtype=np.float64).reshape(-1, 3)
    done = 0
    reseeds = 0
    while True:
        n, bad = _replay(nodes, n, poses[done:], here, offset, link, length)
        if bad < 0:
            return tuple((float(a), float(b)) for a, b in nodes[:n]), reseeds
        j = done + bad
        x, y, th = (float(v) for v in poses[j])
        moved = h_signature([p.xy, *((q[0], q[1]) for q in dense[: j + 1])], wmap.anchors)
        h = concat(state.h_signature, moved)
        where = f"poses[{index[j]}]"
        try:
            taut = shortest_path_in_class(
                wmap, 0.0, state.base, (x, y), h, max_expansions=max_expansions
            )
        except NoPath:
            taut = ()
        if not taut or path_length(taut) >= state.length or reseeds >= _MAX_RESEEDS:
            raise InvalidPath(
                f"the cable ({state.length:g} m) cannot reach this pose in class {list(h)}, "
                "even pulled taut",
                where,
            )
        reseeds += 1
        chain, n, length = build_chain(
            [*taut[:-1], attach_point(x, y, th, offset)], link, state.length
        )
        nodes = np.zeros((chain_capacity(length, link), 2), dtype=np.float64)
        nodes[:n] = chain[:n]
        here = poses[j].copy()
        done = j + 1


def advance(
    state: CableState,
    driven_track: Sequence[PoseTuple] | Sequence[Pose],
    problem_map: WorldMap,
    robot: Robot,
    *,
    measured_cable: Sequence[Point] | None = None,
    sim: SimParams = DEFAULT_SIM,
    max_expansions: int = DEFAULT_MAX_EXPANSIONS,
) -> CableState:
    """The state after the robot drove ``driven_track`` (see the module docstring).

    Args:
        state: the state before the leg.
        driven_track: the robot's poses ``(x, y, θ)`` [m, rad], grid frame, in order
            (:func:`parse_track` takes them from the map frame); the first within
            the robot's radius of ``state.pose`` (the track is taken to start at
            ``state.pose``); consecutive centres joined by straight segments that enter no
            obstacle.
        problem_map: the map.
        robot: the robot (its radius).
        measured_cable: the cable as measured at the end of the track, base first, robot
            last [m], grid frame; ``None``: the simulator's cable.
        sim: simulation parameters (link length, attachment offset, step sizes).
        max_expansions: search budget of the taut cable.

    Raises:
        InvalidPath: a malformed track (``poses[i]``); a first pose too far from the
            state's; a segment through an obstacle; a pose the cable cannot reach
            (``poses[i]``); a measured cable that breaks the problem's cable rules or
            whose class is not ``h(cable) ◇ h(track)`` (``measured_cable[...]``).
    """
    poses = parse_track(list(driven_track), problem_map)
    p0 = state.pose
    here: PoseTuple = (p0.x, p0.y, wrap_angle(p0.theta))
    gap = math.dist(poses[0][:2], here[:2])
    if gap > robot.radius + 1e-9:
        mx, my = problem_map.frame.to_map(p0.xy)
        raise InvalidPath(
            f"the track must start at the robot, within {robot.radius:g} m of "
            f"({mx:g}, {my:g}); it starts {gap:.3g} m away",
            "poses[0]",
        )
    if poses[0] == here:
        poses = poses[1:]
        first = 1
    else:
        first = 0
    centres: list[Point] = [here[:2], *(p[:2] for p in poses)]
    crossing = first_crossing(problem_map, centres)
    if crossing is not None:
        i, k = crossing
        raise InvalidPath(
            f"the straight move from the previous pose crosses obstacle {k + 1}; report "
            "the track densely enough that it stays in free space",
            f"poses[{i + first}]",
        )
    h = concat(state.h_signature, h_signature(centres, problem_map.anchors))
    end = Pose(*poses[-1]) if poses else p0
    last = len(driven_track) - 1
    if measured_cable is not None:
        measured = parse_points(measured_cable, "measured_cable")
        nodes = _checked(state, end, problem_map, robot, measured, last=last, measured=True)
        got = h_signature(_closed(nodes, end.xy), problem_map.anchors)
        if got != h:
            raise InvalidPath(
                f"its class {list(got)} is not the previous cable's class followed by the "
                f"driven track's, {list(h)} (a cable cannot pass through an obstacle)",
                "measured_cable",
            )
        shape = "measured"
    else:
        dense: list[PoseTuple] = []
        index: list[int] = []
        prev = here
        for j, p in enumerate(poses):
            steps = _substeps(prev, p, sim.speed * sim.dt, sim.max_turn_rate * sim.dt)
            dense += steps
            index += [j + first] * len(steps)
            prev = p
            if len(dense) > _MAX_TRACK:
                raise InvalidPath(f"longer than {_MAX_TRACK} simulator steps", "poses")
        simulated, _ = _simulate_cable(
            state, dense, index, problem_map, robot.radius, sim, max_expansions
        )
        nodes = settle_cable(problem_map, simulated)
        shape = "simulated"
    taut, exact = _taut(problem_map, state.base, end.xy, h, path_length(nodes), max_expansions)
    if exact and taut > state.length * (1.0 + 1e-9):
        raise InvalidPath(
            f"after it the cable would be of class {list(h)}, which needs {taut:.2f} m even "
            f"pulled taut, more than the cable's {state.length:g} m: no such track can have "
            "been driven",
            "poses",
        )
    if shape == "simulated":
        nodes, shape = _simulated_shape(
            state, end, problem_map, robot, nodes, h, last=last, budget=max_expansions
        )
    return CableState(
        pose=end,
        base=state.base,
        length=state.length,
        nodes=tuple(nodes),
        h_signature=h,
        taut_length=taut,
        taut_exact=exact,
        shape=shape,
    )


def _simulated_shape(
    state: CableState,
    end: Pose,
    wmap: WorldMap,
    robot: Robot,
    settled: Polyline,
    h: HSignature,
    *,
    last: int,
    budget: int,
) -> tuple[Polyline, str]:
    """The settled simulated cable, or the taut cable of class ``h`` where the model's
    cable cannot be kept: it has no collision response, so a dragged chain can cut over an
    obstacle (its class then contradicts ``h``, which no physical cable can change), and
    settling a cut-over chain can lengthen it past the cable's length."""
    try:
        if h_signature(_closed(settled, end.xy), wmap.anchors) == h:
            kept = _checked(state, end, wmap, robot, settled, last=last, measured=False)
            return kept, "simulated"
    except InvalidProblem as exc:
        if not (exc.field or "").startswith("cable"):
            raise
    try:
        taut = shortest_path_in_class(wmap, 0.0, state.base, end.xy, h, max_expansions=budget)
    except NoPath:
        raise InvalidPath(
            f"the simulated cable cannot be laid in class {list(h)} (search budget)", "poses"
        ) from None
    return _checked(state, end, wmap, robot, taut, last=last, measured=False), "taut"


def _checked(
    state: CableState,
    end: Pose,
    wmap: WorldMap,
    robot: Robot,
    cable: Sequence[Point] | Sequence[Sequence[float]],
    *,
    last: int,
    measured: bool,
) -> Polyline:
    """The cable, checked by the problem's rules with the robot at ``end``: the end pose a
    free position of the robot (else ``poses[last]``), the cable from the base to the robot,
    through no obstacle, no longer than the cable (a measured one: ``measured_cable...``)."""
    draft = problem_to_dict(
        Problem(map=wmap, start=end, goal=end, cable=Cable(state.base, state.length), robot=robot)
    )
    # The draft is in the map frame, as a problem's JSON is; the cable is in the grid frame.
    draft["cable"]["nodes"] = [list(wmap.frame.to_map((float(p[0]), float(p[1])))) for p in cable]
    try:
        problem = problem_from_dict(draft)
    except InvalidProblem as exc:
        field = exc.field or ""
        if field in ("start", "goal"):
            raise InvalidPath(exc.message, f"poses[{last}]") from None
        if not measured:
            raise
        if field.startswith("cable.nodes"):
            field = "measured_cable" + field.removeprefix("cable.nodes")
        else:
            field = "measured_cable"
        raise InvalidPath(exc.message, field) from None
    return problem.cable_polyline
