"""The fast preset: demonstrations, DQfD pre-training, early stop, and a plan that reaches
the goal on a bundled problem (its wall time is the benchmark's, ``benchmarks/fast_preset.py``).
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.learning.demo import HeadingController, collect_demonstrations, heading_action
from tcfpp_core.learning.params import DQNParams, FastParams
from tcfpp_core.learning.pipeline import PipelineParams, no_worse_than, train_and_plan
from tcfpp_core.learning.presets import FAST_DQN, PRESETS, preset_params
from tcfpp_core.learning.train import STAGES, TrainingProgress, build_env, read_policy_metadata
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import problem_from_dict
from tcfpp_core.sim.evaluate import evaluate_path
from tests.bench_helpers import run_benchmark

ROOM = problem_from_dict(
    {
        "map": {"width": 6, "height": 4, "obstacles": []},
        "start": {"x": 1, "y": 1, "theta": 0},
        "goal": {"x": 5, "y": 3},
        "cable": {"base": [0.5, 1.0], "length": 12},
    }
)
ROOM_PATH = ((1.0, 1.0), (3.0, 1.0), (5.0, 3.0))


def test_heading_action_turns_towards_the_error_and_goes_straight_inside_the_tolerance() -> None:
    assert heading_action(0.0) == 1
    assert heading_action(0.149) == 1 and heading_action(-0.149) == 1
    assert heading_action(0.2) == 2  # target to the left: turn left (ω > 0)
    assert heading_action(-0.2) == 0


def test_the_controller_drives_a_straight_leg_straight_then_turns_left() -> None:
    ctrl = HeadingController(ROOM_PATH)
    assert ctrl.action((1.0, 1.0, 0.0)) == 1  # on the first leg, facing along it
    ctrl.reset()
    # at the corner the target 0.6 m ahead lies up and to the left
    assert ctrl.action((3.0, 1.0, 0.0)) == 2


def test_the_noiseless_teacher_reaches_the_goal_and_noisy_states_keep_expert_labels() -> None:
    env = build_env(ROOM, ROOM_PATH)
    demos = collect_demonstrations(env, ROOM_PATH, episodes=3, noise=0.3, seed=1)
    assert demos.teacher_reached_goal
    assert demos.episodes == 3
    n = len(demos)
    assert demos.obs.shape == (n, 3) and demos.next_obs.shape == (n, 3)
    # noise changes executed actions but never the labels: some executed actions differ
    assert (demos.actions != demos.expert_actions).any()
    # the first (noiseless) episode executes exactly the controller's actions: the prefix
    # up to its first done
    first_end = int(np.argmax(demos.dones)) + 1
    assert (demos.actions[:first_end] == demos.expert_actions[:first_end]).all()
    # an episode's consecutive transitions chain: next_obs[i] == obs[i + 1]
    assert np.array_equal(demos.next_obs[: first_end - 1], demos.obs[1:first_end])


def test_pretraining_makes_the_greedy_policy_follow_the_teacher() -> None:
    import torch
    from stable_baselines3 import DQN

    from tcfpp_core.learning.fast import prefill_replay_buffer, pretrain_q_network

    env = build_env(ROOM, ROOM_PATH)
    demos = collect_demonstrations(env, ROOM_PATH, episodes=4, noise=0.2, seed=0)
    dqn = replace(FAST_DQN, total_timesteps=100)
    torch.set_num_threads(1)  # as train_dqn does: two threads on a busy 2-core machine crawl
    torch.manual_seed(0)
    model = DQN("MlpPolicy", build_env(ROOM, ROOM_PATH), seed=0, **dqn.sb3_kwargs())
    obs = torch.as_tensor(demos.obs)
    with torch.no_grad():
        before = (model.q_net(obs).argmax(1).numpy() == demos.expert_actions).mean()
    assert prefill_replay_buffer(model, demos) == len(demos)
    assert model.replay_buffer.size() == len(demos)
    agree = pretrain_q_network(model, demos, FastParams(pretrain_steps=1500), seed=0)
    with torch.no_grad():
        after = (model.q_net(obs).argmax(1).numpy() == demos.expert_actions).mean()
    assert agree == pytest.approx(after)
    assert after >= 0.8 > before


def test_early_stop_after_patience_consecutive_passes() -> None:
    from stable_baselines3 import DQN

    from tcfpp_core.learning.fast import StopWhenPlanned

    answers = iter([False, True, False, True, True, True])
    seen: list[int] = []

    def check(model: object, t: int) -> bool:
        seen.append(t)
        return next(answers)

    env = build_env(ROOM, ROOM_PATH)
    model = DQN("MlpPolicy", env, seed=0, **replace(FAST_DQN, net_arch=(8,)).sb3_kwargs())
    stop = StopWhenPlanned(check, interval=50, patience=2)
    model.learn(total_timesteps=1000, callback=stop)
    assert seen == [50, 100, 150, 200, 250]
    assert stop.stopped_early and int(model.num_timesteps) == 250


def test_presets_by_name_and_overrides_on_top() -> None:
    assert preset_params() is PRESETS["fast"]
    fast = preset_params("fast", {"total_timesteps": 5000})
    assert fast.dqn.total_timesteps == 5000 and fast.dqn.net_arch == (64, 64)
    assert fast.fast == FastParams() and fast.prefer_guide_contacts
    table1 = preset_params("table1")
    assert table1.dqn == DQNParams() and table1.fast is None and table1.reference == "guide"
    paper = preset_params("paper", {"seed": 3}, ignore=("seed",))
    assert paper.reference == "shortest" and paper.dqn.total_timesteps == 300_000
    with pytest.raises(InvalidOption) as e:
        preset_params("quick")
    assert e.value.field == "training.preset"
    with pytest.raises(InvalidOption) as e:
        preset_params("fast", {"fourier_octaves": 99})
    assert e.value.field == "training.fourier_octaves"
    with pytest.raises(InvalidOption) as e:
        FastParams(patience=0)
    assert e.value.field == "fast.patience"


def test_pipeline_params_with_fast_round_trip() -> None:
    p = PRESETS["fast"]
    assert PipelineParams.from_dict(p.to_dict()) == p
    with pytest.raises(InvalidOption) as e:
        PipelineParams.from_dict({"fast": {"bogus": 1}})
    assert e.value.field == "pipeline.fast"


def test_the_fast_preset_plans_a_bundled_problem_that_reaches_the_goal(tmp_path: Path) -> None:
    problem = load_problem("two-bars-1")
    reports: list[TrainingProgress] = []
    plan = train_and_plan(
        problem, preset_params("fast"), seed=0, out_path=tmp_path / "p.zip", progress=reports.append
    )
    # the plan reaches the goal by tracking: track it again here, independently
    again = evaluate_path(problem, plan.planned_path).metrics
    assert plan.reached_goal and again.reached_goal
    assert math.dist(plan.planned_path[-1], problem.goal.xy) < 1e-6
    # its contacts are compared with the guide tracked on its own
    guide = evaluate_path(problem, plan.guide).metrics
    assert plan.guide_metrics == guide
    assert no_worse_than(again, guide) == plan.to_dict()["guide_tracking"]["plan_no_worse"]
    # the stages in order, each reported
    stages = [r.stage for r in reports]
    firsts = list(dict.fromkeys(stages))
    assert firsts[:5] == ["reference", "demonstrations", "pretraining", "evaluating", "training"]
    assert firsts[-2:] == ["planning", "done"]
    assert [s for s in firsts if s not in STAGES] == []
    # within the preset's budget, and the policy records what the preset did
    assert plan.progress is not None and plan.progress.timesteps <= FAST_DQN.total_timesteps
    meta = read_policy_metadata(tmp_path / "p.zip")
    assert meta["fast"]["teacher_reached_goal"] is True
    assert meta["fast"]["demo_transitions"] > 0
    assert meta["pipeline"]["fast"] == FastParams().to_dict()


def _benchmark(*args: str) -> subprocess.CompletedProcess[str]:
    """``benchmarks/fast_preset.py`` with ``args``, as a user runs it."""
    return run_benchmark("fast_preset", *args)


@pytest.mark.parametrize("value", ["0", "-5", "20000000"])
def test_the_fast_preset_benchmark_refuses_a_bad_step_budget_by_name(value: str) -> None:
    done = _benchmark("--timesteps", value, "--maps", "none")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--timesteps" in lines[0]


def test_the_fast_preset_benchmark_refuses_an_unknown_collection_by_name() -> None:
    done = _benchmark("--collections", "frozen", "nope")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--collections" in lines[0] and "'nope'" in lines[0]
    assert done.stdout == ""  # refused before measuring or running anything


def test_the_fast_preset_benchmark_refuses_previous_with_another_budget_by_name() -> None:
    done = _benchmark("--previous", "--timesteps", "5000", "--maps", "none")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--previous" in lines[0]
    assert done.stdout == ""


@pytest.mark.parametrize("args", [("--previous",), ("--timesteps", "5000"), ("--preset", "table1")])
def test_the_fast_preset_benchmark_refuses_no_departure_with_other_settings(
    args: tuple[str, ...],
) -> None:
    done = _benchmark("--no-departure", *args, "--maps", "none")
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--no-departure" in lines[0]
    assert done.stdout == ""


def test_the_present_budget_keeps_the_earlier_exploration_schedule_step_for_step() -> None:
    # A run that has not passed its checks by step 20,000 goes on as the earlier
    # 20,000-step run continued: stable-baselines3's ε at every step up to there is the same.
    from stable_baselines3.common.utils import LinearSchedule

    from tools.experiment.run import earlier_fast

    now, before = PRESETS["fast"], earlier_fast(PRESETS["fast"])
    assert before.dqn.total_timesteps == 20_000 < now.dqn.total_timesteps
    assert before.fast is not None and now.fast is not None
    assert before.fast.check_interval == 2 * now.fast.check_interval

    def eps(p: PipelineParams, t: int) -> float:
        d = p.dqn
        f = LinearSchedule(
            d.exploration_initial_eps, d.exploration_final_eps, d.exploration_fraction
        )
        return float(f(1.0 - t / d.total_timesteps))

    for t in range(0, 20_001, 100):
        assert eps(now, t) == pytest.approx(eps(before, t), abs=1e-12)
    assert eps(now, 5_000) > eps(now, 6_000) == pytest.approx(FAST_DQN.exploration_final_eps)
    # the buffer holds the whole budget beside the demonstrations
    assert now.dqn.buffer_size >= now.dqn.total_timesteps + 10_000


def test_the_harness_fast_learner_keeps_the_earlier_settings_of_its_recorded_rows() -> None:
    from tools.experiment.cases import build_specs
    from tools.experiment.run import pipeline_params

    (spec,) = build_specs(["s1-dots"], [0], maps=["dots-1"], learners=["tcfpp-fast"])
    assert spec.key.endswith(".t20000.s0")
    p = pipeline_params(spec)
    assert p.dqn.total_timesteps == 20_000 and p.dqn.exploration_fraction == 0.3
    assert p.fast is not None and p.fast.check_interval == 1_000
    assert p.fast.departure_distances == ()  # no departure shortcut then
    assert p.dqn.net_arch == FAST_DQN.net_arch and p.prefer_guide_contacts
