"""Simulation parameters (robot, cable, contacts, pure pursuit), one frozen dataclass.

Paper values are the defaults where the paper gives one (§5, §6.1); every other field is a
documented choice (``docs/simulation.md``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from tcfpp_core._params import params_from_overrides
from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.problem import LINK_LENGTH_RANGE, Cable

__all__ = ["DEFAULT_SIM", "SimParams", "sim_params_from_dict"]


_UPPER = {
    "dt": 1.0,
    "link_length": LINK_LENGTH_RANGE[1],
    "attach_offset": 10.0,
    "goal_tolerance": 10.0,
    "lookahead": 100.0,
    "speed": 100.0,
    "max_turn_rate": 100.0,
    "turn_in_place_angle": math.pi,
    "time_limit": 3600.0,
}
_MIN_LINK = LINK_LENGTH_RANGE[0]


@dataclass(frozen=True, slots=True)
class SimParams:
    """Parameters of the tethered-robot simulation.

    Attributes:
        dt: time step Δt [s] of the velocity motion model, Eq. 5 (paper §6.2: 0.1 s).
        link_length: length ℓ [m] of one cable link. The paper's Eq. 6–7 use unit links in
            an arbitrary unit; ℓ restores the scale. 0.2 m matches the 0.2 m state grid
            of §6.1. A problem whose cable gives its own (``cable.link_length``) is
            simulated with that one (:meth:`for_cable`).
        attach_offset: distance [m] behind the robot centre of the cable attachment point
            (node N−1, "the rear side of the robot", Fig. 4). ``None`` means the robot
            radius, i.e. on the rear of the disc.
        cr_excluded_nodes: how many nodes at the robot end Eq. 9 skips (the paper: 1, the
            attachment point N−1). A larger value ignores the first links of the cable,
            which wrap the robot's body when it turns in place.
        goal_tolerance: the robot has reached a goal when its centre is within this
            distance [m] of it (environment termination and tracking).
        lookahead: pure-pursuit lookahead distance L_d [m] (Coulter 1992).
        speed: pure-pursuit translational speed v [m/s] (the paper's straight action, 1 m/s).
        max_turn_rate: largest |ω| [rad/s] the pursuit controller commands (the paper's
            turn actions, 2 rad/s).
        turn_in_place_angle: when the lookahead point is more than this angle [rad] off the
            heading, the controller turns in place (v = 0) instead of driving.
        time_limit: tracking stops after this many simulated seconds [s]; ``None`` means
            ``3 · L_path / speed + 30``.
    """

    dt: float = 0.1
    link_length: float = 0.2
    attach_offset: float | None = None
    cr_excluded_nodes: int = 1
    goal_tolerance: float = 0.25
    lookahead: float = 0.5
    speed: float = 1.0
    max_turn_rate: float = 2.0
    turn_in_place_angle: float = math.pi / 2
    time_limit: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None and f.name in ("attach_offset", "time_limit"):
                continue
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InvalidOption(f"must be a number, got {type(value).__name__}", f.name)
            if f.name == "cr_excluded_nodes":
                if not isinstance(value, int) or not 1 <= value <= 1000:
                    raise InvalidOption("must be an integer in [1, 1000]", f.name)
                continue
            if not math.isfinite(value):
                raise InvalidOption("must be finite", f.name)
            if f.name == "attach_offset":
                if value < 0.0:
                    raise InvalidOption("must be non-negative", f.name)
            elif value <= 0.0:
                raise InvalidOption(f"must be positive, got {value:g}", f.name)
        # Upper bounds keep one simulation bounded in time and memory (no hang on bad input).
        for name, hi in _UPPER.items():
            value = getattr(self, name)
            if value is not None and value > hi:
                raise InvalidOption(f"must be at most {hi:g}", name)
        if self.link_length < _MIN_LINK:
            raise InvalidOption(f"must be at least {_MIN_LINK:g} m", "link_length")

    def attach_distance(self, radius: float) -> float:
        """The attachment offset [m] for a robot of ``radius`` [m]."""
        return radius if self.attach_offset is None else self.attach_offset

    def for_cable(self, cable: Cable) -> SimParams:
        """These parameters for simulating ``cable``: with its own link length when it
        gives one, which wins over :attr:`link_length`."""
        if cable.link_length is None or cable.link_length == self.link_length:
            return self
        return replace(self, link_length=cable.link_length)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a JSON object."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


DEFAULT_SIM = SimParams()
"""The default parameters (a frozen singleton, safe as a default argument)."""


def sim_params_from_dict(data: Mapping[str, Any] | None, prefix: str = "sim") -> SimParams:
    """Build :class:`SimParams` from a JSON object of overrides.

    Raises:
        InvalidOption: an unknown key or a bad value, naming ``prefix.key``.
    """
    return params_from_overrides(SimParams, data, prefix)
