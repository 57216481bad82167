"""Can the paper's three actions follow the reference path? Shortest path vs. training guide.

For each of the 20 experiment problems, a plain heading controller drives
``tcfpp/TetheredRobot-v0`` with the paper's three discrete actions (turn right, straight,
turn left): it turns in place while the heading error to a point 0.6 m ahead on the path
exceeds 0.15 rad, and goes straight otherwise. It is driven once along Algorithm 2's
shortest path and once along the training guide of the same class
(:func:`tcfpp_core.learning.guide.guide_path`). Printed per problem: path length,
clearance beyond the robot radius, and how the episode ended with its return (paper
reward, goal tolerance as in the experiment). No learning is involved; the point is
whether a policy that follows the path closely can reach the goal at all.

    .venv/bin/python benchmarks/guide_tracking.py [--maps dots-1 ...]
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence

import numpy as np

from tcfpp_core._types import Point
from tcfpp_core.env import TetheredRobotEnv
from tcfpp_core.geometry.clearance import path_clearance
from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.homotopy import compute_reference_path
from tcfpp_core.learning.guide import guide_path
from tcfpp_core.learning.pipeline import TRAINING_SIM
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Problem
from tools.experiment.cases import GROUPS

LOOKAHEAD = 0.6
"""Distance [m] of the heading target ahead on the path."""

TOLERANCE = 0.15
"""Heading error [rad] above which the controller turns in place."""


def drive(problem: Problem, path: Sequence[Point]) -> tuple[str, float, int]:
    """(termination, return, steps) of the heading controller along ``path``."""
    env = TetheredRobotEnv(problem, path, sim=TRAINING_SIM)
    wp = resample_polyline(np.asarray(path, dtype=float), 0.1)
    env.reset()
    idx, total = 0, 0.0
    while True:
        x, y, th = env.pose
        d = np.hypot(wp[:, 0] - x, wp[:, 1] - y)
        idx += int(np.argmin(d[idx : idx + 20]))
        j = idx
        while j < len(wp) - 1 and math.hypot(wp[j, 0] - x, wp[j, 1] - y) < LOOKAHEAD:
            j += 1
        err = (math.atan2(wp[j, 1] - y, wp[j, 0] - x) - th + math.pi) % (2 * math.pi) - math.pi
        action = 1 if abs(err) < TOLERANCE else (2 if err > 0 else 0)
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            end = "goal" if info["reached_goal"] else "crash" if info["collision"] else "limit"
            return end, total, int(info["step"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", nargs="+", default=[m for ms in GROUPS.values() for m in ms])
    args = ap.parse_args()
    print(
        f"{'problem':14} {'path':8} {'L [m]':>7} {'clr-r':>6} {'end':>6} {'return':>8} {'steps':>5}"
    )
    reached = {"shortest": 0, "guide": 0}
    t0 = time.perf_counter()
    for name in args.maps:
        p = load_problem(name)
        ref = compute_reference_path(p)
        assert ref.reference_path is not None and ref.h_signature is not None
        paths = {
            "shortest": tuple(ref.reference_path),
            "guide": guide_path(p, ref.h_signature, ref.reference_path),
        }
        for kind, path in paths.items():
            end, ret, steps = drive(p, path)
            reached[kind] += end == "goal"
            clr = path_clearance(p.map, path) - p.robot.radius
            length = path_length(path)
            print(f"{name:14} {kind:8} {length:7.2f} {clr:6.2f} {end:>6} {ret:8.1f} {steps:5d}")
    n = len(args.maps)
    print(
        f"goal reached: shortest {reached['shortest']}/{n}, guide {reached['guide']}/{n} "
        f"({time.perf_counter() - t0:.1f} s)"
    )


if __name__ == "__main__":
    main()
