"""Settings shared by the service's edges (API and worker), read from ``TCFPP_*`` variables.

Each edge has its own pydantic-settings class that extends :class:`ServiceSettings`
(``api.settings.ApiSettings``, ``worker.settings.WorkerSettings``). Nothing here holds a
secret by default: API keys are only ever read from the environment.
"""

from __future__ import annotations

import math

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from tcfpp_core.learning.params import MAX_TOTAL_TIMESTEPS
from tcfpp_core.problem import MAX_OBSTACLES

__all__ = ["ServiceSettings"]


class ServiceSettings(BaseSettings):
    """What the API and the workers must agree on: where Redis is, key names, limits."""

    model_config = SettingsConfigDict(env_prefix="TCFPP_", extra="ignore", frozen=True)

    redis_url: str | None = Field(
        default=None,
        description="Redis URL for the stores and the Celery broker, e.g. "
        "redis://redis:6379/0. Unset: `tcfpp serve` starts a private Redis.",
    )
    key_prefix: str = Field(
        default="tcfpp:",
        description="Prefix of every Redis key written by the service and by Celery/kombu.",
    )
    queue: str = Field(default="training", description="Celery queue of training jobs.")
    job_retention_s: int = Field(
        default=7 * 24 * 3600, ge=60, description="Lifetime of a finished job record [s]."
    )
    policy_retention_s: int = Field(
        default=30 * 24 * 3600, ge=60, description="Lifetime of a stored policy [s]."
    )
    mission_retention_s: int = Field(
        default=30 * 24 * 3600,
        ge=60,
        description="Lifetime of a mission after its last change [s].",
    )
    map_retention_s: int = Field(
        default=30 * 24 * 3600,
        ge=60,
        description="Lifetime of a stored map (POST /v1/maps) after its last post [s].",
    )
    max_obstacles: int = Field(
        default=MAX_OBSTACLES, ge=1, le=MAX_OBSTACLES, description="Most obstacles in a map."
    )
    max_timesteps: int = Field(
        default=1_000_000,
        ge=1,
        le=MAX_TOTAL_TIMESTEPS,
        description="Largest training budget accepted [environment steps].",
    )
    max_buffer_size: int = Field(
        default=1_000_000, ge=1, description="Largest DQN replay buffer accepted [transitions]."
    )
    max_net_width: int = Field(
        default=1024, ge=1, description="Widest Q-network hidden layer accepted [units]."
    )
    max_network_params: int = Field(
        default=300_000,
        ge=1,
        description="Largest Q-network accepted, counted as trainable parameters (weights "
        "and biases) [1]; the paper's two layers of 256 have 67,587.",
    )
    max_batch_size: int = Field(
        default=1024, ge=1, description="Largest DQN mini-batch accepted [transitions]."
    )
    max_gradient_steps: int = Field(
        default=64, ge=1, description="Most gradient steps per DQN update accepted [1]."
    )
    max_gradient_updates: int = Field(
        default=2_000_000,
        ge=1,
        description="Most gradient steps in a whole training run accepted: "
        "ceil((total_timesteps - learning_starts) / train_freq) * gradient_steps [1].",
    )
    policy_quota_bytes: int = Field(
        default=256 * 1024 * 1024,
        ge=0,
        description="Bytes of stored policies a tenant may hold (until they expire or are "
        "deleted); a job that would exceed it gets 507 [bytes].",
    )
    checkpoint_interval_s: float = Field(
        default=30.0,
        ge=0,
        description="Wall time between training checkpoints saved to Redis, from which a "
        "redelivered or handed-back job resumes; 0 turns checkpoints off [s].",
    )
    max_checkpoint_bytes: int = Field(
        default=64 * 1024 * 1024,
        ge=0,
        description="Largest checkpoint kept (model, and replay buffer when it fits) [bytes].",
    )
    redis_socket_timeout_s: float = Field(
        default=2.5,
        gt=0,
        le=30,
        description="Timeout of every Redis call of the API, workers and stores [s].",
    )
    max_path_points: int = Field(
        default=10_000, ge=2, description="Most points in a path sent to /v1/evaluations."
    )
    min_training_rate: float = Field(
        default=100.0,
        gt=0,
        description="Slowest training speed planned for [steps/s]; sets the job time limit.",
    )
    job_overhead_s: float = Field(
        default=300.0,
        gt=0,
        description="Time allowed on top of training for set-up, rollout and storing [s].",
    )
    max_redeliveries: int = Field(
        default=2,
        ge=0,
        description="Times a job may be restarted after its worker was lost; then it fails.",
    )
    heartbeat_interval_s: float = Field(
        default=2.0, gt=0, description="Period of a running job's heartbeat [s]."
    )
    lease_timeout_s: float = Field(
        default=60.0,
        gt=0,
        description="A running job whose heartbeat is older than this is taken as lost [s].",
    )
    visibility_timeout_s: float | None = Field(
        default=None,
        gt=0,
        description="kombu visibility timeout [s]. Unset: derived from max_timesteps "
        "(above the longest allowed training).",
    )

    def job_time_limit_s(self, total_timesteps: int) -> float:
        """Soft time limit of one training job [s]: budget at the slowest rate, plus overhead."""
        return total_timesteps / self.min_training_rate + self.job_overhead_s

    @property
    def effective_visibility_timeout_s(self) -> float:
        """Visibility timeout [s]: by default above the hard limit of the longest training.

        A message not acknowledged within this time is handed to another worker; with
        ``task_acks_late`` a message is only acknowledged at the end of the task, so the
        timeout must exceed the longest task or a running job would be delivered twice.
        """
        if self.visibility_timeout_s is not None:
            return self.visibility_timeout_s
        longest = self.job_time_limit_s(self.max_timesteps) + self.hard_limit_margin_s
        return float(math.ceil(longest * 1.1 + 60.0))

    @property
    def hard_limit_margin_s(self) -> float:
        """Seconds between a job's soft time limit and its hard one (the child is killed)."""
        return 60.0
