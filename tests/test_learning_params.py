"""DQNParams: the paper's Table 1 as defaults, and bad options named."""

from __future__ import annotations

import pytest

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.learning.params import MAX_TOTAL_TIMESTEPS, DQNParams


def test_defaults_are_table_1() -> None:
    p = DQNParams()
    assert p.learning_rate == 0.001
    assert p.gamma == 0.9
    assert p.buffer_size == 10_000
    assert p.batch_size == 32
    assert p.total_timesteps == 300_000
    assert p.target_update_interval == 30
    assert p.learning_starts == 5_000
    assert p.exploration_fraction == 0.6
    assert p.exploration_initial_eps == 0.9
    assert p.exploration_final_eps == 0.05
    assert p.net_arch == (256, 256)
    assert p.device == "cpu"


def test_sb3_kwargs_use_adam_and_relu() -> None:
    import torch

    kw = DQNParams().sb3_kwargs()
    assert kw["policy_kwargs"]["optimizer_class"] is torch.optim.Adam
    assert kw["policy_kwargs"]["activation_fn"] is torch.nn.ReLU
    assert kw["policy_kwargs"]["net_arch"] == [256, 256]
    assert kw["learning_rate"] == 0.001
    assert "total_timesteps" not in kw


def test_from_dict_round_trip() -> None:
    p = DQNParams.from_dict({"net_arch": [8], "total_timesteps": 1000.0, "gamma": 0.5})
    assert p.net_arch == (8,)
    assert p.total_timesteps == 1000
    assert isinstance(p.total_timesteps, int)
    assert DQNParams.from_dict(p.to_dict()) == p


def test_from_dict_ignores_named_keys() -> None:
    assert DQNParams.from_dict({"seed": 3}, ignore={"seed"}) == DQNParams()


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"total_timesteps": 0}, "training.total_timesteps"),
        ({"total_timesteps": -5}, "training.total_timesteps"),
        ({"total_timesteps": MAX_TOTAL_TIMESTEPS + 1}, "training.total_timesteps"),
        ({"total_timesteps": 10.5}, "training.total_timesteps"),
        ({"total_timesteps": "many"}, "training.total_timesteps"),
        ({"learning_rate": 0}, "training.learning_rate"),
        ({"learning_rate": -1e-3}, "training.learning_rate"),
        ({"learning_rate": float("nan")}, "training.learning_rate"),
        ({"learning_rat": 0.1}, "training.learning_rat"),
        ({"seed": 1}, "training.seed"),
        ({"gamma": 1.5}, "training.gamma"),
        ({"batch_size": 0}, "training.batch_size"),
        ({"batch_size": 20_000}, "training.batch_size"),
        ({"exploration_final_eps": 2}, "training.exploration_final_eps"),
        ({"net_arch": "256"}, "training.net_arch"),
        ({"net_arch": []}, "training.net_arch"),
        ({"net_arch": [64, 0]}, "training.net_arch[1]"),
        ({"device": "cuda"}, "training.device"),
        ({"train_freq": True}, "training.train_freq"),
    ],
)
def test_bad_options_name_the_field(data: dict[str, object], field: str) -> None:
    with pytest.raises(InvalidOption) as exc:
        DQNParams.from_dict(data)
    assert exc.value.field == field


def test_not_an_object() -> None:
    with pytest.raises(InvalidOption) as exc:
        DQNParams.from_dict([1, 2])  # type: ignore[arg-type]
    assert exc.value.field == "training"
