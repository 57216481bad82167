"""The typed exception tree of the core (in the manner of networkx ``exception.py``).

Every error that is the caller's fault carries ``field``: a dotted path to the offending
input (``"cable.nodes[0]"``, ``"map.obstacles[3].max"``, ``"training.learning_rate"``).
The API maps these to RFC 9457 problem responses in one place; the CLI maps them to one
line on stderr and exit code 2 in one place.
"""

from __future__ import annotations

__all__ = [
    "InfeasibleGoal",
    "InvalidOption",
    "InvalidPath",
    "InvalidProblem",
    "LimitExceeded",
    "NoPath",
    "TcfppError",
    "TooComplex",
]


class TcfppError(Exception):
    """Base class of every error raised by ``tcfpp_core``.

    Args:
        message: human-readable explanation.
        field: dotted path of the offending input field, or ``None`` if none applies.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.field = field

    def __str__(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message

    def __reduce__(self) -> tuple[object, ...]:
        # Whole across processes (the service's worker pools): the default pickling of an
        # exception keeps only ``args``, which would lose ``field`` and ``limit``.
        return (type(self), (self.message, self.field), dict(self.__dict__))


class InvalidProblem(TcfppError, ValueError):
    """The problem (map, robot, start, goal, cable) is malformed or inconsistent."""


class InvalidPath(TcfppError, ValueError):
    """A path given as input is malformed (too few points, leaves the map, non-finite)."""


class InvalidOption(TcfppError, ValueError):
    """An option or parameter is unknown or out of its documented range."""


class NoPath(TcfppError):
    """No collision-free path exists between the requested points."""


class InfeasibleGoal(TcfppError):
    """The goal cannot be reached with this cable placement and length."""


class LimitExceeded(InvalidProblem):
    """The input is well-formed but larger than a documented limit of the server.

    Args:
        message: human-readable explanation (says the limit and the value sent).
        field: the offending input field.
        limit: name of the limit (``"max_total_vertices"``, ...).
    """

    def __init__(self, message: str, field: str | None = None, *, limit: str = "") -> None:
        super().__init__(message, field)
        self.limit = limit


class TooComplex(TcfppError):
    """The problem could not be planned within the search budget (memory or deadline).

    Args:
        message: human-readable explanation.
        field: the input field the cost comes from, if one does (often ``None``).
        limit: name of the budget that was hit (``"max_search_bytes"``, ``"deadline_s"``).
    """

    def __init__(self, message: str, field: str | None = None, *, limit: str = "") -> None:
        super().__init__(message, field)
        self.limit = limit
