"""Evaluation metrics of a tracked path (paper §6.2, Table 2).

Contacts are counted per 0.1 s step of the pure-pursuit tracking (a step "has" a
cable–obstacle contact when Eq. 8 holds for some cable segment after the step) and
normalised by the simulated time in minutes: ``N = steps with contact / (T / 60 s)``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["Metrics", "per_minute"]


def per_minute(count: int, time_s: float) -> float:
    """``count`` events normalised to a rate per simulated minute (0 for zero time)."""
    return 0.0 if time_s <= 0.0 else count * 60.0 / time_s


@dataclass(frozen=True, slots=True)
class Metrics:
    """The §6.2 metrics of one tracking simulation.

    Attributes:
        path_length: L_path [m], the sum of the distances between adjacent waypoints of the
            evaluated path (§6.2).
        n_co_per_min: N_co, steps with a cable–obstacle contact (Eq. 8) per simulated minute.
        n_cr_per_min: N_cr, steps with a cable–robot contact (Eq. 9) per simulated minute.
        reached_goal: the robot ended within the goal tolerance of the problem's goal.
        time_s: simulated time [s] (steps × Δt).
        cable_length_used: the largest deployed cable length during the run [m].
        tether_limit_events: steps clipped because the cable was taut at full length.
        steps: simulation steps.
        n_co_steps: steps with a cable–obstacle contact.
        n_cr_steps: steps with a cable–robot contact.
        robot_obstacle_steps: steps in which the robot disc overlapped an obstacle (the
            kinematic model has no contact response: tracking goes on).
        out_of_map_steps: steps in which the robot disc crossed the map edge.
        tracked_length: distance driven by the robot centre [m].
        reached_path_end: the robot ended within the goal tolerance of the path's last point.
        termination: why tracking stopped: ``"goal"`` (the path's end, which is the
            problem's goal, reached), ``"path_end"`` (the path's end reached, but it is not
            the goal), ``"time_limit"`` or ``"tether_limit"`` (stalled against the full
            cable length).
        final_pose: ``(x [m], y [m], θ [rad])`` at the end.
        turn_in_place_steps: steps of the final turn in place to ``goal.theta`` (0 when the
            goal has no heading); they are counted in ``steps`` and ``time_s`` too.
        goal_heading_error: ``|θ_final − goal.theta|`` wrapped to ``[0, π]`` [rad], or
            ``None`` when the goal has no heading.
    """

    path_length: float
    n_co_per_min: float
    n_cr_per_min: float
    reached_goal: bool
    time_s: float
    cable_length_used: float
    tether_limit_events: int
    steps: int
    n_co_steps: int
    n_cr_steps: int
    robot_obstacle_steps: int
    out_of_map_steps: int
    tracked_length: float
    reached_path_end: bool
    termination: str
    final_pose: tuple[float, float, float]
    turn_in_place_steps: int = 0
    goal_heading_error: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """The metrics as a JSON object (``final_pose`` as a list)."""
        out = asdict(self)
        out["final_pose"] = list(self.final_pose)
        return out
