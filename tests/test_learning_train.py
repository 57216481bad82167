"""Tiny-budget DQN training: reaches the goal, is reproducible, cancels, saves metadata.

The problem is a 4 m x 3 m empty room with the goal 2 m straight ahead of the start, so
that a few thousand steps of a network with one 8-unit layer learn it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zipfile
from pathlib import Path

import pytest

from tcfpp_core.env import RewardParams
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.learning.rollout import plan_with_policy
from tcfpp_core.learning.train import (
    METADATA_MEMBER,
    TrainingProgress,
    problem_hash,
    read_policy_metadata,
    train_policy,
)
from tcfpp_core.problem import problem_from_dict

ROOM = problem_from_dict(
    {
        "map": {"width": 4, "height": 3, "obstacles": []},
        "start": {"x": 1, "y": 1.5, "theta": 0},
        "goal": {"x": 3, "y": 1.5},
        "cable": {"base": [0.5, 1.5], "length": 10},
    }
)
REF = ((1.0, 1.5), (3.0, 1.5))
TINY = DQNParams(
    total_timesteps=2000,
    learning_starts=200,
    buffer_size=1000,
    net_arch=(8,),
    exploration_fraction=0.5,
)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, list[TrainingProgress]]:
    reports: list[TrainingProgress] = []
    out = tmp_path_factory.mktemp("pol") / "policy"
    outcome = train_policy(
        ROOM, REF, TINY, seed=0, out_path=out, progress=reports.append, progress_interval_s=0.0
    )
    return outcome, reports


def test_tiny_training_reaches_the_goal(trained: tuple) -> None:
    outcome, _ = trained
    assert not outcome.cancelled
    assert outcome.policy_path.name == "policy.zip"
    assert outcome.policy_path is not None
    planned = plan_with_policy(outcome.policy_path, ROOM, REF)
    assert planned.reached_goal
    assert planned.termination == "goal"
    assert planned.path[0] == (1.0, 1.5)
    assert planned.path[-1] == (3.0, 1.5)
    # Straight along y = 1.5: nothing to simplify but the ends.
    assert len(planned.path) <= 3
    assert all(abs(y - 1.5) < 1e-6 for _, y in planned.path)


def test_progress_is_reported_to_the_end(trained: tuple) -> None:
    outcome, reports = trained
    # progress_interval_s=0: one report per step, then the final one
    assert [r.timesteps for r in reports] == [*range(1, 2001), 2000]
    assert reports[-1] == outcome.progress
    assert outcome.progress.total_timesteps == 2000 and outcome.progress.fraction == 1.0
    assert outcome.progress.eta_s == 0.0
    assert outcome.metadata["timesteps"] == 2000
    assert outcome.metadata["episodes"] == outcome.progress.episodes
    # one environment: at most one episode ends per step, and some do
    ends = [b.episodes - a.episodes for a, b in itertools.pairwise(reports)]
    assert set(ends) == {0, 1}


GOAL_MARKED = RewardParams(r_goal=1000.0, r_progress=0.0)
"""A reward whose episode returns tell goal episodes apart: one that reaches the goal
returns at least 1000 - 160 steps x (0.1 + 0.5 + 0.001) > 900, any other at most 0."""


def _episode_returns(reports: list[TrainingProgress]) -> list[float]:
    """Each finished episode's return, recovered from the running means of the reports
    (one report per step): the mean is over the last min(n, 100) episodes."""
    returns: list[float] = []
    for r in reports:
        if r.episodes == len(returns):
            continue
        assert r.episodes == len(returns) + 1 and r.mean_episode_reward is not None
        window = min(r.episodes, 100)
        earlier = returns[len(returns) - window + 1 :] if window > 1 else []
        returns.append(r.mean_episode_reward * window - sum(earlier))
    return returns


def test_goal_rate_is_the_share_of_goal_episodes_in_the_window(tmp_path: Path) -> None:
    reports: list[TrainingProgress] = []
    outcome = train_policy(
        ROOM,
        REF,
        TINY,
        seed=0,
        reward=GOAL_MARKED,
        out_path=tmp_path / "g",
        progress=reports.append,
        progress_interval_s=0.0,
        eval_interval=None,
    )
    returns = _episode_returns(reports)
    assert len(returns) == outcome.progress.episodes
    assert all(x > 900 or x <= 1e-6 for x in returns), returns  # the reward separates them
    reached = [x > 900 for x in returns]
    assert any(reached) and not all(reached)  # both kinds occur, so the check can fail
    for r in reports:
        window = reached[max(0, r.episodes - 100) : r.episodes]
        if not window:
            assert r.goal_reached_rate is None and r.mean_episode_reward is None
        else:
            assert r.goal_reached_rate == pytest.approx(sum(window) / len(window), abs=1e-12)


def test_metadata_in_zip_and_sidecar(trained: tuple) -> None:
    outcome, _ = trained
    with zipfile.ZipFile(outcome.policy_path) as archive:
        names = archive.namelist()
    assert METADATA_MEMBER in names
    assert "policy.pth" in names
    meta = read_policy_metadata(outcome.policy_path)
    assert meta["problem_hash"] == problem_hash(ROOM)
    assert meta["reference_path"] == [[1.0, 1.5], [3.0, 1.5]]
    assert meta["training"]["net_arch"] == [8]
    assert meta["training"]["total_timesteps"] == 2000
    assert meta["seed"] == 0
    assert meta["reward"]["p_cable_robot"] == -0.5
    assert "stable-baselines3" in meta["versions"] and "torch" in meta["versions"]
    side = json.loads(outcome.metadata_path.read_text())
    assert side == meta


def test_same_seed_same_path(tmp_path: Path) -> None:
    params = DQNParams(total_timesteps=600, learning_starts=100, buffer_size=500, net_arch=(8,))
    import torch
    from stable_baselines3 import DQN

    paths, weights, hashes = [], [], []
    for i, seed in enumerate((7, 7, 8)):
        out = train_policy(ROOM, REF, params, seed=seed, out_path=tmp_path / f"p{i}.zip")
        assert out.policy_path is not None
        paths.append(plan_with_policy(out.policy_path, ROOM, REF).raw_path)
        weights.append(DQN.load(out.policy_path, device="cpu").policy.state_dict())
        with zipfile.ZipFile(out.policy_path) as archive:
            hashes.append(hashlib.sha256(archive.read("policy.pth")).hexdigest())
    assert paths[0] == paths[1]
    assert hashes[0] == hashes[1] and hashes[0] != hashes[2]
    # Bit-identical networks for the same seed; another seed gives another network.
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
    assert not all(torch.equal(weights[0][k], weights[2][k]) for k in weights[0])


def test_cancellation_stops_training(tmp_path: Path) -> None:
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) >= 2

    params = DQNParams(total_timesteps=200_000, learning_starts=100, net_arch=(8,))
    out = train_policy(
        ROOM, REF, params, out_path=tmp_path / "c.zip", should_stop=stop, progress_interval_s=0.0
    )
    assert out.cancelled
    assert out.policy_path is None
    assert out.progress.timesteps == 2  # polled at every step here: stopped at the second
    assert not (tmp_path / "c.zip").exists()


def test_bad_inputs_name_the_field(tmp_path: Path) -> None:
    with pytest.raises(InvalidOption) as exc:
        train_policy(ROOM, REF, TINY, seed=-1, out_path=tmp_path / "x")
    assert exc.value.field == "training.seed"
    with pytest.raises(InvalidPath) as exc2:
        train_policy(ROOM, [(1.0, 1.5)], TINY, out_path=tmp_path / "x")
    assert exc2.value.field == "reference_path"
    with pytest.raises(InvalidPath) as exc2:
        train_policy(ROOM, [(1.0, 1.5), (math.inf, 1.0)], TINY, out_path=tmp_path / "x")
    assert exc2.value.field == "reference_path[1]"


@pytest.mark.slow
def test_full_budget_on_dots_1_reaches_the_goal(tmp_path: Path) -> None:
    """The paper's budget (300,000 steps, Table 1) on a bundled Dots map; minutes long."""
    from tcfpp_core.homotopy.reference import compute_reference_path
    from tcfpp_core.maps import load_problem

    problem = load_problem("dots-1")
    ref = compute_reference_path(problem)
    assert ref.reference_path is not None
    out = train_policy(problem, ref.reference_path, DQNParams(), out_path=tmp_path / "d1")
    assert out.policy_path is not None
    planned = plan_with_policy(out.policy_path, problem, ref.reference_path)
    assert planned.reached_goal


