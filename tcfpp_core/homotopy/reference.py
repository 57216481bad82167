"""The reference path (paper §4.2, Algorithm 2): shortest start→goal path whose cable fits.

For start→goal candidates in order of length, the class of the cable once the robot has
reached the goal is ``h(current cable) ◇ h(candidate)``; the cable needed is the length
of the shortest base→goal path of that class (the taut cable). The first candidate whose
required length is below ``cable.length`` is the reference path.

Cable clearance (our choice, see ``docs/homotopy.md``): the cable is thin and wraps tight
on the raw obstacles, so the taut cable is a shortest path of a point (``radius = 0``) on
the raw obstacles, in the map box. The robot's candidates keep the robot's clearance.

Completeness of the default method. Let ``T`` be the taut length of the current cable
(shortest base→start path of its class) and ``L`` the cable length. If class ``h`` is
feasible, its cable class ``g = h(c) ◇ h`` has a taut path shorter than ``L``, and the
reversed taut current cable followed by that taut path is a thin start→goal path of
class ``h`` shorter than ``T + L``. So:

1. the robot's classes are enumerated in order of length up to ``B = T + L + margin``;
   the first feasible one is the answer (exactly Algorithm 2 over a complete list);
2. if none is, the thin start→goal classes shorter than ``T + L`` (a finite, complete
   list) are checked: if none of them is feasible, no robot path of any length can be
   (``proof: "exhaustive"``);
3. otherwise those classes (feasible for the cable, not driven within ``B``) are looked
   for among longer robot paths with a fifth of the budget; a class found is the answer,
   else ``proof: "bounded"`` lists them (they are typically not drivable at all: a
   gap the cable passes but the robot does not).

The required length of a candidate of robot length ``l`` is at most ``T + l`` (the
robot's path is also a cable path), so each cable look-up has a finite bound too.

Clearance and guide (ours, not the paper's). The class is chosen as above, for a disc of
the robot's radius. The returned path is then the shortest path *of that class* for a disc
of ``radius + clearance`` (``robot.clearance``), so it keeps the safety margin wherever the
class allows it; where a gap of the class is narrower, it is the path for the radius alone
(the shortest of the class: it keeps what room there is) and ``clearance.below_margin``
lists the segments that come closer than ``radius + clearance`` to an obstacle or a wall.
The ``guide`` is the same class drawn for ``radius + kept + guide_margin`` (else the
returned path itself): a
path a pure-pursuit tracker can follow without touching anything, cheap enough for the
synchronous call (one more search on a cached graph). Neither changes the class, hence
neither changes the cable or the feasibility.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

from tcfpp_core._types import HSignature, Point, Polyline
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.defaults import DEFAULT_GRID_RESOLUTION, DEFAULT_K
from tcfpp_core.homotopy.hsearch import (
    DEFAULT_MAX_EXPANSIONS,
    ClassEnumerator,
    ClassPath,
    TargetSearch,
    shortest_path_in_class,
)
from tcfpp_core.homotopy.signature import concat, h_signature
from tcfpp_core.homotopy.visibility import (
    DEFAULT_QUAD_SEGS,
    MIN_RADIUS,
    VisibilityGraph,
    visibility_graph,
)
from tcfpp_core.problem import Frame, Problem

__all__ = [
    "INFEASIBLE_MESSAGE",
    "METHODS",
    "Candidate",
    "HomotopyParams",
    "ReferencePathResult",
    "compute_reference_path",
]

METHODS = ("default", "yen")
"""Enumeration methods: the complete H-augmented search, or the paper's Algorithm 1."""

_DRAW_QUAD_SEGS = 2
"""Disc approximation of the clearance and guide drawings (an 8-gon, circumradius
``1.08 r``): they only need to keep their margin, which a coarser outer polygon keeps with
room to spare, on graphs about half the size."""

_LATE_BUDGET_DIVISOR = 5
"""The search for a robot path beyond the bound gets this fraction of the budget."""

