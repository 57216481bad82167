"""Named training presets: ``fast`` (the default), ``table1`` and ``paper``.

* ``fast`` (beyond the paper; :mod:`tcfpp_core.learning.fast`): the guide controller's
  demonstrations in the replay buffer, DQfD pre-training, a [64, 64] network, at most
  40,000 steps with a check every 500 steps and early stopping, and of the plans that
  reach the goal the first no worse than the guide's contacts. A plan in seconds.
* ``table1``: the paper's Table 1 hyper-parameters and 300,000 steps, the reward g following
  the guide (the reference class drawn with room to spare, :mod:`~.guide`).
* ``paper``: Table 1 with the reward g following Algorithm 2's shortest path itself, as the
  paper trains (§4.3).

A request names a preset (``training.preset``) and may override any DQN hyper-parameter
of it (``training.<name>``); :func:`preset_params` builds the pipeline settings.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from tcfpp_core.exceptions import InvalidOption
from tcfpp_core.learning.params import DQNParams, FastParams
from tcfpp_core.learning.pipeline import PipelineParams

__all__ = ["DEFAULT_PRESET", "FAST_DQN", "PRESETS", "preset_params"]

FAST_DQN = DQNParams(
    learning_rate=1e-4,
    gamma=0.9,
    buffer_size=60_000,
    batch_size=64,
    total_timesteps=40_000,
    target_update_interval=250,
    learning_starts=0,
    exploration_fraction=0.15,
    exploration_initial_eps=0.1,
    exploration_final_eps=0.02,
    net_arch=(64, 64),
    fourier_octaves=6,
)
"""DQN of the fast preset: Table 1's γ, a [64, 64] network on six octaves of Fourier
features of the observation (:mod:`~.features`), at most 40,000 steps, a learning rate a
tenth of Table 1's (the policy is pre-trained; training only corrects it), little
exploration (the pre-trained policy already follows the guide; ε reaches its final value
at step 6,000), learning from the first step (the replay buffer starts full of
demonstrations) and a buffer large enough that none of them is overwritten.

Most runs stop early, long before the budget (:class:`~.params.FastParams`). The budget
was 20,000 steps with ε over 30 % of it and a check every 1,000 steps; every run that
ended no better than the guide had used all of it. The present settings keep the same ε
schedule step for step, so a run that has not passed its checks by step 20,000 goes on
as that run continued, and check twice as often, so that more of the policies trained
along the way are tried as plans."""

PRESETS: dict[str, PipelineParams] = {
    "fast": PipelineParams(
        dqn=FAST_DQN, eval_interval=0, fast=FastParams(), prefer_guide_contacts=True
    ),
    "table1": PipelineParams(),
    "paper": PipelineParams(reference="shortest"),
}
"""Preset name -> pipeline settings."""

DEFAULT_PRESET = "fast"
"""The preset of a request that names none."""


def preset_params(
    name: str = DEFAULT_PRESET,
    overrides: Mapping[str, Any] | None = None,
    *,
    ignore: tuple[str, ...] = (),
) -> PipelineParams:
    """The settings of preset ``name`` with DQN hyper-parameters ``overrides``.

    Raises:
        InvalidOption: an unknown preset (field ``training.preset``) or a bad override
            (``training.<name>``).
    """
    if not isinstance(name, str) or name not in PRESETS:
        raise InvalidOption(f"must be one of {sorted(PRESETS)}", "training.preset")
    base = PRESETS[name]
    if not overrides:
        return base
    dqn = DQNParams.from_dict(overrides, ignore=ignore, base=base.dqn)

    return replace(base, dqn=dqn)
