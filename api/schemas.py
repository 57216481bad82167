"""Pydantic v2 schemas of the HTTP edge: they check shapes, and document them in OpenAPI.

Meaning is checked by the core (``problem_from_dict``, ``DQNParams.from_dict``), which
names the offending field; these models only make sure the JSON has the right form.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

__all__ = [
    "CableIn",
    "EvaluationIn",
    "LegIn",
    "MapIn",
    "MissionIn",
    "MissionOut",
    "PlannerIn",
    "PolicyOut",
    "ProblemIn",
    "ProgressIn",
    "RolloutIn",
    "TrainingIn",
    "TrainingJobIn",
    "TrainingJobList",
    "TrainingJobOut",
]

# Strict scalars: "15" or true where a number is expected is an error (422 naming the
# field), not coerced; an integer is a number. A client generated from the OpenAPI
# schema expects exactly this.
Num = Annotated[float, Strict()]
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]

PointIn = tuple[Num, Num]


class _In(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class RectangleIn(_In):
    """An axis-aligned rectangle [m]."""

    type: Literal["rectangle"]
    min: PointIn
    max: PointIn


class PolygonIn(_In):
    """A simple polygon [m], vertices in either orientation."""

    type: Literal["polygon"]
    vertices: list[PointIn] = Field(min_length=3, max_length=256)


ObstacleIn = Annotated[RectangleIn | PolygonIn, Field(discriminator="type")]


class MapIn(_In):
    """The world ``[0, width] x [0, height]`` [m]; obstacle k is the k-th entry (1-based)."""

    width: Num = Field(gt=0)
    height: Num = Field(gt=0)
    obstacles: list[ObstacleIn] = Field(default_factory=list)


class RobotIn(_In):
    """The robot disc."""

    radius: Num = Field(default=0.5, gt=0, description="[m], paper §5.3: 0.5")


class PoseIn(_In):
    """A pose: position [m] and heading [rad]."""

    x: Num
    y: Num
    theta: Num | None = None


class CableIn(_In):
    """The cable: base [m], length [m], and the deployed cable (Scenario 2) if any."""

    base: PointIn
    length: Num = Field(gt=0)
    nodes: list[PointIn] | None = Field(default=None, max_length=5000)


class ProblemIn(_In):
    """A planning problem (the body of ``POST /v1/reference-paths``)."""

    map: MapIn
    robot: RobotIn | None = None
    start: PoseIn
    goal: PoseIn
    cable: CableIn
    name: str | None = Field(default=None, max_length=200)
    description: str | None = Field(default=None, max_length=2000)

    def to_core(self) -> dict[str, Any]:
        """The decoded-JSON form the core validates."""
        return self.model_dump(mode="json", exclude_none=True)


class EvaluationIn(_In):
    """A problem and a path to track."""

    problem: ProblemIn
    path: list[PointIn] = Field(min_length=2, max_length=10_000)
    record_trace: Bool = False


class TrainingIn(_In):
    """DQN options (paper Table 1 defaults; every field optional)."""

    total_timesteps: Int | None = Field(default=None, description="[steps], default 300000")
    seed: Int | None = Field(default=None, description="seeds everything; default 0")
    learning_rate: Num | None = None
    gamma: Num | None = None
    buffer_size: Int | None = None
    batch_size: Int | None = None
    target_update_interval: Int | None = None
    learning_starts: Int | None = None
    exploration_fraction: Num | None = None
    exploration_initial_eps: Num | None = None
    exploration_final_eps: Num | None = None
    net_arch: list[Int] | None = Field(default=None, max_length=8)
    train_freq: Int | None = None
    gradient_steps: Int | None = None
    max_grad_norm: Num | None = None


class TrainingJobIn(_In):
    """The body of ``POST /v1/training-jobs``."""

    problem: ProblemIn
    training: TrainingIn = Field(default_factory=TrainingIn)

    def to_core(self) -> dict[str, Any]:
        """Decoded JSON, unset options left out (so defaults apply)."""
        return {
            "problem": self.problem.to_core(),
            "training": self.training.model_dump(mode="json", exclude_none=True),
        }


class RolloutIn(_In):
    """Replay options; without a problem the policy replays the one it was trained on."""

    problem: ProblemIn | None = None


class PlannerIn(_In):
    """Algorithm 2's method and budgets for every leg of a mission (``HomotopyParams``)."""

    method: Literal["default", "yen"] | None = None
    k: Int | None = Field(default=None, ge=1, le=500, description="Yen's k (method yen)")
    grid_resolution: Num | None = Field(default=None, description="[m], method yen")
    quad_segs: Int | None = None
    bound_margin: Num | None = Field(default=None, description="[m]")
    max_expansions: Int | None = Field(default=None, ge=1, le=100_000)
    max_candidates: Int | None = Field(default=None, ge=1, le=500)


