"""Missions: a robot's sequence of goals, the cable state carried from leg to leg.

* :mod:`~tcfpp_core.mission.state`: :class:`CableState` and :func:`advance`, the update of
  the cable from a driven track (class ``h(cable) ◇ h(track)``, shape from the simulator
  or a measurement, taut and remaining length); also used by the Scenario 2 generator;
* :mod:`~tcfpp_core.mission.settle`: a simulated cable moved out of the obstacles;
* :mod:`~tcfpp_core.mission.plan`: one leg, Algorithm 2 from the current state, with its
  guide;
* :mod:`~tcfpp_core.mission.advice`: why a goal is out of reach and the nearest fix;
* :mod:`~tcfpp_core.mission.mission`: the mission value and its operations, shared by the
  service and the command line.
"""

from tcfpp_core.mission.advice import Advice, advise
from tcfpp_core.mission.mission import (
    Leg,
    Mission,
    Report,
    drive_planned,
    mission_from_dict,
    new_mission,
    report_progress,
    request_leg,
)
from tcfpp_core.mission.plan import LegPlan, plan_leg
from tcfpp_core.mission.state import CableState, advance, initial_state, state_problem

__all__ = [
    "Advice",
    "CableState",
    "Leg",
    "LegPlan",
    "Mission",
    "Report",
    "advance",
    "advise",
    "drive_planned",
    "initial_state",
    "mission_from_dict",
    "new_mission",
    "plan_leg",
    "report_progress",
    "request_leg",
    "state_problem",
]
