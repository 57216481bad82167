"""The planning limits: what one request may cost, checked at the edge before any work.

A well-formed problem can still be too expensive: the visibility graph grows with the
square of the obstacle vertices, a cable wound many times round one obstacle makes every
search carry long h-signature words, and the guide's grid grows with the map's area over
the resolution squared. :class:`PlanningLimits` names each limit; :func:`check_problem`
counts them on the decoded JSON (cheap, before any geometry is built) and raises
:class:`~tcfpp_core.exceptions.LimitExceeded` naming the field and the limit, which the
API answers with 422 ``limit-exceeded``. What is left is bounded inside the search
(``max_search_bytes``, ``deadline_s``: :class:`~tcfpp_core.exceptions.TooComplex`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeGuard

from tcfpp_core.exceptions import LimitExceeded
from tcfpp_core.sim.params import DEFAULT_SIM

__all__ = ["PlanningLimits", "check_candidates", "check_problem", "is_light", "problem_size"]


@dataclass(frozen=True)
class PlanningLimits:
    """Limits of one planning request (defaults: the service's; ``TCFPP_*`` override).

    Attributes:
        max_total_vertices: polygon vertices summed over every obstacle (a rectangle has
            4). The bundled maps have at most 64; 4,096 is 200 rectangles and a few
            hundred polygons besides.
        max_cable_nodes: points of a deployed cable (Scenario 2). The bundled ones have at
            most 98.
        grid_resolution: the finest grid the service builds on a map (the learning
            guide's and the grid baselines' 0.1 m) [m].
        max_grid_cells: ``(width / grid_resolution) * (height / grid_resolution)`` at
            most this: 4,000,000 cells is 40,000 m² (200 m x 200 m) at 0.1 m.
        max_candidates: start→goal classes one request may ask to examine (Yen's ``k``,
            a planner's ``max_candidates``).
        max_search_bytes: memory budget of each enumeration of the search [B].
        deadline_s: wall-clock budget of one reference path, checked inside the search [s].
        light_max_vertices: problems with at most this many vertices, at most
            ``light_max_cable_nodes`` cable points and the default method run in the light
            lane; others in the heavy one.
        light_max_cable_nodes: see ``light_max_vertices``.
        max_cable_links: links of the simulated cable, ``cable.length`` over its link
            length (``cable.link_length``, else the simulator's 0.2 m): what one step of
            every simulation of the problem (tracking, training, a mission's legs) may
            have to move. 20,000 is a 4 km cable at 0.2 m, 200 m at 1 cm.
    """

    max_total_vertices: int = 4096
    max_cable_nodes: int = 1000
    grid_resolution: float = 0.1
    max_grid_cells: int = 4_000_000
    max_candidates: int = 500
    max_search_bytes: int = 512 * 1024 * 1024
    deadline_s: float = 10.0
    light_max_vertices: int = 256
    light_max_cable_nodes: int = 200
    max_cable_links: int = 20_000


def _number(value: object) -> TypeGuard[int | float]:
    # the meaning of a field (a finite number, in range) is the core's to check
    return isinstance(value, int | float) and not isinstance(value, bool)


def _len(value: object) -> int:
    return len(value) if isinstance(value, list) else 0


def problem_size(data: dict[str, Any]) -> tuple[int, int]:
    """``(total obstacle vertices, deployed cable nodes)`` of a decoded problem."""
    wmap = data.get("map")
    obstacles = wmap.get("obstacles") if isinstance(wmap, dict) else None
    vertices = 0
    for ob in obstacles if isinstance(obstacles, list) else ():
        if isinstance(ob, dict):
            vertices += 4 if ob.get("type") == "rectangle" else _len(ob.get("vertices"))
    cable = data.get("cable")
    nodes = _len(cable.get("nodes")) if isinstance(cable, dict) else 0
    return vertices, nodes


def check_problem(data: dict[str, Any], limits: PlanningLimits, *, where: str = "") -> None:
    """Raise :class:`LimitExceeded` if the decoded problem ``data`` is over a limit.

    Only sizes are checked here; the meaning of every field is the core's
    (``problem_from_dict``). ``where`` prefixes the field (``"problem"``).
    """
    pre = f"{where}." if where else ""
    vertices, nodes = problem_size(data)
    if vertices > limits.max_total_vertices:
        raise LimitExceeded(
            f"the obstacles have {vertices} vertices in total; at most "
            f"{limits.max_total_vertices} are accepted (limit max_total_vertices)",
            f"{pre}map.obstacles",
            limit="max_total_vertices",
        )
    if nodes > limits.max_cable_nodes:
        raise LimitExceeded(
            f"the deployed cable has {nodes} nodes; at most {limits.max_cable_nodes} are "
            "accepted (limit max_cable_nodes)",
            f"{pre}cable.nodes",
            limit="max_cable_nodes",
        )
    cable = data.get("cable")
    if isinstance(cable, dict):
        length, own = cable.get("length"), cable.get("link_length")
        link = DEFAULT_SIM.link_length if own is None else own
        if _number(length) and _number(link) and link > 0 and length > 0:
            links = length / link
            if not links <= limits.max_cable_links:
                raise LimitExceeded(
                    f"a {length:g} m cable of {link:g} m links has {links:.3g} links; at "
                    f"most {limits.max_cable_links} are accepted (limit max_cable_links)",
                    f"{pre}cable.link_length" if own is not None else f"{pre}cable.length",
                    limit="max_cable_links",
                )
    wmap = data.get("map")
    if isinstance(wmap, dict):
        w, h = wmap.get("width"), wmap.get("height")
        if isinstance(w, int | float) and isinstance(h, int | float):
            res = limits.grid_resolution
            # floats: a width near 1e308 is an infinite number of cells, not an error
            cells = (abs(w) / res) * (abs(h) / res)
            if not cells <= limits.max_grid_cells:
                raise LimitExceeded(
                    f"a {w:g} m x {h:g} m map is {cells:.3g} cells at {res:g} m; at most "
                    f"{limits.max_grid_cells} are accepted (limit max_grid_cells)",
                    f"{pre}map.width",
                    limit="max_grid_cells",
                )


def check_candidates(k: int, limits: PlanningLimits, field: str = "k") -> None:
    """Raise :class:`LimitExceeded` if ``k`` candidates are more than allowed."""
    if k > limits.max_candidates:
        raise LimitExceeded(
            f"at most {limits.max_candidates} candidates may be requested, got {k} "
            "(limit max_candidates)",
            field,
            limit="max_candidates",
        )


def is_light(data: dict[str, Any], limits: PlanningLimits, *, method: str = "default") -> bool:
    """Whether a (limit-checked) problem runs in the light lane."""
    if method != "default":
        return False
    vertices, nodes = problem_size(data)
    return vertices <= limits.light_max_vertices and nodes <= limits.light_max_cable_nodes
