"""TCFPP learning: DQN training (paper §4.3, §6.1) and the planned path of a policy.

:mod:`tcfpp_core.learning.pipeline` is the use case (train and plan, replay a policy);
:mod:`~tcfpp_core.learning.train`, :mod:`~tcfpp_core.learning.rollout`,
:mod:`~tcfpp_core.learning.guide` and :mod:`~tcfpp_core.learning.callbacks` are its parts.

Importing this package does not import torch or stable-baselines3; they load on the first
training or rollout.
"""

from __future__ import annotations

from tcfpp_core.learning.params import MAX_TOTAL_TIMESTEPS, DQNParams
from tcfpp_core.learning.pipeline import (
    PipelineParams,
    PlanResult,
    TrainingStopped,
    replay_policy,
    train_and_plan,
)
from tcfpp_core.learning.train import TrainingProgress, problem_hash, read_policy_metadata

__all__ = [
    "MAX_TOTAL_TIMESTEPS",
    "DQNParams",
    "PipelineParams",
    "PlanResult",
    "TrainingProgress",
    "TrainingStopped",
    "problem_hash",
    "read_policy_metadata",
    "replay_policy",
    "train_and_plan",
]
