"""Training checkpoints (``train_dqn``'s ``checkpoint_dir`` and ``resume_from``).

A checkpoint is saved at a rollout boundary, holds the model, its step count and its
replay buffer; a run resumed from it ends exactly at the same budget, and a resumed run
that makes no gradient step keeps the checkpoint's weights exactly.
"""

from __future__ import annotations

from pathlib import Path

import torch

from tcfpp_core.learning.callbacks import Checkpoint
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.learning.train import train_dqn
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


def _train(
    params: DQNParams, tmp: Path, seed: int = 3, **kw: object
) -> tuple[object, list[Checkpoint]]:
    saved: list[Checkpoint] = []
    out = train_dqn(
        ROOM,
        REF,
        params,
        seed=seed,
        checkpoint_dir=tmp,
        checkpoint_interval_s=1e-9,  # at every rollout boundary
        on_checkpoint=saved.append,
        **kw,  # type: ignore[arg-type]
    )
    return out, saved


def test_checkpoints_are_at_rollout_boundaries_with_their_buffer(tmp_path: Path) -> None:
    params = DQNParams(total_timesteps=64, learning_starts=16, buffer_size=100, net_arch=(8,))
    _, saved = _train(params, tmp_path)
    assert [c.timesteps for c in saved] == list(range(4, 65, 4))  # train_freq = 4
    last = saved[-1]
    assert last.model_path.exists() and last.buffer_path is not None
    assert last.buffer_path.exists()


def test_a_resumed_run_ends_at_its_budget_with_the_buffer_restored(tmp_path: Path) -> None:
    params = DQNParams(total_timesteps=120, learning_starts=40, buffer_size=100, net_arch=(8,))
    _, saved = _train(params, tmp_path / "a")
    mid = next(c for c in saved if c.timesteps == 60)
    out, later = _train(params, tmp_path / "b", resume_from=mid)
    model = out.model  # type: ignore[attr-defined]
    assert model.num_timesteps == 120
    assert out.progress.timesteps == 120  # type: ignore[attr-defined]
    assert later[0].timesteps == 64  # it went on from 60, not from 0
    # 59 transitions restored (SB3 stores a step's transition after the callbacks run, so
    # the checkpoint at step 60 holds 59), 60 added, in a ring buffer of 100.
    assert model.replay_buffer.full and model.replay_buffer.pos == 19


def test_a_resumed_run_without_updates_keeps_the_checkpoint_weights(tmp_path: Path) -> None:
    # learning_starts at the budget: no gradient step, so the weights cannot move; the
    # resumed run has another seed, so a fresh network would have other weights.
    params = DQNParams(total_timesteps=40, learning_starts=40, buffer_size=100, net_arch=(8,))
    first, saved = _train(params, tmp_path / "a")
    fresh, _ = _train(params, tmp_path / "c", seed=4)
    out, _ = _train(params, tmp_path / "b", seed=4, resume_from=saved[2])
    a = first.model.policy.state_dict()  # type: ignore[attr-defined]
    b = out.model.policy.state_dict()  # type: ignore[attr-defined]
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    c = fresh.model.policy.state_dict()  # type: ignore[attr-defined]
    assert not all(torch.equal(a[k], c[k]) for k in a)
