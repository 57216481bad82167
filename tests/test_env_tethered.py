"""The Gymnasium environment: API conformance, one test per reward term, termination."""

from __future__ import annotations

import math
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tcfpp_core.env  # noqa: F401  (registers the id)
from tcfpp_core.env import ENV_ID, RewardParams, TetheredRobotEnv
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.problem import Problem, problem_from_dict
from tcfpp_core.sim.params import SimParams

LEFT, STRAIGHT, RIGHT = 2, 1, 0


def _problem(
    start: tuple[float, float, float] = (2.0, 2.0, 0.0),
    goal: tuple[float, float] = (8.0, 8.0),
    base: tuple[float, float] = (1.0, 2.0),
    obstacles: list[dict[str, Any]] | None = None,
    length: float = 15.0,
) -> Problem:
    return problem_from_dict(
        {
            "map": {"width": 10.0, "height": 10.0, "obstacles": obstacles or []},
            "start": {"x": start[0], "y": start[1], "theta": start[2]},
            "goal": {"x": goal[0], "y": goal[1]},
            "cable": {"base": list(base), "length": length},
        }
    )


DOTS = [
    {"type": "rectangle", "min": [4.0, 4.0], "max": [5.0, 5.0]},
    {"type": "polygon", "vertices": [[6.0, 1.0], [7.0, 1.0], [6.5, 2.0]]},
]


