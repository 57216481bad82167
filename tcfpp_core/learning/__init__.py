"""TCFPP learning: DQN training (paper §4.3, §6.1) and the planned path of a policy.

Importing this package does not import torch or stable-baselines3; they load on the first
training or rollout.
"""

from __future__ import annotations

from tcfpp_core.learning.params import MAX_TOTAL_TIMESTEPS, DQNParams
from tcfpp_core.learning.rollout import PlannedPath, plan_with_model, plan_with_policy
from tcfpp_core.learning.train import (
    TrainingOutcome,
    TrainingProgress,
    problem_hash,
    read_policy_metadata,
    train_policy,
)

__all__ = [
    "MAX_TOTAL_TIMESTEPS",
    "DQNParams",
    "PlannedPath",
    "TrainingOutcome",
    "TrainingProgress",
    "plan_with_model",
    "plan_with_policy",
    "problem_hash",
    "read_policy_metadata",
    "train_policy",
]
