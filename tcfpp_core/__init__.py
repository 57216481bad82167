"""TCFPP core: the pure algorithm library (geometry, homotopy, simulation, learning).

Nothing in this package imports a web framework, a task queue, Redis or matplotlib at
module level, reads the environment, or prints.
"""

from tcfpp_core.exceptions import (
    InfeasibleGoal,
    InvalidOption,
    InvalidPath,
    InvalidProblem,
    NoPath,
    TcfppError,
)
from tcfpp_core.problem import (
    Cable,
    Polygon,
    Pose,
    Problem,
    Rectangle,
    Robot,
    WorldMap,
    problem_from_dict,
    problem_to_dict,
)

__all__ = [
    "Cable",
    "InfeasibleGoal",
    "InvalidOption",
    "InvalidPath",
    "InvalidProblem",
    "NoPath",
    "Polygon",
    "Pose",
    "Problem",
    "Rectangle",
    "Robot",
    "TcfppError",
    "WorldMap",
    "problem_from_dict",
    "problem_to_dict",
]
__version__ = "0.1.0"