INFEASIBLE_MESSAGE = (
    "The goal is unreachable with this cable placement and length: no homotopy class of "
    "start-to-goal paths keeps the taut cable shorter than {length:g} m. "
    "Please redefine the goal."
)
"""The paper's advice (§4.2) when no candidate is feasible."""


@dataclass(frozen=True)
class HomotopyParams:
    """Parameters of the reference-path computation.

    Attributes:
        method: ``"default"`` (H-augmented visibility-graph search, complete within a
            length bound) or ``"yen"`` (the paper's Algorithm 1).
        k: paths per Yen run, ``method="yen"`` only (paper §4.1: 120).
        grid_resolution: configuration-space grid cell [m], ``method="yen"`` only.
        quad_segs: disc approximation of the default method, ``q`` polygon edges per
            quarter circle; path lengths exceed the exact disc's by at most
            ``r (1 / cos(pi / 4q) - 1)`` per radian of turning (0.0098 m/rad at q=4,
            r=0.5 m).
        bound_margin: added to ``taut(current cable) + cable.length`` to bound the robot
            enumeration [m] (default method; see the module docstring).
        max_expansions: search budget per enumeration, in (vertex, signature) states.
        max_candidates: most candidates examined before giving up (``complete: false``).
        report_expansions: budget of the search that reports the exact required cable
            length of infeasible candidates (longer than the cable); reporting only,
            feasibility never depends on it.
        guide_margin: room the guide keeps beyond ``radius + clearance`` where the class
            allows it [m] (see the module doc).
        max_search_bytes: memory budget of each enumeration [B] (default method), or
            ``None``; past it :class:`~tcfpp_core.exceptions.TooComplex` is raised
            (``limit="max_search_bytes"``).
        deadline_s: wall-clock budget of the whole computation [s] (default method),
            checked inside the enumerations, or ``None``; past it ``TooComplex``
            (``limit="deadline_s"``).
    """

    method: str = "default"
    k: int = DEFAULT_K
    grid_resolution: float = DEFAULT_GRID_RESOLUTION
    quad_segs: int = DEFAULT_QUAD_SEGS
    bound_margin: float = 1.0
    max_expansions: int = DEFAULT_MAX_EXPANSIONS
    max_candidates: int = 500
    report_expansions: int = 2_000
    guide_margin: float = 0.25
    max_search_bytes: int | None = None
    deadline_s: float | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InvalidOption(f"must be one of {list(METHODS)}, got {self.method!r}", "method")
        for name, lo, hi in (
            ("k", 1, 100_000),
            ("quad_segs", 1, 64),
            ("max_expansions", 1, 10**8),
            ("max_candidates", 1, 10**6),
            ("report_expansions", 0, 10**8),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InvalidOption(f"must be an integer in [{lo}, {hi}], got {v!r}", name)
        res = self.grid_resolution
        if not isinstance(res, int | float) or not math.isfinite(res) or res <= 0:
            raise InvalidOption("must be a positive finite number [m]", "grid_resolution")
        for name in ("bound_margin", "guide_margin"):
            m = getattr(self, name)
            if (
                isinstance(m, bool)
                or not isinstance(m, int | float)
                or not math.isfinite(m)
                or m < 0
            ):
                raise InvalidOption("must be a non-negative finite number [m]", name)
        b = self.max_search_bytes
        if b is not None and (isinstance(b, bool) or not isinstance(b, int) or b < 1):
            raise InvalidOption("must be a positive integer [B] or None", "max_search_bytes")
        d = self.deadline_s
        if d is not None and (not isinstance(d, int | float) or not math.isfinite(d) or d <= 0):
            raise InvalidOption("must be a positive finite number [s] or None", "deadline_s")


@dataclass(frozen=True)
class Candidate:
    """One examined start→goal class (a row of Algorithm 2's loop).

    Attributes:
        h_signature: class of the start→goal path.
        length: its shortest path's length [m].
        cable_h_signature: class of the cable at the goal, ``h(c_cur) ◇ h_signature``.
        required_cable_length: taut length of that cable [m]; ``None`` when the method
            found no base→goal path of that class (Yen only).
        feasible: ``required_cable_length < cable.length``.
        path: the candidate path [m] (not serialised).
        required_cable_length_at_least: when ``required_cable_length`` is ``None`` for an
            infeasible candidate (its exact value is not computed past a small reporting
            budget), a lower bound on it [m], at least ``cable.length``.
    """

    h_signature: HSignature
    length: float
    cable_h_signature: HSignature
    required_cable_length: float | None
    feasible: bool
    path: Polyline = field(repr=False, compare=False)
    required_cable_length_at_least: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The candidate as in the response JSON."""
        return {
            "h_signature": list(self.h_signature),
            "length": self.length,
            "cable_h_signature": list(self.cable_h_signature),
            "required_cable_length": self.required_cable_length,
            "feasible": self.feasible,
            "required_cable_length_at_least": self.required_cable_length_at_least,
        }


@dataclass(frozen=True)
class ReferencePathResult:
    """The answer of Algorithm 2.

    Attributes:
        feasible: a feasible class was found.
        method: the enumeration method used.
        reference_path: the chosen path, start first, goal last [m], or ``None``.
        length: its length [m], or ``None``.
        h_signature: its class, or ``None``.
        cable_h_signature: class of the cable at the goal when following it, or ``None``.
        required_cable_length: taut length of that cable [m], or ``None``.
        cable_length: ``cable.length`` [m].
        current_cable_h_signature: class of the current cable (base→start).
        current_cable_taut_length: taut length of the current cable [m] (default method;
            ``None`` when its search ran out of budget: the deployed length then bounds
            the searches instead).
        candidates: every examined candidate, in order of length.
        message: ``None``, or the advice when infeasible.
        complete: the search covered every class within ``search_bound`` (default) or
            every path Yen returned (yen); ``False`` when a budget ran out.
        search_bound: the robot enumeration's length bound [m] (default method).
        proof: when infeasible (default method): ``"exhaustive"`` if no class is feasible
            even for a thin path (then no robot path can be feasible, whatever its
            length), ``"bounded"`` if some classes are feasible for a thin path but the
            robot has no path of them within ``search_bound`` (listed in
            ``thin_only_classes``); ``None`` otherwise.
        thin_only_classes: those classes.
        guide: the chosen class drawn with room to spare (module doc), or ``None``.
        clearance_kept: the margin beyond the radius the reference path was drawn with
            [m] (``robot.clearance``, or less where the class has no room), or ``None``.
        below_margin: segments of the reference path that come closer than
            ``radius + clearance`` to an obstacle or wall: ``(index, clearance beyond the
            radius [m])``.
        frame: the map's frame; paths are stored in the grid frame and serialised in it.
        goal_theta: the requested goal heading [rad, grid frame], or ``None``.
    """

    feasible: bool
    method: str
    reference_path: Polyline | None
    length: float | None
    h_signature: HSignature | None
    cable_h_signature: HSignature | None
    required_cable_length: float | None
    cable_length: float
    current_cable_h_signature: HSignature
    current_cable_taut_length: float | None
    candidates: tuple[Candidate, ...]
    message: str | None
    complete: bool
    search_bound: float | None
    proof: str | None = None
    thin_only_classes: tuple[HSignature, ...] = ()
    guide: Polyline | None = None
    clearance_kept: float | None = None
    below_margin: tuple[tuple[int, float], ...] = ()
    frame: Frame = field(default_factory=Frame)
    goal_theta: float | None = None

    def _points(self, path: Polyline | None) -> list[list[float]] | None:
        if path is None:
            return None
        return [list(self.frame.to_map(p)) for p in path]

    def _poses(self, path: Polyline | None) -> dict[str, Any] | None:
        """nav_msgs/Path style: ``frame_id`` and poses ``{x, y, yaw}`` in the map frame;
        each pose faces along its outgoing segment, the last one the goal heading (or the
        last segment's)."""
        if path is None:
            return None
        fr = self.frame
        poses = []
        for i, p in enumerate(path):
            a, b = (path[i], path[i + 1]) if i + 1 < len(path) else (path[i - 1], path[i])
            yaw = math.atan2(b[1] - a[1], b[0] - a[0]) if a != b else 0.0
            if i + 1 == len(path) and self.goal_theta is not None:
                yaw = self.goal_theta
            x, y = fr.to_map(p)
            poses.append({"x": x, "y": y, "yaw": fr.heading_to_map(yaw)})
        return {"frame_id": fr.frame_id, "poses": poses}

    def to_dict(self) -> dict[str, Any]:
        """The response JSON of ``tcfpp reference-path`` / ``POST /v1/reference-paths``.

        Paths are in the map frame: ``reference_path`` (bare points, as before) and
        ``path`` / ``guide`` (``frame_id`` and poses).
        """
        return {
            "feasible": self.feasible,
            "method": self.method,
            "frame_id": self.frame.frame_id,
            "reference_path": self._points(self.reference_path),
            "path": self._poses(self.reference_path),
            "guide": self._poses(self.guide),
            "clearance": {
                "kept": self.clearance_kept,
                "below_margin": [{"segment": i, "clearance": c} for i, c in self.below_margin],
            },
            "length": self.length,
            "h_signature": None if self.h_signature is None else list(self.h_signature),
            "cable": {
                "h_signature": (
                    None if self.cable_h_signature is None else list(self.cable_h_signature)
                ),
                "required_length": self.required_cable_length,
                "length": self.cable_length,
                "current_h_signature": list(self.current_cable_h_signature),
                "current_taut_length": self.current_cable_taut_length,
            },
            "candidates": [c.to_dict() for c in self.candidates],
            "message": self.message,
            "complete": self.complete,
            "search_bound": self.search_bound,
            "proof": self.proof,
            "thin_only_classes": [list(h) for h in self.thin_only_classes],
        }


def _current_cable(problem: Problem) -> tuple[Point, ...]:
    """The cable base→robot, closed to the robot's centre (the attachment point lies in
    the robot's clear disc, so the closing segment crosses no obstacle)."""
    pts = problem.cable_polyline
    start = problem.start.xy
    return pts if pts[-1] == start else (*pts, start)


class _CableLengths:
    """Taut base→goal cable length per class, from one lazily advanced search."""

    def __init__(self, it: ClassEnumerator) -> None:
        self._it = it
        self._found: dict[HSignature, float] = {}
        self._last = 0.0
        self._done = False

    @property
    def budget_exhausted(self) -> bool:
        """The underlying search stopped on its budget."""
        return self._it.budget_exhausted

    @property
    def lower_bound(self) -> float:
        """Every class not found yet is at least this long [m]."""
        if self._done and not self._it.budget_exhausted:
            return self._it.bound
        return self._last

    def required(self, g: HSignature, cap: float) -> float | None:
        while g not in self._found:
            if self._done or self._last > cap:
                return None
            try:
                cp = next(self._it)
            except StopIteration:
                self._done = True
                return None
            self._found.setdefault(cp.h_signature, cp.length)
            self._last = cp.length
        return self._found[g]


class _CableOracle:
    """Required cable lengths: exact below ``L`` (decides feasibility, complete), and,
    for reporting only, exact above ``L`` within a small separate budget. The two
    enumerations are started only when a targeted search leaves a class unanswered."""

    def __init__(
        self,
        graph: VisibilityGraph,
        base: Point,
        goal: Point,
        length: float,
        report_bound: float,
        budget: int,
        report_budget: int,
        limits: dict[str, Any],
    ) -> None:
        self.length = length
        self._graph, self._base, self._goal, self._budget = graph, base, goal, budget
        self._report_bound, self._report_budget = report_bound, report_budget
        self._limits = limits
        self._feasibility: _CableLengths | None = None
        self._report: _CableLengths | None = None
        self._limits = limits

    @property
    def feasibility(self) -> _CableLengths:
        """The lazily started enumeration of base→goal classes shorter than ``L``."""
        if self._feasibility is None:
            self._feasibility = _CableLengths(
                ClassEnumerator(
                    self._graph,
                    self._base,
                    self._goal,
                    bound=self.length,
                    max_expansions=self._budget,
                    with_paths=False,
                    **self._limits,
                )
            )
        return self._feasibility

    @property
    def report(self) -> _CableLengths:
        """The lazily started reporting enumeration (small budget)."""
        if self._report is None:
            self._report = _CableLengths(
                ClassEnumerator(
                    self._graph,
                    self._base,
                    self._goal,
                    bound=self._report_bound,
                    max_expansions=self._report_budget,
                    with_paths=False,
                    **self._limits,
                )
            )
        return self._report

    @property
    def feasibility_budget_exhausted(self) -> bool:
        """The feasibility enumeration (if started) stopped on its budget."""
        return self._feasibility is not None and self._feasibility.budget_exhausted

    def look_up(self, g: HSignature, cap: float) -> tuple[float | None, bool, float | None]:
        """``(required length or None, feasible, lower bound when the length is None)``
        for cable class ``g``; ``cap`` bounds the length (taut current cable plus the
        candidate's length).

        A targeted search for ``g`` (:class:`TargetSearch`) answers first; the lazily
        advanced enumeration (complete within ``L``) only when it finds nothing."""
        found = next(
            TargetSearch(
                self._graph,
                self._base,
                self._goal,
                g,
                bound=max(self.length, cap),
                max_expansions=self._budget,
                with_paths=False,
                **self._limits,
            ),
            None,
        )
        if found is not None:
            return found.length, found.length < self.length, None
        req = self.feasibility.required(g, cap=self.length)
        if req is not None:
            return req, req < self.length, None
        exact = self.report.required(g, cap=cap)
        if exact is not None:
            return exact, False, None
        return None, False, max(self.length, self.report.lower_bound)


def _result(
    problem: Problem,
    method: str,
    h_c: HSignature,
    taut: float | None,
    cands: list[Candidate],
    complete: bool,
    bound: float | None,
) -> ReferencePathResult:
    chosen = next((c for c in cands if c.feasible), None)
    length = problem.cable.length
    if chosen is None:
        return ReferencePathResult(
            feasible=False,
            method=method,
            reference_path=None,
            length=None,
            h_signature=None,
            cable_h_signature=None,
            required_cable_length=None,
            cable_length=length,
            current_cable_h_signature=h_c,
            current_cable_taut_length=taut,
            candidates=tuple(cands),
            message=INFEASIBLE_MESSAGE.format(length=length),
            complete=complete,
            search_bound=bound,
        )
    return ReferencePathResult(
        feasible=True,
        method=method,
        reference_path=chosen.path,
        length=chosen.length,
        h_signature=chosen.h_signature,
        cable_h_signature=chosen.cable_h_signature,
        required_cable_length=chosen.required_cable_length,
        cable_length=length,
        current_cable_h_signature=h_c,
        current_cable_taut_length=taut,
        candidates=tuple(cands),
        message=None,
        complete=complete,
        search_bound=bound,
    )


def _default(problem: Problem, params: HomotopyParams) -> ReferencePathResult:
    deadline = None if params.deadline_s is None else time.monotonic() + params.deadline_s
    limits: dict[str, Any] = {"max_bytes": params.max_search_bytes, "deadline": deadline}
    wmap = problem.map
    start, goal, base = problem.start.xy, problem.goal.xy, problem.cable.base
    radius = problem.robot.radius
    cable = _current_cable(problem)
    h_c = h_signature(cable, wmap.anchors)
    budget = params.max_expansions
    robot_graph = visibility_graph(wmap, radius, params.quad_segs, deadline=deadline)
    cable_graph = visibility_graph(wmap, 0.0, params.quad_segs, deadline=deadline)
    taut_known: float | None
    try:
        taut_path = shortest_path_in_class(
            wmap, 0.0, base, start, h_c, max_expansions=budget, **limits
        )
        taut = path_length(taut_path)
        taut_known = taut
    except NoPath:
        # Only when the budget ran out (the cable itself realises its class). The deployed
        # length is an upper bound on the taut one, and every bound below stays valid
        # (only wider) with an upper bound in place of T.
        taut = path_length(cable)
        taut_known = None
    length = problem.cable.length
    bound = taut + length + params.bound_margin
    robot_it = ClassEnumerator(
        robot_graph, start, goal, bound=bound, max_expansions=budget, **limits
    )
    oracle = _CableOracle(
        cable_graph,
        base,
        goal,
        length,
        report_bound=taut + bound + 1e-6,
        budget=budget,
        report_budget=params.report_expansions,
        limits=limits,
    )

    def candidate(cp: ClassPath) -> Candidate:
        g = concat(h_c, cp.h_signature)
        req, ok, at_least = oracle.look_up(g, cap=taut + cp.length + 1e-6)
        return Candidate(cp.h_signature, cp.length, g, req, ok, cp.path, at_least)

    cands: list[Candidate] = []
    complete = True
    for cp in robot_it:
        cands.append(candidate(cp))
        if cands[-1].feasible:
            break
        if len(cands) >= params.max_candidates:
            complete = False
            break
    else:
        complete = not robot_it.budget_exhausted
    # A feasibility search that ran out of budget may have missed a feasible class.
    complete = complete and not oracle.feasibility_budget_exhausted
    if not cands and complete:
        # Nothing within the bound: still report the shortest class, for the operator.
        first = next(
            ClassEnumerator(robot_graph, start, goal, max_expansions=budget, **limits), None
        )
        if first is not None:
            cands.append(candidate(first))
    result = _result(problem, "default", h_c, taut_known, cands, complete, bound)
    if result.feasible or not complete:
        return result
    # Certificate: every feasible class has a thin start->goal path shorter than
    # taut + L (the taut current cable reversed, then the taut cable to the goal).
    thin = ClassEnumerator(
        cable_graph,
        start,
        goal,
        bound=taut + length,
        max_expansions=budget,
        with_paths=False,
        **limits,
    )
    thin_only: list[HSignature] = []
    for cp in thin:
        req = oracle.feasibility.required(concat(h_c, cp.h_signature), cap=length)
        if req is not None and req < length:
            thin_only.append(cp.h_signature)
    if thin.budget_exhausted or oracle.feasibility_budget_exhausted:
        return result
    if not thin_only:
        return dataclasses.replace(result, proof="exhaustive")
    # Classes feasible for the cable but not driven within the bound: look for a longer
    # robot path of one of them (a smaller budget: they may not be realisable at all).
    targets = set(thin_only)
    late = ClassEnumerator(
        robot_graph,
        start,
        goal,
        max_expansions=max(1, budget // _LATE_BUDGET_DIVISOR),
        **limits,
    )
    for cp in late:
        if cp.h_signature in targets:
            cands.append(candidate(cp))
            return _result(problem, "default", h_c, taut_known, cands, complete, bound)
    return dataclasses.replace(result, proof="bounded", thin_only_classes=tuple(thin_only))


def _yen(problem: Problem, params: HomotopyParams) -> ReferencePathResult:
    # networkx is imported only here: the default method's import path stays light.
    from tcfpp_core.homotopy.yen import enum_all_h_signatures

    wmap = problem.map
    start, goal, base = problem.start.xy, problem.goal.xy, problem.cable.base
    radius = problem.robot.radius
    h_c = h_signature(_current_cable(problem), wmap.anchors)
    kw: dict[str, Any] = {"k": params.k, "resolution": params.grid_resolution}
    d1 = enum_all_h_signatures(wmap, radius, start, goal, **kw)  # Algorithm 2, line 2
    d2 = enum_all_h_signatures(wmap, radius, base, goal, **kw)  # line 3
    rows = sorted(  # lines 4-8
        ((h, p, path_length(p)) for h, p in d1.items()),
        key=lambda t: t[2],
    )
    cands: list[Candidate] = []
    for h, path, length in rows:  # lines 9-16
        g = concat(h_c, h)
        bg = d2.get(g)
        req = None if bg is None else path_length(bg)
        feasible = req is not None and req < problem.cable.length
        cands.append(Candidate(h, length, g, req, feasible, path))
        if feasible:
            break
    return _result(problem, "yen", h_c, None, cands, True, None)


def compute_reference_path(
    problem: Problem, params: HomotopyParams | None = None
) -> ReferencePathResult:
    """Algorithm 2: the reference path of ``problem``, or why there is none.

    Args:
        problem: a validated problem.
        params: method and budgets (defaults: the complete default method).

    Returns:
        the result; ``feasible=False`` with the paper's advice when no class is feasible.

    Raises:
        NoPath: start and goal are not connected at all.
        TooComplex: ``params.max_search_bytes`` or ``params.deadline_s`` was hit.
    """
    params = params or HomotopyParams()
    deadline = None if params.deadline_s is None else time.monotonic() + params.deadline_s
    result = _yen(problem, params) if params.method == "yen" else _default(problem, params)
    return _draw(problem, params, result, deadline)


def _in_class(
    problem: Problem,
    params: HomotopyParams,
    h: HSignature,
    length: float,
    margins: list[float],
    deadline: float | None,
) -> tuple[Polyline, float] | None:
    """The shortest path of class ``h`` for the first of ``radius + m`` (``m`` in
    ``margins``) that has one, and that ``m``."""
    r = problem.robot.radius
    for m in margins:
        try:
            # a radius below MIN_RADIUS is a point, as for the class search: a robot of
            # 1e-12 m and one of 1e-7 m draw on one graph
            drawn_r = (0.0 if r < MIN_RADIUS else r) + m
            graph = visibility_graph(
                problem.map, drawn_r, min(params.quad_segs, _DRAW_QUAD_SEGS), deadline=deadline
            )
            found = next(
                TargetSearch(
                    graph,
                    problem.start.xy,
                    problem.goal.xy,
                    h,
                    bound=2.0 * length + 4.0 * (r + m) + 1.0,
                    max_expansions=params.max_expansions,
                    max_bytes=params.max_search_bytes,
                    deadline=deadline,
                ),
                None,
            )
        except NoPath:  # start or goal closer than r + m to an obstacle
            continue
        if found is not None:
            return found.path, m
    return None


def _draw(
    problem: Problem,
    params: HomotopyParams,
    result: ReferencePathResult,
    deadline: float | None = None,
) -> ReferencePathResult:
    """The chosen class drawn with the clearance, its guide and the clearance report."""
    from tcfpp_core.geometry.clearance import clearance_field

    goal_theta = problem.goal.theta if problem.goal_heading else None
    out = dataclasses.replace(result, frame=problem.map.frame, goal_theta=goal_theta)
    if not result.feasible or result.reference_path is None or result.h_signature is None:
        return out
    c = problem.robot.clearance
    h, length = result.h_signature, result.length or path_length(result.reference_path)
    path, kept = result.reference_path, 0.0
    if c > 0:
        drawn = _in_class(problem, params, h, length, [c], deadline)
        if drawn is not None:
            path, kept = drawn
    g = params.guide_margin
    guide_drawn = (
        _in_class(problem, params, h, length, [kept + g, kept + g / 2.0], deadline)
        if g > 0
        else None
    )
    guide = guide_drawn[0] if guide_drawn is not None else path
    r = problem.robot.radius
    field = clearance_field(problem.map)
    below = []
    if kept < c:
        for i in range(len(path) - 1):
            d = field.segment(path[i], path[i + 1]) - r
            if d < c - 1e-9:
                below.append((i, d))
    return dataclasses.replace(
        out,
        reference_path=path,
        length=path_length(path),
        guide=guide,
        clearance_kept=kept,
        below_margin=tuple(below),
    )
