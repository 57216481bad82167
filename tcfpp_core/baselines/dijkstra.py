"""Homotopic Dijkstra baseline (paper §6.3; essentially Kim et al. 2014).

The shortest path of a given h-signature on an 8-connected grid of the inflated map: a
grid vertex is free when the robot disc (grown by ``margin``, 0 by default) clears every
obstacle and wall; diagonal moves need both orthogonal neighbours free (no corner cutting).
The search runs on the H-augmented graph, and the grid path is then shortened by
line-of-sight string pulling that keeps the class and the inflated clearance, which
removes the 8-connectivity staircase, so the result is (to within about one grid cell)
the shortest path of the class that keeps ``radius + margin`` from the obstacles. The
search itself is :func:`tcfpp_core.homotopy.hgrid.grid_path_in_class`; this module holds
the baseline's parameters.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tcfpp_core._types import HSignature, Polyline
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.homotopy.hgrid import grid_path_in_class
from tcfpp_core.problem import Problem

__all__ = ["DijkstraParams", "homotopic_dijkstra"]


@dataclass(frozen=True)
class DijkstraParams:
    """Parameters of the Homotopic Dijkstra baseline (not in the paper; our choices)."""

    resolution: float = 0.1
    """Grid spacing [m]; half the 0.2 m state grid of §6.1."""

    margin: float = 0.0
    """Clearance kept beyond the robot radius [m]. 0: the map is inflated by the robot
    radius only, as in the paper's shortest-path baseline; pure pursuit then grazes the
    obstacles at corners (counted as robot–obstacle steps by the simulator)."""

    shorten: bool = True
    """Apply class-preserving line-of-sight shortening to the grid path."""

    preferred_margin: float = 0.0
    """Soft clearance [m] beyond ``radius + margin``: a grid step whose clearance falls short
    of it by a fraction ``f`` costs ``1 + preferred_weight * f**2`` times its length, so the
    path keeps this margin where there is room and runs down the middle of narrower gaps
    (the cost rises towards either side). 0: the plain shortest path. Shortening then
    keeps ``radius + margin + preferred_margin`` or the grid path's own clearance."""

    preferred_weight: float = 4.0
    """Weight of the soft-clearance cost [1] (``preferred_margin > 0`` only)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and 0.01 <= self.resolution <= 1.0):
            raise InvalidOption("must be in [0.01, 1] m", "dijkstra.resolution")
        if not (math.isfinite(self.margin) and 0.0 <= self.margin <= 1.0):
            raise InvalidOption("must be in [0, 1] m", "dijkstra.margin")
        if not (math.isfinite(self.preferred_margin) and 0.0 <= self.preferred_margin <= 2.0):
            raise InvalidOption("must be in [0, 2] m", "dijkstra.preferred_margin")
        if not (math.isfinite(self.preferred_weight) and 0.0 <= self.preferred_weight <= 1e3):
            raise InvalidOption("must be in [0, 1000]", "dijkstra.preferred_weight")


def homotopic_dijkstra(
    problem: Problem,
    h_signature: HSignature | list[int],
    params: DijkstraParams = DijkstraParams(),
) -> Polyline:
    """The shortest start→goal path with h-signature ``h_signature`` (see module doc).

    Raises:
        InvalidOption: a malformed signature or one naming a missing obstacle.
        NoPath: no free path of that class on the grid.
    """
    return grid_path_in_class(
        problem.map,
        problem.robot.radius,
        problem.start.xy,
        problem.goal.xy,
        h_signature,
        resolution=params.resolution,
        margin=params.margin,
        preferred_margin=params.preferred_margin,
        preferred_weight=params.preferred_weight,
        shorten=params.shorten,
    )
