"""Tiny-budget DQN training (``train_dqn``): progress, statistics, reproducibility, stopping.

The problem is a 4 m x 3 m empty room with the goal 2 m straight ahead of the start, so
that a few thousand steps of a network with one 8-unit layer learn it.
"""

from __future__ import annotations

import math
from typing import Any

import pytest

from tcfpp_core.env import RewardParams
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.learning.train import TrainingProgress, train_dqn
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
def trained() -> tuple[Any, list[TrainingProgress]]:
    reports: list[TrainingProgress] = []
    out = train_dqn(ROOM, REF, TINY, seed=0, progress=reports.append, progress_interval_s=0.0)
    return out, reports


def _weights_equal(a: Any, b: Any) -> bool:
    import torch

    sa, sb = a.policy.state_dict(), b.policy.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


def test_progress_is_reported_at_every_step_to_the_end(trained: tuple) -> None:
    out, reports = trained
    assert not out.stopped
    # progress_interval_s=0: one report per step, then the final one.
    assert [r.timesteps for r in reports] == [*range(1, 2001), 2000]
    assert reports[-1].fraction == 1.0 and reports[-1].eta_s == 0.0
    assert {r.stage for r in reports} == {"training"}
    assert out.progress == reports[-1]


def test_episode_statistics_match_the_monitor_records(trained: tuple) -> None:
    """Episodes and mean return equal what the Monitor wrapper recorded."""
    out, _ = trained
    monitor = out.model.get_env().envs[0]  # DummyVecEnv -> Monitor
    returns = monitor.get_episode_rewards()
    assert out.progress.episodes == len(returns) >= 2
    window = returns[-100:]
    assert out.progress.mean_episode_reward == pytest.approx(sum(window) / len(window))
    assert out.progress.goal_reached_rate is not None and out.progress.goal_reached_rate > 0


GOAL_MARKED = RewardParams(r_goal=1000.0, r_progress=0.0)
"""A reward whose episode returns tell goal episodes apart: one that reaches the goal
returns at least 1000 - 160 steps x (0.1 + 0.5 + 0.001) > 900, any other at most 0."""


def test_goal_rate_is_the_share_of_goal_episodes_in_the_window() -> None:
    reports: list[TrainingProgress] = []
    out = train_dqn(
        ROOM, REF, TINY, seed=0, reward=GOAL_MARKED, progress=reports.append, progress_interval_s=0
    )
    returns = out.model.get_env().envs[0].get_episode_rewards()  # DummyVecEnv -> Monitor
    assert all(x > 900 or x <= 1e-6 for x in returns), returns  # the reward separates them
    reached = [x > 900 for x in returns]
    assert any(reached) and not all(reached)  # both kinds occur, so the check can fail
    for r in reports:
        window = reached[max(0, r.episodes - 100) : r.episodes]
        if not window:
            assert r.goal_reached_rate is None and r.mean_episode_reward is None
        else:
            assert r.goal_reached_rate == pytest.approx(sum(window) / len(window), abs=1e-12)


def test_goal_rate_is_zero_where_the_goal_cannot_be_reached() -> None:
    walled = problem_from_dict(
        {
            "map": {
                "width": 4,
                "height": 3,
                "obstacles": [{"type": "rectangle", "min": [1.8, 0.0], "max": [2.2, 3.0]}],
            },
            "start": {"x": 1, "y": 1.5, "theta": 0},
            "goal": {"x": 3, "y": 1.5},
            "cable": {"base": [0.5, 1.5], "length": 10},
        }
    )
    out = train_dqn(walled, REF, DQNParams(total_timesteps=600, learning_starts=100, net_arch=(8,)))
    assert out.progress.episodes >= 1
    assert out.progress.goal_reached_rate == 0.0


def test_same_seed_same_weights_other_seed_other_weights() -> None:
    params = DQNParams(total_timesteps=600, learning_starts=100, buffer_size=500, net_arch=(8,))
    a, b, c = (train_dqn(ROOM, REF, params, seed=s).model for s in (7, 7, 8))
    assert _weights_equal(a, b)
    assert not _weights_equal(a, c)


def test_greedy_snapshots_leave_training_unchanged() -> None:
    params = DQNParams(total_timesteps=800, learning_starts=100, buffer_size=500, net_arch=(8,))
    plain = train_dqn(ROOM, REF, params, seed=3)
    evald = train_dqn(ROOM, REF, params, seed=3, eval_interval=100, keep_snapshots=3)
    # Greedy evaluation draws no random numbers: the same network and the same episodes.
    assert _weights_equal(plain.model, evald.model)
    assert plain.progress.episodes == evald.progress.episodes
    assert evald.evaluations == 7  # at 100, 200, ..., 700 (not at the last step)
    assert len(evald.snapshots) <= 3
    assert all(s.timesteps % 100 == 0 and s.timesteps < 800 for s in evald.snapshots)
    rets = [s.greedy_return for s in evald.snapshots]
    assert rets == sorted(rets, reverse=True)


def test_should_stop_stops_at_the_step_it_answers_true() -> None:
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) >= 2

    params = DQNParams(total_timesteps=200_000, learning_starts=100, net_arch=(8,))
    out = train_dqn(ROOM, REF, params, should_stop=stop, progress_interval_s=0.0)
    assert out.stopped
    assert out.progress.timesteps == 2  # polled at every step here: stopped at the second


def test_bad_inputs_name_the_field() -> None:
    with pytest.raises(InvalidOption) as exc:
        train_dqn(ROOM, REF, TINY, seed=-1)
    assert exc.value.field == "training.seed"
    with pytest.raises(InvalidPath) as exc2:
        train_dqn(ROOM, [(1.0, 1.5)], TINY)
    assert exc2.value.field == "reference_path"
    with pytest.raises(InvalidPath) as exc2:
        train_dqn(ROOM, [(1.0, 1.5), (math.inf, 1.0)], TINY)
    assert exc2.value.field == "reference_path[1]"
    with pytest.raises(InvalidOption) as exc:
        train_dqn(ROOM, REF, TINY, keep_snapshots=0)
    assert exc.value.field == "keep_snapshots"
