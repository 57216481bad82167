"""Expensive but well-formed planning requests: the service's robustness tests and its
isolation benchmark send these (``tests/service/test_service_attacks.py``,
``benchmarks/http_load.py --isolation``).

Every generator is deterministic (a seed) and returns decoded JSON in the API's shape.
"""

from __future__ import annotations

import math
import random
from typing import Any

__all__ = ["many_squares", "regular_polygons", "wound_cable"]


def many_squares(
    n: int = 200, width: float = 64.0, height: float = 34.0, side: float = 0.6, seed: int = 0
) -> dict[str, Any]:
    """``n`` small squares on a ``width x height`` map, start and goal in opposite corners.

    The squares lie on a jittered grid away from the corners, so they never overlap and
    start, goal and base stay free.
    """
    rng = random.Random(seed)
    cols = max(1, math.ceil(math.sqrt(n * width / height)))
    rows = math.ceil(n / cols)
    dx, dy = (width - 6.0) / cols, (height - 4.0) / rows
    obstacles = []
    for i in range(n):
        r, c = divmod(i, cols)
        x = 3.0 + c * dx + rng.uniform(0.1, max(0.1, dx - side - 0.1))
        y = 2.0 + r * dy + rng.uniform(0.1, max(0.1, dy - side - 0.1))
        obstacles.append({"type": "rectangle", "min": [x, y], "max": [x + side, y + side]})
    return {
        "map": {"width": width, "height": height, "obstacles": obstacles},
        "robot": {"radius": 0.25},
        "start": {"x": 1.0, "y": 1.0, "theta": 0.0},
        "goal": {"x": width - 1.0, "y": height - 1.0},
        "cable": {"base": [0.5, 0.5], "length": 2.0 * (width + height)},
    }


def regular_polygons(
    n: int = 200, sides: int = 32, width: float = 64.0, height: float = 34.0
) -> dict[str, Any]:
    """``n`` regular ``sides``-gons of radius 0.4 m on a grid (``n * sides`` vertices)."""
    prob = many_squares(n, width, height, side=0.8)
    obstacles = []
    for ob in prob["map"]["obstacles"]:
        cx = (ob["min"][0] + ob["max"][0]) / 2
        cy = (ob["min"][1] + ob["max"][1]) / 2
        obstacles.append(
            {
                "type": "polygon",
                "vertices": [
                    [
                        round(cx + 0.4 * math.cos(2 * math.pi * k / sides), 6),
                        round(cy + 0.4 * math.sin(2 * math.pi * k / sides), 6),
                    ]
                    for k in range(sides)
                ],
            }
        )
    prob["map"]["obstacles"] = obstacles
    return prob


def wound_cable(
    turns: int = 30, points_per_turn: int = 64, squares: int = 200, seed: int = 0
) -> dict[str, Any]:
    """:func:`many_squares` with a deployed cable wound ``turns`` times round one square.

    The square nearest the bottom middle is the spool: the squares within 2.5 m of it are
    left out, the cable runs straight up from a base on the bottom edge, spirals outwards
    round it (``turns * points_per_turn`` points between 0.7 m and 1.6 m from its centre)
    and ends at the robot, on the spiral's last point.
    """
    prob = many_squares(squares, seed=seed)
    obs = prob["map"]["obstacles"]
    w = prob["map"]["width"]

    def centre(o: dict[str, Any]) -> tuple[float, float]:
        return ((o["min"][0] + o["max"][0]) / 2, (o["min"][1] + o["max"][1]) / 2)

    spool = min(obs, key=lambda o: math.dist(centre(o), (w / 2, 4.0)))
    cx, cy = centre(spool)
    prob["map"]["obstacles"] = [
        o for o in obs if o is spool or math.dist(centre(o), (cx, cy)) > 2.5
    ]
    nodes: list[list[float]] = [[round(cx, 6), 0.3]]
    total = turns * points_per_turn
    for i in range(total + 1):
        a = -math.pi / 2 + 2 * math.pi * i / points_per_turn
        r = 0.7 + 0.9 * i / total
        nodes.append([round(cx + r * math.cos(a), 6), round(cy + r * math.sin(a), 6)])
    end = nodes[-1]
    length = sum(math.dist(nodes[i], nodes[i + 1]) for i in range(len(nodes) - 1)) + 30.0
    prob["robot"] = {"radius": 0.2}
    prob["start"] = {"x": end[0], "y": end[1], "theta": 0.0}
    prob["cable"] = {"base": nodes[0], "length": length, "nodes": nodes}
    return prob
