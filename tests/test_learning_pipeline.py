"""The train-and-plan pipeline: one use case, and a result whose fields cannot disagree."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.learning.pipeline import (
    PipelineParams,
    _choose,
    _prepare,
    replay_policy,
    train_and_plan,
)
from tcfpp_core.learning.train import METADATA_MEMBER, read_policy_metadata
from tcfpp_core.problem import problem_from_dict

ROOM = problem_from_dict(
    {
        "map": {"width": 4, "height": 3, "obstacles": []},
        "start": {"x": 1, "y": 1.5, "theta": 0},
        "goal": {"x": 3, "y": 1.5},
        "cable": {"base": [0.5, 1.5], "length": 10},
    }
)
# The goal lies behind a wall with a 1 m gap at the top: a detour an untrained policy
# does not find.
DETOUR = problem_from_dict(
    {
        "map": {
            "width": 6,
            "height": 4,
            "obstacles": [{"type": "rectangle", "min": [2.8, 0.0], "max": [3.2, 3.0]}],
        },
        "robot": {"radius": 0.3},
        "start": {"x": 1, "y": 1, "theta": 0},
        "goal": {"x": 5, "y": 1},
        "cable": {"base": [0.2, 1.0], "length": 20},
    }
)
TINY = PipelineParams(
    dqn=DQNParams(
        total_timesteps=2000,
        learning_starts=200,
        buffer_size=1000,
        net_arch=(8,),
        exploration_fraction=0.5,
    ),
    eval_interval=500,
)
UNTRAINED = PipelineParams(
    dqn=DQNParams(total_timesteps=64, learning_starts=64, buffer_size=100, net_arch=(8,)),
    eval_interval=0,
)


@pytest.fixture(scope="module")
def room_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, list[str]]:
    stages: list[str] = []
    out = tmp_path_factory.mktemp("pol") / "room"
    plan = train_and_plan(
        ROOM, TINY, seed=0, out_path=out, progress=lambda p: stages.append(p.stage)
    )
    return plan, stages


def test_a_plan_that_reaches_the_goal(room_plan: tuple) -> None:
    plan, stages = room_plan
    d = plan.to_dict()
    assert list(d)[:5] == ["outcome", "summary", "reached_goal", "plan_source", "termination"]
    assert d["outcome"] == "reached_goal" and d["reached_goal"] is True
    assert d["plan_source"] == "final" and d["termination"] == "goal"
    assert d["planned_path"][0] == [1.0, 1.5] and d["planned_path"][-1] == [3.0, 1.5]
    assert all(abs(y - 1.5) < 1e-6 for _, y in d["planned_path"])  # straight ahead
    assert d["fallback"] is None and d["advice"] is None
    # One termination: the metrics object does not state another.
    assert not {"termination", "reached_goal", "reached_path_end"} & set(d["metrics"])
    assert d["metrics"]["path_length"] == pytest.approx(2.0)
    assert d["tried"] == [
        {
            "source": "final",
            "rollout_steps": d["tried"][0]["rollout_steps"],
            "rollout_end": "goal",
            "tracking_reaches_goal": True,
            "departure_shortcut_m": 0.0,
            "verdict": "chosen",
        }
    ]
    # Stages in order, each at least once.
    firsts = sorted(set(stages), key=stages.index)
    assert firsts == ["reference", "training", "planning", "done"]


def test_every_setting_is_in_the_policy_metadata(room_plan: tuple) -> None:
    plan, _ = room_plan
    meta = read_policy_metadata(plan.policy_path)
    assert meta == plan.metadata
    p = meta["pipeline"]
    assert p["train_sim"]["goal_tolerance"] == 0.5
    assert p["track_sim"]["goal_tolerance"] == 0.25
    assert p["reference"] == "guide" and p["eval_interval"] == 500
    assert p["guide"] == {"margin": 0.5, "weight": 4.0, "resolution": 0.1, "max_states": 3_000_000}
    assert p["dqn"]["total_timesteps"] == 2000 and p["dqn"]["net_arch"] == [8]
    assert p["simplify_tolerance"] == 0.1 and p["keep_snapshots"] == 3
    assert PipelineParams.from_dict(p) == TINY
    assert meta["plan_source"] == "final" and meta["seed"] == 0
    assert meta["training_path"] == [list(q) for q in plan.training_path]
    sidecar = json.loads(Path(plan.policy_path).with_suffix(".json").read_text())
    assert sidecar == meta
    import zipfile

    with zipfile.ZipFile(plan.policy_path) as archive:
        assert {METADATA_MEMBER, "policy.pth"} <= set(archive.namelist())


def test_replay_gives_the_training_runs_plan(room_plan: tuple) -> None:
    plan, _ = room_plan
    again = replay_policy(plan.policy_path)
    assert again.to_dict() == {k: v for k, v in plan.to_dict().items() if k != "training"}


def test_a_plan_that_misses_the_goal_is_labelled_and_offers_the_guide(tmp_path: Path) -> None:
    plan = train_and_plan(DETOUR, UNTRAINED, seed=0, out_path=tmp_path / "p")
    d = plan.to_dict()
    assert d["outcome"] == "goal_not_reached"
    assert d["reached_goal"] is False and d["plan_source"] == "none"
    assert d["termination"] != "goal"
    assert d["summary"].startswith("No trained policy's plan reaches the goal")
    fb = d["fallback"]
    assert fb["kind"] == "guide" and fb["path"] == d["guide_path"]
    assert fb["reached_goal"] is True and fb["termination"] == "goal"
    assert "fallback" in d["advice"] and "total_timesteps" in d["advice"]
    # The guide passes through the gap above the wall.
    assert max(y for _, y in fb["path"]) > 3.0
    assert [t["source"] for t in d["tried"]] == ["final"]
    assert d["tried"][0]["tracking_reaches_goal"] is False
    assert read_policy_metadata(plan.policy_path)["plan_source"] == "none"


class _Scripted:
    """A policy that always takes one action (0 right, 1 straight, 2 left)."""

    def __init__(self, action: int) -> None:
        self.action = action

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.asarray(self.action), None


def test_the_first_candidate_whose_tracking_reaches_the_goal_is_chosen() -> None:
    prep = _prepare(ROOM, TINY)
    turn, straight = _Scripted(2), _Scripted(1)
    chosen, tried = _choose(
        ROOM,
        [("final", lambda: turn), ("snapshot@500", lambda: straight), ("snapshot@9", lambda: 1)],
        prep,
        TINY,
    )
    assert chosen is not None and chosen.source == "snapshot@500"
    assert [t.source for t in tried] == ["final", "snapshot@500"]  # stops at the first
    assert tried[0].rollout.termination == "step_limit" and not tried[0].reaches_goal
    assert tried[1].reaches_goal and tried[1].rollout.path[-1] == (3.0, 1.5)


def test_pipeline_params_round_trip_and_name_bad_fields() -> None:
    p = PipelineParams(reference="shortest", keep_snapshots=5)
    assert PipelineParams.from_dict(json.loads(json.dumps(p.to_dict()))) == p
    with pytest.raises(InvalidOption) as exc:
        PipelineParams.from_dict({"nope": 1})
    assert exc.value.field == "pipeline.nope"
    with pytest.raises(InvalidOption) as exc:
        PipelineParams.from_dict({"reference": "zigzag"})
    assert exc.value.field == "pipeline.reference"
    with pytest.raises(InvalidOption) as exc:
        PipelineParams.from_dict({"train_sim": {"goal_tolerance": -1}})
    assert exc.value.field == "pipeline.train_sim.goal_tolerance"


def test_a_replay_keeps_the_trained_cables_link_length(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dataclasses import replace

    from tcfpp_core.learning import pipeline

    linked = replace(ROOM, cable=replace(ROOM.cable, link_length=0.5))
    plan = train_and_plan(linked, UNTRAINED, seed=0, out_path=tmp_path / "p")
    assert read_policy_metadata(plan.policy_path)["problem"]["cable"]["link_length"] == 0.5
    planned: list[Any] = []
    prepare = pipeline._prepare
    monkeypatch.setattr(
        pipeline,
        "_prepare",
        lambda problem, params: planned.append(problem) or prepare(problem, params),
    )
    replay_policy(plan.policy_path, ROOM)  # gives no link length: the trained one is kept
    replay_policy(plan.policy_path, replace(ROOM, cable=replace(ROOM.cable, link_length=0.25)))
    assert [p.cable.link_length for p in planned] == [0.5, 0.25]
