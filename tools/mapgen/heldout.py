"""Generator of the held-out problems (``tcfpp_core/maps/data/heldout/*.json``).

The twenty problems of Table 2 were adjusted several times after results had been seen
(scale, goal rules, start headings), so they measure a method tuned on them. The held-out
set is drawn once by the same rules with new seeds and nothing is tuned on it:

* ``dots-6..10`` (Scenario 1): jittered lattices and scattered squares of the Dots family
  (:func:`tools.mapgen.scenario1._scatter`, the same size and gap rules), start and goal on
  opposite sides, the base on the wall near the start;
* ``two-bars-6..10`` (Scenario 1): one wall of 0.6 m bars across the map, vertical or
  horizontal, with one passage 1.95–2.4 m wide, start and goal in the two rooms;
* ``complex-6..10`` (Scenario 1, the sources of the next group): 5–7 rectangles, regular
  triangles, pentagons and hexagons, and L and U polygons in one of four orientations;
* ``dots-6..10-s2``, ``complex-6..10-s2`` (Scenario 2): the Scenario 2 generator
  (:func:`tools.mapgen.scenario2.build_scenario2`) on those maps, unchanged;
* ``complex-11..15-s2`` (the harder Scenario 2 group, from ``complex-11..15``): as close to
  the paper's Scenario 2 as we can make it: the leg's reference path is 11–19 m long and
  tracking its guide drags the deployed cable against obstacles somewhere on the way, but
  not at the first steps (the cable does not start pressed against an obstacle). There the
  guide alone has contacts, so the learning has something to win. The group is tracked
  with the paper's unit links (:data:`HARD_LINK`): with our 0.2 m links a dragged cable
  follows the robot's own path too closely to touch an obstacle the guide keeps clear of
  (``--survey I --link 0.2`` shows it), so no leg passes the rule.

Every map passes :func:`tools.mapgen.scenario1.check_map` (the gap rules, reachability
and a cable at least 1.15 times the base→start→goal route); the cable is 1.3 times it,
rounded up to 0.5 m. A draw that fails a rule is drawn again from the same generator,
so the output is deterministic. Seeds: 20270 + index.

Run ``python -m tools.mapgen.heldout`` from the repository root (a few minutes;
``--check`` compares instead of writing). This module writes files but prints nothing
unless run as a script. It is a tool, not part of the installed package.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import shapely

from tcfpp_core._types import Point, Polyline
from tcfpp_core.exceptions import TcfppError
from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.problem import Problem, problem_from_dict
from tcfpp_core.sim.evaluate import Evaluation
from tcfpp_core.sim.params import DEFAULT_SIM
from tools.mapgen._writer import BUNDLED_DATA, write_or_check
from tools.mapgen.hard import HARD_LEG_RANGE, HARD_LINK
from tools.mapgen.scenario1 import (
    _LAYOUT,
    _MIN_GAP,
    _MIN_WALL_GAP,
    _SCALE,
    Obs,
    _cell,
    _grid_distances,
    _poly,
    _problem,
    _rect,
    _regular,
    _scatter,
    check_map,
)
from tools.mapgen.scenario2 import build_scenario2

__all__ = ["HARD_LEG_RANGE", "HARD_LINK", "SEED_BASE", "build_all", "hard_leg_ok", "main"]

SEED_BASE = 20270
"""Map ``<family>-<i>`` is drawn from ``numpy.random.default_rng(SEED_BASE + i)`` (the
family's own stream: each family draws from a generator of its own)."""

_QUIET_STEPS = 5
"""The harder group's cable touches no obstacle in its first steps of tracking [steps]."""

_CABLE_FACTOR = 1.3
_DATA = BUNDLED_DATA / "heldout"
_TRIES = 400
_HARD_CANDIDATES = 150
"""Goals tried per source map of the harder group before the next map is drawn."""

_HARD_OVER_CABLE = 4.0
"""Most route length over the laid cable in the harder group [m] (0.5 m in the others):
a route that runs beside the deployed cable for a while is where the paper's Scenario 2
contacts come from."""


def _sides(rng: np.random.Generator) -> tuple[Point, Point, Point]:
    """Start, goal and base [layout units]: start and goal on opposite sides of the map
    (left/right or bottom/top, either way), the base on the wall next to the start."""
    a, b = float(rng.uniform(1.0, 9.0)), float(rng.uniform(1.0, 9.0))
    start, goal = (1.0, a), (9.0, b)
    base = (0.5, float(np.clip(a + rng.uniform(-1.5, 1.5), 0.5, 9.5)))
    if rng.random() < 0.5:  # right to left
        start, goal = (9.0, a), (1.0, b)
        base = (9.5, base[1])
    if rng.random() < 0.5:  # transpose: bottom to top
        start, goal, base = start[::-1], goal[::-1], base[::-1]
    return start, goal, base


def _with_cable(data: dict[str, Any]) -> dict[str, Any]:
    """Set the cable to :data:`_CABLE_FACTOR` times the base→start→goal route (rounded up
    to 0.5 m); raises ``ValueError`` if the goal is unreachable."""
    staged = {**data, "cable": {**data["cable"], "length": 200.0}}
    problem = problem_from_dict(staged)
    dist, n = _grid_distances(problem, problem.start.xy)
    route = float(dist[_cell(problem.goal.xy, n)])
    if not math.isfinite(route):
        raise ValueError("unreachable goal")
    needed = math.dist(problem.cable.base, problem.start.xy) + route
    length = math.ceil(2 * _CABLE_FACTOR * needed) / 2
    return {**data, "cable": {**data["cable"], "length": length}}


def _accepted(draw: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    for _ in range(_TRIES):
        try:
            data = _with_cable(draw())
            check_map(data)
            return data
        except (ValueError, TcfppError):
            continue
    raise RuntimeError("no admissible draw")  # pragma: no cover - the rules leave room


def _dots(i: int) -> dict[str, Any]:
    rng = np.random.default_rng(SEED_BASE + i)

    def draw() -> dict[str, Any]:
        start, goal, base = _sides(rng)
        keep = (start, goal, base)
        if i % 2 == 0:
            nx, ny = int(rng.integers(3, 5)), int(rng.integers(3, 5))
            xs = np.linspace(2.0, 8.0, nx)
            ys = np.linspace(2.0, 8.0, ny)
            centres = [(float(x), float(y)) for y in ys for x in xs]
            obs = _scatter(rng, centres, 0.3, (0.5, 0.9), keep)
            kind = f"jittered {nx}x{ny} lattice (jitter +-0.45 m) of 0.75-1.35 m squares"
        else:
            cand = [(float(x), float(y)) for x, y in rng.uniform(1.3, 8.7, size=(600, 2))]
            obs = _scatter(rng, cand, 0.0, (0.5, 0.6), keep)[: int(rng.integers(14, 21))]
            kind = "scattered 0.75-0.9 m squares (dart throwing)"
        desc = f"Dots (held out): {kind} (seed {SEED_BASE + i})."
        return _problem(f"dots-{i}", desc, obs, start, goal, base, 1.0)

    return _accepted(draw)


def _two_bars(i: int) -> dict[str, Any]:
    rng = np.random.default_rng(SEED_BASE + 100 + i)
    t = 0.4  # bar thickness [layout units] (0.6 m)

    def draw() -> dict[str, Any]:
        c = float(rng.uniform(3.5, 6.5))  # the wall's position
        w = float(rng.uniform(1.3, 1.6))  # passage width (1.95-2.4 m)
        p = float(rng.uniform(1.0 + w / 2, 9.0 - w / 2))  # passage centre
        lo, hi = p - w / 2, p + w / 2
        a, b = float(rng.uniform(1.0, 9.0)), float(rng.uniform(1.0, 9.0))
        s_x = float(rng.uniform(1.0, c - t / 2 - 1.0))
        g_x = float(rng.uniform(c + t / 2 + 1.0, 9.0))
        start, goal = (s_x, a), (g_x, b)
        base = (0.5, float(np.clip(a + rng.uniform(-1.0, 1.0), 0.5, 9.5)))
        bars = [(c - t / 2, 0.0, c + t / 2, lo), (c - t / 2, hi, c + t / 2, _LAYOUT)]
        if rng.random() < 0.5:  # the other way round
            start, goal = (_LAYOUT - start[0], a), (_LAYOUT - goal[0], b)
            base = (9.5, base[1])
        horizontal = rng.random() < 0.5
        if horizontal:
            start, goal, base = start[::-1], goal[::-1], base[::-1]
            bars = [(y0, x0, y1, x1) for x0, y0, x1, y1 in bars]
        obs = [_rect(*bar) for bar in bars]
        way = "horizontal" if horizontal else "vertical"
        desc = (
            f"Two bars (held out): {way} wall with one {w * _SCALE:.2f} m passage "
            f"(seed {SEED_BASE + 100 + i})."
        )
        return _problem(f"two-bars-{i}", desc, obs, start, goal, base, 1.0)

    return _accepted(draw)


def _oriented(vertices: Sequence[Point], k: int, cx: float, cy: float) -> Obs:
    """``vertices`` (about the origin) turned by ``k`` quarter turns and moved to (cx, cy)."""
    out = []
    for x, y in vertices:
        for _ in range(k % 4):
            x, y = -y, x
        out.append((cx + x, cy + y))
    return _poly(out)


def _shape(rng: np.random.Generator) -> Obs:
    kind = int(rng.integers(5))
    cx, cy = (float(v) for v in rng.uniform(1.0, 9.0, size=2))
    if kind == 0:
        w, h = (float(v) for v in rng.uniform(0.5, 2.5, size=2))
        return _rect(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
    if kind == 1:
        n = int(rng.choice([3, 5, 6]))
        return _regular(cx, cy, float(rng.uniform(0.6, 1.1)), n, float(rng.uniform(0, 360)))
    a, th = float(rng.uniform(1.2, 2.2)), float(rng.uniform(0.5, 0.7))
    k = int(rng.integers(4))
    if kind in (2, 3):  # an L
        return _oriented([(0, 0), (a, 0), (a, th), (th, th), (th, a), (0, a)], k, cx, cy)
    d = float(rng.uniform(1.2, 2.0))  # a U, open on one side
    u = [(0, 0), (a, 0), (a, d), (a - th, d), (a - th, th), (th, th), (th, d), (0, d)]
    return _oriented(u, k, cx, cy)


def _fits(sh: shapely.Polygon, others: Sequence[shapely.Polygon], keep: Sequence[Point]) -> bool:
    x0, y0, x1, y1 = sh.bounds
    if min(x0, y0) < 0 or max(x1, y1) > _LAYOUT:
        return False
    if any(1e-9 < g * _SCALE < _MIN_WALL_GAP for g in (x0, y0, _LAYOUT - x1, _LAYOUT - y1)):
        return False
    if any(sh.distance(o) * _SCALE < _MIN_GAP for o in others):
        return False
    return all(sh.distance(shapely.Point(p)) >= 1.0 for p in keep)


def _complex(i: int, rng: np.random.Generator | None = None) -> dict[str, Any]:
    rng = rng if rng is not None else np.random.default_rng(SEED_BASE + 200 + i)

    def draw() -> dict[str, Any]:
        start, goal, base = _sides(rng)
        want = int(rng.integers(5, 8))
        obs: list[Obs] = []
        shapes: list[shapely.Polygon] = []
        for _ in range(300):
            if len(obs) == want:
                break
            ob = _shape(rng)
            sh = (
                shapely.box(*ob["min"], *ob["max"])
                if ob["type"] == "rectangle"
                else shapely.Polygon(ob["vertices"])
            )
            if sh.is_valid and _fits(sh, shapes, (start, goal, base)):
                obs.append(ob)
                shapes.append(sh)
        desc = (
            f"Complex (held out): {len(obs)} rectangles, regular polygons and L/U polygons "
            f"(seed {SEED_BASE + 200 + i})."
        )
        return _problem(f"complex-{i}", desc, obs, start, goal, base, 1.0)

    return _accepted(draw)


def hard_leg_ok(leg: Problem, route: Polyline, ev: Evaluation) -> bool:
    """The harder group's rule: a reference path of :data:`HARD_LEG_RANGE` and a guide
    tracking with cable–obstacle contacts, none in the first :data:`_QUIET_STEPS` steps."""
    lo, hi = HARD_LEG_RANGE
    if not lo <= path_length(route) <= hi or ev.metrics.n_co_steps == 0:
        return False
    assert ev.trace is not None
    steps = ev.trace["steps"][: _QUIET_STEPS + 1]
    return not any(s["cable_obstacle"] for s in steps)


def _hard_leg(
    i: int,
    s1: dict[str, Any],
    accept: Callable[[Problem, Polyline, Evaluation], bool],
    limit: int = _HARD_CANDIDATES,
    note: str = "",
    first_leg: str = "guide",
    cable_slack: float | None = None,
    link: float = HARD_LINK,
) -> dict[str, Any]:
    """The Scenario 2 generator with the harder group's settings on map ``s1``, its legs
    tracked with links of ``link`` [m] (``first_leg``, ``cable_slack``: see
    :func:`tools.mapgen.scenario2.build_scenario2`)."""
    return build_scenario2(
        s1["name"],
        source=problem_from_dict(s1),
        accept=accept,
        limit=limit,
        max_over_cable=_HARD_OVER_CABLE,
        shuffle_seed=SEED_BASE + 300 + i,
        note=note,
        first_leg=first_leg,
        cable_slack=cable_slack,
        sim=replace(DEFAULT_SIM, link_length=link),
    )


def _hard(i: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """``complex-<i>`` (Scenario 1) and its harder leg ``complex-<i>-s2``; the map is drawn
    again (same stream) until a leg passes :func:`hard_leg_ok`."""
    rng = np.random.default_rng(SEED_BASE + 200 + i)
    note = (
        " Harder group: a leg of 11-19 m whose deployed cable, tracked with unit links "
        "(1 m), touches obstacles on the way, not at the start."
    )
    for _ in range(50):
        s1 = _complex(i, rng)
        try:
            s2 = _hard_leg(i, s1, hard_leg_ok, note=note)
        except TcfppError:
            continue
        # the file carries the links the group is defined with, so that every simulation
        # of it (the service's training and tracking included) uses them
        s2["cable"]["link_length"] = HARD_LINK
        return s1, s2
    raise RuntimeError(f"no harder leg for complex-{i}")  # pragma: no cover


def survey_hard(
    i: int,
    draws: int = 1,
    limit: int = _HARD_CANDIDATES,
    first_leg: str = "guide",
    cable_slack: float | None = None,
    link: float = HARD_LINK,
) -> list[dict[str, Any]]:
    """What stops the harder group: for ``draws`` maps of ``complex-<i>``'s stream, every
    candidate leg that :func:`tools.mapgen.scenario2.build_scenario2` tracks (all its
    other checks passed), with its reference length, the guide tracking's cable–obstacle
    contact steps, the first step with one (``None``: none) and the cable's least
    distance to an obstacle over the tracking [m]. ``first_leg`` and ``cable_slack`` try
    other ways of laying the cable (see :func:`tools.mapgen.scenario2.build_scenario2`);
    ``link`` is the link length [m] of the legs' tracking."""
    rng = np.random.default_rng(SEED_BASE + 200 + i)
    rows: list[dict[str, Any]] = []
    for d in range(draws):
        s1 = _complex(i, rng)
        shapes = shapely.union_all(list(problem_from_dict(s1).map.shapes))

        def record(
            leg: Problem,
            route: Polyline,
            ev: Evaluation,
            d: int = d,
            shapes: shapely.Geometry = shapes,
        ) -> bool:
            assert ev.trace is not None
            steps = ev.trace["steps"]
            first = next((k for k, s in enumerate(steps) if s["cable_obstacle"]), None)
            clearance = [
                shapes.distance(shapely.LineString(s["cable"])) if len(s["cable"]) > 1 else math.inf
                for s in steps
            ]
            rows.append(
                {
                    "draw": d,
                    "start_clearance_m": clearance[0],
                    "least_clearance_m": min(clearance),
                    "length_m": path_length(route),
                    "n_co_steps": ev.metrics.n_co_steps,
                    "first_contact_step": first,
                    "accepted": hard_leg_ok(leg, route, ev),
                }
            )
            return False  # go on: every candidate is surveyed

        # no candidate is accepted (the survey accepts none), so this always raises
        with contextlib.suppress(TcfppError):
            _hard_leg(i, s1, record, limit, first_leg=first_leg, cable_slack=cable_slack, link=link)
    return rows


HELDOUT_INDICES = range(6, 11)
"""Indices of the held-out set's maps (``dots-6`` ... ``complex-10-s2``)."""

FRESH_INDICES = range(16, 21)
"""Indices of the fresh set's maps (``dots-16`` ... ``complex-20-s2``): a second held-out
set drawn the same way, run for the first time by a pre-registered change of the fast
preset (``docs/results.md``)."""

FRESH2_INDICES = range(21, 26)
"""Indices of the second fresh set's maps (``dots-21`` ... ``complex-25-s2``): a third
held-out set drawn the same way after the departure shortcut of the fast preset was fixed,
and run for the first time to judge it (``docs/results.md``)."""


def _scenario1(indices: range = HELDOUT_INDICES) -> list[dict[str, Any]]:
    return (
        [_dots(i) for i in indices]
        + [_two_bars(i) for i in indices]
        + [_complex(i) for i in indices]
    )


def _scenario2(s1: list[dict[str, Any]]) -> list[dict[str, Any]]:
    sources = [d for d in s1 if d["name"].startswith(("dots-", "complex-"))]
    return [build_scenario2(d["name"], source=problem_from_dict(d)) for d in sources]


def _hard_all() -> list[dict[str, Any]]:
    return [p for i in range(11, 16) for p in _hard(i)]


def build_all() -> list[dict[str, Any]]:
    """Every held-out problem: the Scenario 1 maps, their Scenario 2 legs, then the harder
    group's maps and legs."""
    s1 = _scenario1()
    return s1 + _scenario2(s1) + _hard_all()


def _finite_number(low: float, strict: bool) -> Callable[[str], float]:
    """An argparse type: a finite number ``> low`` (``strict``) or ``>= low``
    (``--link`` > 0; ``--cable-slack`` >= 1, a cable shorter than taut never fits)."""
    sign = ">" if strict else ">="

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v) or (v <= low if strict else v < low):
            raise argparse.ArgumentTypeError(
                f"must be a finite number {sign} {low:g}, got {text!r}"
            )
        return v

    return parse


def main(argv: Sequence[str] | None = None) -> int:
    """Write (or with ``--check`` compare) ``maps/data/heldout/<name>.json``, each part as
    soon as it is built."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--check", action="store_true", help="compare, do not write")
    ap.add_argument(
        "--parts",
        nargs="+",
        choices=["s1", "s2", "hard", "fresh", "fresh2"],
        default=["s1", "s2", "hard"],
        help="fresh, fresh2: the second and third held-out sets' maps and legs (both scenarios)",
    )
    ap.add_argument(
        "--survey",
        type=int,
        metavar="I",
        help="print, for the harder group's map complex-I, how its candidate legs fare "
        "against the rule, and write nothing",
    )
    ap.add_argument("--draws", type=int, default=1, help="maps surveyed with --survey")
    ap.add_argument("--limit", type=int, default=_HARD_CANDIDATES, help="goals per map")
    ap.add_argument(
        "--first-leg",
        choices=["guide", "reference"],
        default="guide",
        help="with --survey: the path along which the Scenario 1 run lays the cable",
    )
    ap.add_argument(
        "--cable-slack",
        type=_finite_number(1.0, strict=False),
        help="with --survey: give each leg a cable this many times the taut length its "
        "reference class needs at the goal",
    )
    ap.add_argument(
        "--link",
        type=_finite_number(0.0, strict=True),
        default=HARD_LINK,
        help=f"with --survey: the cable link length [m] of the legs' tracking "
        f"(default {HARD_LINK:g}, the harder group's; the simulator's own is 0.2)",
    )
    args = ap.parse_args(argv)
    if args.survey is not None:
        rows = survey_hard(
            args.survey, args.draws, args.limit, args.first_leg, args.cable_slack, args.link
        )
        lo, hi = HARD_LEG_RANGE
        ranged = [r for r in rows if lo <= r["length_m"] <= hi]
        touching = [r for r in ranged if r["n_co_steps"] > 0]
        clear = [r["least_clearance_m"] for r in rows if r["start_clearance_m"] > 0.02]
        least = min(clear, default=math.nan)
        print(
            f"complex-{args.survey}, {args.draws} map(s), up to {args.limit} goals each, "
            f"links of {args.link:g} m: "
            f"{len(rows)} legs tracked, {len(ranged)} of {lo:g}-{hi:g} m, "
            f"{sum(r['n_co_steps'] > 0 for r in rows)} with cable-obstacle contact along "
            f"the guide ({len(touching)} of them in range), "
            f"{sum(r['accepted'] for r in rows)} passing the whole rule; the cable's least "
            f"clearance from an obstacle along legs whose cable starts clear (> 0.02 m): "
            f"{least:.3f} m"
        )
        return 0
    stale: list[str] = []
    s1 = _scenario1() if {"s1", "s2"} & set(args.parts) else []
    if "s1" in args.parts:
        stale += write_or_check(s1, _DATA, check=args.check)
    if "s2" in args.parts:
        stale += write_or_check(_scenario2(s1), _DATA, check=args.check)
    if "hard" in args.parts:
        stale += write_or_check(_hard_all(), _DATA, check=args.check)
    if "fresh" in args.parts:
        fresh = _scenario1(FRESH_INDICES)
        stale += write_or_check(fresh + _scenario2(fresh), _DATA, check=args.check)
    if "fresh2" in args.parts:
        fresh2 = _scenario1(FRESH2_INDICES)
        stale += write_or_check(fresh2 + _scenario2(fresh2), _DATA, check=args.check)
    if stale:
        sys.stderr.write(f"stale held-out files: {', '.join(stale)}\n")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