def test_gymnasium_check_env() -> None:
    env = TetheredRobotEnv(_problem(obstacles=DOTS), [(2.0, 2.0), (3.0, 6.0), (8.0, 8.0)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env, skip_render_check=True)


def test_stable_baselines3_check_env() -> None:
    env = TetheredRobotEnv(_problem(obstacles=DOTS), [(2.0, 2.0), (3.0, 6.0), (8.0, 8.0)])
    sb3_check_env(env, warn=True)


def test_registered_id_builds_the_env() -> None:
    env = gym.make(ENV_ID, problem=_problem(), reference_path=[(2.0, 2.0), (8.0, 8.0)])
    assert isinstance(env.unwrapped, TetheredRobotEnv)
    obs, _ = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (3,)
    env.close()


def test_observation_is_discretised_on_the_paper_grid() -> None:
    env = TetheredRobotEnv(_problem(start=(2.07, 2.13, 0.3)), [(2.07, 2.13), (8.0, 8.0)])
    obs, _ = env.reset()
    np.testing.assert_allclose(obs, [2.0, 2.2, math.pi / 18 * 2], atol=1e-6)  # 0.3 rad → 2·π/18
    obs, *_ = env.step(LEFT)  # θ = 0.5 → 3·π/18 (0.524)
    np.testing.assert_allclose(obs[2], 3 * math.pi / 18, atol=1e-6)


def test_same_actions_give_the_same_trajectory() -> None:
    def run() -> list[np.ndarray]:
        env = TetheredRobotEnv(_problem(obstacles=DOTS), [(2.0, 2.0), (8.0, 8.0)])
        env.reset(seed=1)
        rng = np.random.default_rng(7)
        return [env.step(int(rng.integers(3)))[0] for _ in range(80)]

    for a, b in zip(run(), run(), strict=True):
        np.testing.assert_array_equal(a, b)


def _terms(info: dict[str, Any]) -> dict[str, float]:
    terms: dict[str, float] = info["reward_terms"]
    return terms


def test_r_goal_and_termination_at_the_goal() -> None:
    # goal 0.3 m ahead; one straight step (0.1 m) leaves 0.2 m < tolerance 0.25 m
    env = TetheredRobotEnv(_problem(goal=(2.3, 2.0)), [(2.0, 2.0), (2.3, 2.0)])
    env.reset()
    _, reward, terminated, truncated, info = env.step(STRAIGHT)
    assert terminated and not truncated and info["reached_goal"]
    assert _terms(info)["r_goal"] == 50.0
    assert math.isclose(reward, sum(_terms(info).values()))


def test_p_robot_obstacle_and_termination_on_collision() -> None:
    wall = [{"type": "rectangle", "min": [2.55, 0.0], "max": [3.0, 4.0]}]
    env = TetheredRobotEnv(_problem(obstacles=wall), [(2.0, 2.0), (2.0, 8.0)])
    env.reset()
    _, _, terminated, _, info = env.step(STRAIGHT)  # centre 2.1: 0.45 m from the wall
    assert terminated and info["collision"] and info["robot_obstacle"]
    assert _terms(info)["p_robot_obstacle"] == -1.0


def test_leaving_the_map_is_a_collision() -> None:
    env = TetheredRobotEnv(
        _problem(start=(9.45, 5.0, 0.0), base=(8.0, 5.0)), [(9.45, 5.0), (8.0, 8.0)]
    )
    env.reset()
    _, _, terminated, _, info = env.step(STRAIGHT)
    assert terminated and info["out_of_map"] and _terms(info)["p_robot_obstacle"] == -1.0


def test_p_cable_obstacle_when_the_cable_lies_on_an_edge() -> None:
    # the straight cable y = 2 from the base (1, 2) runs along the top edge of the box
    box = [{"type": "rectangle", "min": [1.2, 1.0], "max": [1.4, 2.0]}]
    env = TetheredRobotEnv(_problem(obstacles=box), [(2.0, 2.0), (8.0, 2.0)])
    env.reset()
    _, _, _, _, info = env.step(STRAIGHT)
    assert info["cable_obstacle"] and _terms(info)["p_cable_obstacle"] == -1.0
    assert _terms(info)["p_cable_robot"] == 0.0


def test_p_cable_robot_when_the_cable_runs_under_the_robot() -> None:
    # robot faces the base: the cable goes from the base under the robot to its rear
    env = TetheredRobotEnv(_problem(start=(3.0, 2.0, math.pi)), [(3.0, 2.0), (8.0, 8.0)])
    env.reset()
    _, _, _, _, info = env.step(LEFT)
    assert info["cable_robot"] and _terms(info)["p_cable_robot"] == -0.5
    assert _terms(info)["p_cable_obstacle"] == 0.0


def test_p_rotation_only_for_turns_and_p_time_every_step() -> None:
    env = TetheredRobotEnv(_problem(), [(2.0, 2.0), (8.0, 8.0)])
    env.reset()
    for action, expected in ((LEFT, -0.1), (STRAIGHT, 0.0), (RIGHT, -0.1)):
        info = env.step(action)[4]
        assert _terms(info)["p_rotation"] == expected
        assert _terms(info)["p_time"] == -0.001


def test_r_progress_per_newly_reached_waypoint() -> None:
    # reference (2,2) → (6,2) resampled every 0.2 m: n_ref = 21, r_progress = 50 / 21
    env = TetheredRobotEnv(
        _problem(), [(2.0, 2.0), (6.0, 2.0)], reward=RewardParams(waypoint_radius=0.05)
    )
    assert env.n_ref == 21
    env.reset()  # the waypoint under the start is marked reached, without reward
    assert _terms(env.step(STRAIGHT)[4])["r_progress"] == 0.0  # x = 2.1
    assert math.isclose(_terms(env.step(STRAIGHT)[4])["r_progress"], 50.0 / 21)  # x = 2.2
    assert _terms(env.step(LEFT)[4])["r_progress"] == 0.0  # no waypoint twice


def test_p_deviation_beyond_two_and_a_half_radii() -> None:
    # reference straight up from the start; the robot drives +x away from it
    env = TetheredRobotEnv(_problem(), [(2.0, 2.0), (2.0, 8.0)])
    env.reset()
    for _ in range(12):  # 1.2 m off the path: under d_th = 1.25 m
        info = env.step(STRAIGHT)[4]
        assert _terms(info)["p_deviation"] == 0.0
    info = env.step(STRAIGHT)[4]  # 1.3 m: penalty −(1.3 − 1.25)
    assert math.isclose(_terms(info)["p_deviation"], -0.05, abs_tol=1e-9)


def test_use_reference_false_drops_g() -> None:
    env = TetheredRobotEnv(_problem(), [(2.0, 2.0), (2.0, 8.0)], use_reference=False)
    env.reset()
    for _ in range(20):
        info = env.step(STRAIGHT)[4]
        assert _terms(info)["p_deviation"] == 0.0 and _terms(info)["r_progress"] == 0.0


def test_custom_reward_weights_are_used() -> None:
    env = TetheredRobotEnv(
        _problem(), [(2.0, 2.0), (8.0, 8.0)], reward=RewardParams(p_rotation=-0.25, p_time=-0.01)
    )
    env.reset()
    _, reward, *_ = env.step(LEFT)
    assert math.isclose(reward, -0.26)


def test_truncation_at_the_step_limit() -> None:
    env = TetheredRobotEnv(_problem(), [(2.0, 2.0), (8.0, 8.0)], max_steps=5)
    env.reset()
    results = [env.step(LEFT) for _ in range(5)]
    assert [r[3] for r in results] == [False] * 4 + [True]
    assert not any(r[2] for r in results)


def test_default_step_limit_is_derived_from_the_reference_length() -> None:
    env = TetheredRobotEnv(_problem(), [(2.0, 2.0), (2.0, 8.0), (8.0, 8.0)])
    assert env.max_steps == math.ceil(3 * 12.0 / 0.1) + 100


def test_bad_inputs_raise_typed_errors() -> None:
    p = _problem()
    with pytest.raises(InvalidPath) as e1:
        TetheredRobotEnv(p, [(2.0, 2.0)])
    assert e1.value.field == "reference_path"
    with pytest.raises(InvalidPath) as e2:
        TetheredRobotEnv(p, [(2.0, 2.0), (float("nan"), 1.0)])
    assert e2.value.field == "reference_path[1]"
    with pytest.raises(InvalidOption):
        TetheredRobotEnv(p, [(2.0, 2.0), (3.0, 3.0)], max_steps=0)
    env = TetheredRobotEnv(p, [(2.0, 2.0), (3.0, 3.0)])
    with pytest.raises(InvalidOption) as e3:
        env.reset(options={"bogus": 1})
    assert e3.value.field == "options.bogus"
    with pytest.raises(InvalidOption):
        RewardParams(r_goal=float("inf"))
    with pytest.raises(InvalidOption):
        SimParams(link_length=0.0)


def test_random_rollouts_on_a_scenario2_map_keep_the_contract() -> None:
    from tcfpp_core.maps import load_problem

    problem = load_problem("complex-3-s2")
    env = TetheredRobotEnv(problem, [problem.start.xy, (5.0, 9.0), problem.goal.xy])
    rng = np.random.default_rng(11)
    env.reset(seed=11)
    seen_contact = False
    for _ in range(1500):
        obs, reward, terminated, truncated, info = env.step(int(rng.integers(3)))
        assert env.observation_space.contains(obs)
        assert math.isclose(reward, sum(_terms(info).values()), abs_tol=1e-12)
        assert terminated == (info["reached_goal"] or info["collision"])
        cable = np.asarray(env.cable)
        assert tuple(cable[0]) == problem.cable.base
        links = np.hypot(*np.diff(cable, axis=0).T)
        np.testing.assert_allclose(links[1:], 0.2, atol=1e-9)
        assert links.sum() <= problem.cable.length + 1e-9
        seen_contact |= info["cable_robot"] or info["cable_obstacle"]
        if terminated or truncated:
            env.reset()
    assert seen_contact  # the deployed cable is met on the way


def test_the_environment_simulates_and_reports_the_cables_own_links() -> None:
    import dataclasses

    plain = _problem()
    unit = dataclasses.replace(plain, cable=dataclasses.replace(plain.cable, link_length=1.0))
    ref = [(2.0, 2.0), (8.0, 8.0)]
    env = TetheredRobotEnv(unit, ref, sim=SimParams(link_length=0.5))
    assert env.sim_params.link_length == 1.0  # what a policy's metadata records
    assert (
        TetheredRobotEnv(plain, ref, sim=SimParams(link_length=0.5)).sim_params.link_length == 0.5
    )
    env.reset(seed=0)
    for _ in range(40):
        env.step(STRAIGHT)
    sim = env.unwrapped._sim
    gaps = np.hypot(*np.diff(sim.nodes[1 : sim.n], axis=0).T)
    assert gaps.max() == pytest.approx(1.0)
