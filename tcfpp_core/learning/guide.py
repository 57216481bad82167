"""The path that guides training: the reference path's class, drawn with room to spare.

Algorithm 2 returns the *shortest* path of the chosen class, which touches the grown
obstacles (clearance exactly ``r``) at every corner and in every gap. An agent rewarded for
reaching its waypoints (Eq. 3) within the robot radius cuts those corners into the
obstacles, and at the paper's 0.2 m / 10° state grid it cannot hold a line that leaves it
no room. The guide is therefore the grid path of the *same class* with a soft clearance
cost (:func:`tcfpp_core.homotopy.hgrid.grid_path_in_class`, the search of the Homotopic
Dijkstra baseline, with ``preferred_margin``): it keeps ``margin`` [m] beyond the robot
radius where there is room and runs down the middle of narrower gaps.

The class, hence the cable the path leaves and its feasibility, stays the one Algorithm 2
chose; only the drawing changes. On the 20 experiment problems, a plain heading controller
on the paper's three actions reaches the goal along the guide on 20 and along the shortest
path on 4 (``benchmarks/guide_tracking.py``, ``docs/learning.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from tcfpp_core._types import HSignature, Polyline
from tcfpp_core.exceptions import InvalidOption, NoPath
from tcfpp_core.homotopy.hgrid import DEFAULT_MAX_STATES, grid_path_in_class
from tcfpp_core.problem import Problem

__all__ = ["GuideParams", "guide_path"]


@dataclass(frozen=True)
class GuideParams:
    """How the guide is drawn (not in the paper; our choice, see the module doc).

    Attributes:
        margin: preferred clearance beyond the robot radius [m].
        weight: cost weight of falling short of it (``preferred_weight`` of the search).
        resolution: grid spacing of the search [m].
        max_states: budget of the search in (grid vertex, word) states. Past it the guide
            falls back to the reference path.
    """

    margin: float = 0.5
    weight: float = 4.0
    resolution: float = 0.1
    max_states: int = DEFAULT_MAX_STATES

    def __post_init__(self) -> None:
        for name, lo, hi in (("margin", 0.0, 2.0), ("weight", 0.0, 1e3), ("resolution", 0.01, 1.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not lo <= v <= hi:
                raise InvalidOption(f"must be a number in [{lo:g}, {hi:g}]", f"guide.{name}")
        if isinstance(self.max_states, bool) or not isinstance(self.max_states, int):
            raise InvalidOption("must be a positive integer", "guide.max_states")
        if self.max_states < 1:
            raise InvalidOption("must be a positive integer", "guide.max_states")


DEFAULT_GUIDE = GuideParams()


def guide_path(
    problem: Problem,
    h_signature: HSignature,
    reference_path: Polyline,
    params: GuideParams = DEFAULT_GUIDE,
) -> Polyline:
    """The guide of class ``h_signature`` (see the module doc).

    Falls back to ``reference_path`` (the shortest path of the class) when the grid search
    finds no path of the class, e.g. through a gap narrower than one grid cell allows, when
    it runs past ``params.max_states``, or when ``params.margin`` is 0.
    """
    if params.margin == 0:
        return tuple(reference_path)
    try:
        return grid_path_in_class(
            problem.map,
            problem.robot.radius,
            problem.start.xy,
            problem.goal.xy,
            h_signature,
            resolution=params.resolution,
            preferred_margin=params.margin,
            preferred_weight=params.weight,
            max_states=params.max_states,
        )
    except NoPath:
        return tuple(reference_path)