class MissionIn(_In):
    """The body of ``POST /v1/missions``: a map (inline), a robot, a cable and a start."""

    map: MapIn | None = None
    map_id: str | None = Field(default=None, max_length=200, description="a stored map")
    robot: RobotIn | None = None
    cable: CableIn
    start: PoseIn
    planner: PlannerIn | None = None
    name: str | None = Field(default=None, max_length=200)
    description: str | None = Field(default=None, max_length=2000)

    def to_core(self) -> dict[str, Any]:
        """The decoded-JSON form the core validates."""
        return self.model_dump(mode="json", exclude_none=True)


class GoalIn(_In):
    """A goal position [m]."""

    x: Num
    y: Num


class LegIn(_In):
    """The body of ``POST /v1/missions/{id}/legs``."""

    goal: GoalIn
    h_signature: list[Int] | None = Field(
        default=None,
        max_length=200,
        description="the leg's class (e.g. an unwinding advice's); default: Algorithm 2's",
    )
    train: TrainingIn | None = Field(
        default=None, description="also submit a training job for the leg"
    )

    def to_core(self) -> dict[str, Any]:
        """Decoded JSON, unset options left out."""
        return self.model_dump(mode="json", exclude_none=True)


class ProgressIn(_In):
    """The body of ``POST /v1/missions/{id}/progress``."""

    poses: list[tuple[Num, Num, Num]] | None = Field(
        default=None,
        min_length=1,
        max_length=20_000,
        description="driven poses [x, y, theta] ([m], [m], [rad]), from the robot's pose on",
    )
    measured_cable: list[PointIn] | None = Field(
        default=None, min_length=2, max_length=5000, description="base first, robot last [m]"
    )
    done: Bool = Field(default=True, description="the report ends its leg")
    planned: Bool = Field(
        default=False, description="instead of poses: the robot drove the open leg's plan"
    )

    def to_core(self) -> dict[str, Any]:
        """Decoded JSON, unset fields left out."""
        return self.model_dump(mode="json", exclude_none=True)


class _Out(BaseModel):
    model_config = ConfigDict(extra="allow")


class ProgressOut(_Out):
    """Training progress (the worker writes it at least every 2 s)."""

    timesteps: int
    total_timesteps: int
    fraction: float
    episodes: int
    mean_episode_reward: float | None = None
    goal_reached_rate: float | None = None
    eta_s: float | None = None
    stage: str | None = Field(
        default=None,
        description="queued, reference, training, planning or done",
    )


class TrainingJobOut(_Out):
    """A training job."""

    id: str
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"]
    created_at: str
    updated_at: str
    started_at: str | None
    finished_at: str | None
    attempts: int
    redeliveries: int
    cancel_requested: bool
    training: dict[str, Any]
    progress: ProgressOut
    reference_path: dict[str, Any] | None
    result: dict[str, Any] | None
    error: dict[str, Any] | None
    links: dict[str, str]


class TrainingJobList(_Out):
    """A page of jobs, newest first."""

    items: list[TrainingJobOut]
    next_page_token: str | None


class PolicyOut(_Out):
    """A stored policy (the zip is at ``links.download``)."""

    id: str
    job_id: str
    sha256: str
    size_bytes: int
    created_at: str
    links: dict[str, str]


class MissionOut(_Out):
    """A mission: its legs, every state, and the cable over time."""

    id: str
    version: int
    created_at: str
    updated_at: str
    state: dict[str, Any]
    open_leg: int | None
    legs: list[dict[str, Any]]
    history: list[dict[str, Any]]
    links: dict[str, str]