def test_evaluation_snapshots_leave_training_unchanged(tmp_path: Path) -> None:
    import torch
    from stable_baselines3 import DQN

    params = DQNParams(total_timesteps=800, learning_starts=100, buffer_size=500, net_arch=(8,))
    plain = train_policy(ROOM, REF, params, seed=3, out_path=tmp_path / "a", eval_interval=None)
    evald = train_policy(ROOM, REF, params, seed=3, out_path=tmp_path / "b", eval_interval=100)
    assert plain.policy_path is not None and evald.policy_path is not None
    # Greedy evaluation draws no random numbers: the same episodes, returns and goal rate.
    assert plain.progress.episodes == evald.progress.episodes
    assert plain.progress.mean_episode_reward == evald.progress.mean_episode_reward
    assert plain.progress.goal_reached_rate == evald.progress.goal_reached_rate
    # The final policy reaches the goal here, so it is the one saved: the very network the
    # run without evaluations trained.
    assert evald.metadata["selected_policy"] == {
        "timesteps": 800,
        "reason": "final",
        "final_reached_goal": True,
    }
    assert plain.metadata["selected_policy"] == {"timesteps": 800, "reason": "final"}
    a = DQN.load(plain.policy_path, device="cpu").policy.state_dict()
    b = DQN.load(evald.policy_path, device="cpu").policy.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert plan_with_policy(evald.policy_path, ROOM, REF).reached_goal
