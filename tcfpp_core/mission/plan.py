"""Planning one leg of a mission: Algorithm 2 from the mission's current state.

The leg's problem is the state's pose and cable with the requested goal
(:func:`~tcfpp_core.mission.state.state_problem`). Without a requested class the answer
is Algorithm 2's (:func:`~tcfpp_core.homotopy.reference.compute_reference_path`). With a
requested class ``h`` (an operator's choice of route, or an unwinding advice's return leg)
the path is the shortest robot path of that class and the leg is feasible when the taut
cable of ``h(cable) ◇ h`` is shorter than the cable. A feasible leg also gets its guide,
the class drawn with room to spare, which is what the robot (or a trained policy) follows;
an infeasible one gets the unwinding advice (:mod:`~tcfpp_core.mission.advice`).

The guide is the training guide of :func:`~tcfpp_core.learning.guide.guide_path` (same
grid search, same parameters) with a budget on the search, :data:`GUIDE_MAX_STATES`: a
leg's class may wind round an obstacle several times, and the grid search's lift of such a
word takes minutes (150 s for a nine-letter word winding twice round one square of
``dots-2``), where a synchronous answer is wanted. Past the budget the guide is the
reference path itself, as ``guide_path`` does when the grid has no path of the class.
Every bundled map's guide needs under 30,000 states.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from tcfpp_core._types import HSignature, Polyline
from tcfpp_core.exceptions import NoPath
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.homotopy.hsearch import shortest_path_in_class
from tcfpp_core.homotopy.reference import (
    INFEASIBLE_MESSAGE,
    Candidate,
    HomotopyParams,
    ReferencePathResult,
    compute_reference_path,
)
from tcfpp_core.homotopy.signature import check_signature, concat
from tcfpp_core.learning.guide import DEFAULT_GUIDE, GuideParams, guide_path
from tcfpp_core.mission.advice import Advice, advise
from tcfpp_core.mission.state import CableState, state_problem
from tcfpp_core.problem import Pose, Problem, Robot, WorldMap

__all__ = ["GUIDE_MAX_STATES", "LEG_GUIDE", "LegPlan", "plan_leg"]

GUIDE_MAX_STATES = 50_000
"""Budget of a leg's guide search, in (grid vertex, word) states (a few seconds)."""

LEG_GUIDE = replace(DEFAULT_GUIDE, max_states=GUIDE_MAX_STATES)
"""The guide's settings for a leg: the training guide's, with the leg's budget."""


@dataclass(frozen=True)
class LegPlan:
    """The plan of one leg.

    Attributes (points in the grid frame; :meth:`to_dict` gives them in the map frame):
        goal: the leg's goal.
        reference: Algorithm 2's answer (for a requested class: that class as the one
            candidate).
        guide: the path to drive, the reference class with room to spare [m]; ``None``
            when infeasible.
        requested_h_signature: the class asked for, or ``None`` (Algorithm 2 chose).
        advice: the unwinding advice when infeasible.
    """

    goal: Pose
    reference: ReferencePathResult
    guide: Polyline | None
    requested_h_signature: HSignature | None = None
    advice: Advice | None = None

    @property
    def feasible(self) -> bool:
        """A class of the leg keeps the taut cable shorter than the cable."""
        return self.reference.feasible

    @property
    def remaining_length(self) -> float | None:
        """Cable left once the leg is driven, ``L −`` the required length [m]."""
        req = self.reference.required_cable_length
        return None if req is None else self.reference.cable_length - req

    def to_dict(self) -> dict[str, Any]:
        """The plan as JSON: the reference-path answer's fields, the goal, the guide, the
        remaining length and the advice."""
        ref = self.reference.to_dict()
        ref["cable"]["remaining_length"] = self.remaining_length
        fr = self.reference.frame
        gx, gy = fr.to_map(self.goal.xy)
        return {
            "goal": {"x": gx, "y": gy},
            "feasible": self.feasible,
            "requested_h_signature": (
                None if self.requested_h_signature is None else list(self.requested_h_signature)
            ),
            **{k: v for k, v in ref.items() if k != "feasible"},
            "guide": None if self.guide is None else fr.path_to_map(self.guide),
            "advice": None if self.advice is None else self.advice.to_dict(fr),
        }


def _in_class(
    problem: Problem, state: CableState, h: HSignature, params: HomotopyParams
) -> ReferencePathResult:
    """The leg in class ``h``: its shortest robot path and the cable it leaves."""
    wmap, r = problem.map, problem.robot.radius
    start, goal, base = problem.start.xy, problem.goal.xy, problem.cable.base
    state_h = state.h_signature
    path = shortest_path_in_class(wmap, r, start, goal, h, max_expansions=params.max_expansions)
    length = path_length(path)
    g = concat(state_h, h)
    cable_len = problem.cable.length
    required: float | None
    try:
        required = path_length(
            shortest_path_in_class(
                wmap, 0.0, base, goal, g, bound=cable_len, max_expansions=params.max_expansions
            )
        )
    except NoPath:
        required = None  # longer than the cable (or beyond the budget)
    ok = required is not None and required < cable_len
    cand = Candidate(h, length, g, required, ok, path, None if ok else cable_len)
    return ReferencePathResult(
        feasible=ok,
        method=params.method,
        reference_path=path if ok else None,
        length=length if ok else None,
        h_signature=h if ok else None,
        cable_h_signature=g if ok else None,
        required_cable_length=required if ok else None,
        cable_length=cable_len,
        current_cable_h_signature=state_h,
        current_cable_taut_length=state.taut_length if state.taut_exact else None,
        candidates=(cand,),
        message=None if ok else INFEASIBLE_MESSAGE.format(length=cable_len),
        complete=True,
        search_bound=None,
        frame=wmap.frame,  # answered in the map's frame, as Algorithm 2's choice is
    )


def plan_leg(
    state: CableState,
    goal: Pose,
    wmap: WorldMap,
    robot: Robot,
    *,
    params: HomotopyParams | None = None,
    h_signature: Sequence[int] | None = None,
    guide: GuideParams = LEG_GUIDE,
) -> LegPlan:
    """Plan the leg from ``state`` to ``goal`` (see the module docstring).

    Raises:
        InvalidProblem: the goal is not a free position of the robot (field ``goal``).
        InvalidOption: a malformed requested class (``h_signature[i]``).
        NoPath: the goal is not connected to the robot, or no path of the requested
            class was found (``h_signature``).
    """
    params = params or HomotopyParams()
    problem = state_problem(state, goal, wmap, robot)
    requested = None if h_signature is None else check_signature(h_signature, len(wmap.obstacles))
    if requested is None:
        result = compute_reference_path(problem, params)
    else:
        result = _in_class(problem, state, requested, params)
    if not result.feasible or result.reference_path is None:
        return LegPlan(goal, result, None, requested, advise(state, goal, wmap, robot, params))
    drawn = guide_path(problem, result.h_signature or (), result.reference_path, guide)
    return LegPlan(goal, result, drawn, requested)
