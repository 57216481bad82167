"""Pydantic v2 models of the API's answers: every response has one, so that the OpenAPI
document types them and client generators can use them.

The services return plain JSON (the core's ``to_dict`` forms); these models only describe
it. They allow extra fields (``extra="allow"``), so that a field the core adds is passed
on, not dropped, until it is described here too. Units are in each description.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "BelowMarginOut",
    "CableAnswerOut",
    "CandidateOut",
    "ClearanceOut",
    "EvaluationOut",
    "FallbackOut",
    "FieldErrorOut",
    "GuideTrackingOut",
    "HealthOut",
    "JobErrorOut",
    "JobResultOut",
    "MapSummaryOut",
    "MetricsOut",
    "PlanOut",
    "PoseOut",
    "PosePathOut",
    "ProblemDetails",
    "ReadyChecksOut",
    "ReadyOut",
    "ReferenceAnswerBase",
    "ReferencePathOut",
    "RolloutOut",
    "TraceOut",
    "TraceStepOut",
    "TrackedMetricsOut",
    "TrainingParamsOut",
    "TrainingProgressOut",
    "TriedOut",
]

PointOut = Annotated[list[float], Field(min_length=2, max_length=2, description="[x, y] [m]")]
"""A point [m]."""

PathOut = list[PointOut]
"""A polyline, first point first [m]."""

HSignatureOut = list[int]
"""An h-signature: signed 1-based obstacle ids, in the order the rays are crossed."""


class _Out(BaseModel):
    model_config = ConfigDict(extra="allow")


# ---------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------


class FieldErrorOut(_Out):
    """One offending field of a request."""

    field: str = Field(
        description="dotted path of the field (problem.cable.nodes[3]), a header name "
        "(Content-Type, Idempotency-Key) or 'body'"
    )
    message: str = Field(description="what is wrong with it")


class ProblemDetails(_Out):
    """An error (RFC 9457 problem details, ``application/problem+json``)."""

    type: str = Field(description="the problem type, urn:tcfpp:problem:<slug>")
    title: str = Field(description="short summary of the problem type")
    status: int = Field(description="the HTTP status code")
    detail: str = Field(description="what went wrong in this request")
    instance: str | None = Field(default=None, description="the request path")
    errors: list[FieldErrorOut] | None = Field(
        default=None, description="for bad input: each offending field"
    )


# ---------------------------------------------------------------------------------------
# Maps
# ---------------------------------------------------------------------------------------


class MapSummaryOut(_Out):
    """A map in the list: a bundled problem (``name``, ``family``, ``scenario``,
    ``description``), or one of the caller's imported maps (``stored: true``, ``id``,
    ``name``, ``created_at``, ``obstacles``, ``frame_id``, ``source``)."""

    name: str = Field(description="the map's name, for GET /v1/maps/{name}")
    family: str | None = Field(
        default=None, description="dots, two-bars or complex (paper §6.2); bundled maps"
    )
    scenario: int | None = Field(
        default=None, description="1: cable unreeled from the base; 2: cable deployed"
    )
    description: str | None = Field(default=None, description="the layout in one sentence")
    stored: bool | None = Field(
        default=None, description="true for a map imported with POST /v1/maps"
    )
    id: str | None = Field(
        default=None, description="a stored map's id (m-...), for map_id and GET /v1/maps/{id}"
    )
    created_at: str | None = Field(default=None, description="when it was stored (ISO 8601, UTC)")
    obstacles: int | None = Field(default=None, description="number of obstacles")
    frame_id: str | None = Field(default=None, description="the map's frame")
    source: str | None = Field(
        default=None, description="the imported format (map_server, occupancy_grid, geojson)"
    )


# ---------------------------------------------------------------------------------------
# Reference paths
# ---------------------------------------------------------------------------------------


class CandidateOut(_Out):
    """One examined start→goal class (a row of Algorithm 2's loop), in order of length."""

    h_signature: HSignatureOut = Field(description="class of the start→goal path")
    length: float = Field(description="its shortest robot path's length [m]")
    cable_h_signature: HSignatureOut = Field(
        description="class of the cable at the goal: current cable's class ◇ h_signature"
    )
    required_cable_length: float | None = Field(
        description="taut length of that cable [m]; null when not computed"
    )
    feasible: bool = Field(description="required_cable_length < cable length")
    required_cable_length_at_least: float | None = Field(
        default=None,
        description="when required_cable_length is null for an infeasible candidate: a "
        "lower bound on it [m]",
    )


class CableAnswerOut(_Out):
    """The cable at the goal and now."""

    h_signature: HSignatureOut | None = Field(
        description="class of the cable at the goal when following the reference path"
    )
    required_length: float | None = Field(description="taut length of that cable [m]")
    length: float = Field(description="the cable's length L [m]")
    current_h_signature: HSignatureOut = Field(description="class of the current cable")
    current_taut_length: float | None = Field(
        description="taut length of the current cable [m]; null when its search ran out of budget"
    )
    remaining_length: float | None = Field(
        default=None, description="mission legs: cable left after the leg, L − required [m]"
    )


class PoseOut(_Out):
    """A pose of a path, in the map frame."""

    x: float = Field(description="[m]")
    y: float = Field(description="[m]")
    yaw: float = Field(
        description="heading [rad]: along the outgoing segment; the last the goal heading, if given"
    )


class PosePathOut(_Out):
    """A path as nav_msgs/Path: a frame and poses."""

    frame_id: str = Field(description="the map's frame")
    poses: list[PoseOut] = Field(description="the poses, start first")


class BelowMarginOut(_Out):
    """A segment of the reference path closer to an obstacle than radius + clearance."""

    segment: int = Field(description="index of the segment (0: start to second point)")
    clearance: float = Field(description="its clearance beyond the robot radius [m]")


class ClearanceOut(_Out):
    """How much room the reference path keeps."""

    kept: float | None = Field(
        default=None,
        description="the margin beyond the radius the path was drawn with [m] "
        "(robot.clearance, or less where the class has no room)",
    )
    below_margin: list[BelowMarginOut] = Field(
        default_factory=list, description="segments closer than radius + clearance"
    )


class ReferenceAnswerBase(_Out):
    """The fields of Algorithm 2's answer shared by a reference path and a mission leg."""

    feasible: bool = Field(description="a class was found whose taut cable is shorter than L")
    method: str = Field(description="the enumeration method used (default or yen)")
    frame_id: str | None = Field(default=None, description="the map's frame of every path")
    reference_path: PathOut | None = Field(
        description="the chosen path, start first, goal last [m]; null when infeasible"
    )
    path: PosePathOut | None = Field(
        default=None, description="the same path as poses (nav_msgs/Path style)"
    )
    clearance: ClearanceOut | None = Field(
        default=None, description="the room the reference path keeps"
    )
    length: float | None = Field(description="its length [m]")
    h_signature: HSignatureOut | None = Field(description="its class")
    cable: CableAnswerOut = Field(description="the cable at the goal and now")
    candidates: list[CandidateOut] = Field(description="every examined class")
    message: str | None = Field(description="the advice when infeasible")
    complete: bool = Field(
        description="the search covered every class within search_bound (false: a budget ran out)"
    )
    search_bound: float | None = Field(description="the enumeration's length bound [m]")
    proof: Literal["exhaustive", "bounded"] | None = Field(
        default=None,
        description="when infeasible: exhaustive (no class fits even a thin path) or "
        "bounded (see thin_only_classes)",
    )
    thin_only_classes: list[HSignatureOut] = Field(
        default_factory=list,
        description="classes feasible for a thin path with no robot path within search_bound",
    )


class ReferencePathOut(ReferenceAnswerBase):
    """The answer of Algorithm 2: whether the goal is reachable with this cable, and the
    reference path."""

    guide: PosePathOut | None = Field(
        default=None,
        description="the chosen class drawn with room to spare, as poses; the path to drive",
    )


# ---------------------------------------------------------------------------------------
# Evaluations
# ---------------------------------------------------------------------------------------


class TrackedMetricsOut(_Out):
    """The §6.2 metrics of a tracked path."""

    path_length: float = Field(description="L_path: length of the evaluated path [m]")
    n_co_per_min: float = Field(description="N_co: cable–obstacle contacts per minute (Eq. 8)")
    n_cr_per_min: float = Field(description="N_cr: cable–robot contacts per minute (Eq. 9)")
    time_s: float = Field(description="simulated tracking time [s]")
    cable_length_used: float = Field(description="largest deployed cable length [m]")
    tether_limit_events: int = Field(description="times the full cable length held the robot")
    steps: int = Field(description="simulation steps (Δt each)")
    n_co_steps: int = Field(description="steps with a cable–obstacle contact")
    n_cr_steps: int = Field(description="steps with a cable–robot contact")
    robot_obstacle_steps: int = Field(description="steps with the robot in an obstacle")
    out_of_map_steps: int = Field(description="steps with the robot outside the map")
    tracked_length: float = Field(description="distance driven by the robot centre [m]")
    final_pose: list[float] = Field(
        min_length=3, max_length=3, description="[x [m], y [m], θ [rad]] at the end"
    )
    turn_in_place_steps: int | None = Field(
        default=None, description="steps of the final turn in place to goal.theta (0: none)"
    )
    goal_heading_error: float | None = Field(
        default=None, description="|θ_final − goal.theta| in [0, π] [rad]; null: no heading"
    )


class MetricsOut(TrackedMetricsOut):
    """The §6.2 metrics and how tracking ended."""

    reached_goal: bool = Field(description="the robot reached the problem's goal")
    reached_path_end: bool = Field(description="the robot reached the path's last point")
    termination: Literal["goal", "path_end", "time_limit", "tether_limit"] = Field(
        description="why tracking stopped"
    )


class TraceStepOut(_Out):
    """One recorded step."""

    t: float = Field(description="simulated time [s]")
    pose: list[float] = Field(min_length=3, max_length=3, description="[x, y, θ] ([m], [rad])")
    cable: PathOut = Field(description="cable nodes, base first, attachment point last [m]")
    cable_obstacle: bool = Field(description="a cable–obstacle contact (Eq. 8)")
    cable_robot: bool = Field(description="a cable–robot contact (Eq. 9)")
    robot_obstacle: bool = Field(description="the robot overlaps an obstacle")
    out_of_map: bool = Field(description="the robot is outside the map")
    tether_limit: bool = Field(description="the full cable length holds the robot")


class TraceOut(_Out):
    """The per-step trace of a tracking run."""

    dt: float = Field(description="simulation step Δt [s]")
    robot_radius: float = Field(description="[m]")
    attach_offset: float = Field(description="cable attachment behind the centre [m]")
    link_length: float = Field(description="length of one cable link [m]")
    cable_length: float = Field(description="the cable's length L [m]")
    stride: int = Field(description="every stride-th step is recorded")
    steps: list[TraceStepOut] = Field(description="the initial state, then recorded steps")


class EvaluationOut(_Out):
    """A path tracked with pure pursuit (paper §6.2), and its metrics."""

    metrics: MetricsOut = Field(description="the §6.2 metrics")
    final_cable: PathOut = Field(description="cable nodes at the end, base first [m]")
    trace: TraceOut | None = Field(description="the per-step trace, if record_trace")


# ---------------------------------------------------------------------------------------
# Training jobs, plans and rollouts
# ---------------------------------------------------------------------------------------


class TrainingParamsOut(_Out):
    """The DQN settings of a job (paper Table 1 defaults for those not given)."""

    total_timesteps: int = Field(description="training budget [environment steps]")
    learning_rate: float = Field(description="Adam learning rate")
    gamma: float = Field(description="discount factor γ")
    buffer_size: int = Field(description="replay buffer size [transitions]")
    batch_size: int = Field(description="minibatch size [transitions]")
    target_update_interval: int = Field(description="target network update period [steps]")
    learning_starts: int = Field(description="steps before learning starts")
    exploration_fraction: float = Field(description="fraction of the budget ε decays over")
    exploration_initial_eps: float = Field(description="initial ε")
    exploration_final_eps: float = Field(description="final ε")
    net_arch: list[int] = Field(description="hidden layer widths of the Q-network")
    fourier_octaves: int | None = Field(
        default=None, description="Fourier-feature octaves of the observation (0: none)"
    )
    preset: str | None = Field(default=None, description="the preset the defaults came from")
    train_freq: int = Field(description="environment steps per gradient update round")
    gradient_steps: int = Field(description="gradient steps per round")
    max_grad_norm: float = Field(description="gradient clipping norm")
    torch_threads: int | None = Field(default=None, description="chosen by the worker")
    device: str | None = Field(default=None, description="chosen by the worker (cpu)")
    seed: int | None = Field(default=None, description="seed of everything")


class TrainingProgressOut(_Out):
    """Training progress (the worker writes it at least every 2 s)."""

    timesteps: int = Field(description="environment steps done")
    total_timesteps: int = Field(description="the budget [steps]")
    fraction: float = Field(description="timesteps / total_timesteps")
    episodes: int = Field(description="episodes finished")
    mean_episode_reward: float | None = Field(
        default=None, description="mean return of the recent episodes"
    )
    goal_reached_rate: float | None = Field(
        default=None, description="share of the recent episodes that reached the goal"
    )
    elapsed_s: float | None = Field(default=None, description="training time so far [s]")
    steps_per_s: float | None = Field(default=None, description="mean speed [steps/s]")
    eta_s: float | None = Field(default=None, description="estimated remaining time [s]")
    stage: str | None = Field(
        default=None,
        description="queued, reference, demonstrations, pretraining, training, evaluating, "
        "planning or done",
    )
    updated_at: float | None = Field(
        default=None, description="when the worker wrote it [Unix time, s]"
    )


class TriedOut(_Out):
    """A policy tried as the plan."""

    source: str = Field(description="final, or snapshot@N (the greedy snapshot at step N)")
    rollout_steps: int = Field(description="steps of its greedy rollout")
    rollout_end: str = Field(description="goal, collision or step_limit")
    tracking_reaches_goal: bool = Field(description="tracking its planned path reaches the goal")
    departure_shortcut_m: float = Field(
        default=0.0,
        description="the fast preset's departure shortcut: the arc length [m] along the "
        "rollout to which the path's start was joined straight because that removed contact "
        "steps; 0: the rollout's own start",
    )
    verdict: str = Field(description="chosen, or why not")


class FallbackOut(_Out):
    """What to drive instead when no policy's plan reaches the goal."""

    kind: str = Field(description="guide: the reference class drawn with room to spare")
    path: PathOut = Field(description="its waypoints [m]")
    reached_goal: bool = Field(description="tracking it reaches the goal")
    termination: str = Field(description="why its tracking stopped")
    metrics: TrackedMetricsOut = Field(description="its tracked metrics")


class GuideTrackingOut(_Out):
    """The guide tracked like the plan: what driving it without learning gives."""

    reached_goal: bool = Field(description="tracking the guide reaches the goal")
    metrics: TrackedMetricsOut = Field(description="its tracked metrics")
    plan_no_worse: bool = Field(
        description="the plan reaches the goal with N_co and N_cr at most the guide's"
    )


class PlanOut(_Out):
    """A learned plan: the planned path and what tracking it gives."""

    outcome: str = Field(description="whether tracking the planned path reaches the goal")
    summary: str = Field(description="one line for people: what the plan is worth")
    reached_goal: bool = Field(description="tracking the planned path reaches the goal")
    plan_source: str = Field(description="final, snapshot@N, or none (no plan reaches)")
    termination: str = Field(description="why tracking the planned path stopped")
    planned_path: PathOut = Field(description="the plan's waypoints, start first [m]")
    metrics: TrackedMetricsOut = Field(description="tracked metrics of planned_path")
    h_signature: HSignatureOut = Field(description="class of planned_path")
    advice: str | None = Field(description="what to do instead when the plan fails")
    fallback: FallbackOut | None = Field(description="set when reached_goal is false")
    tried: list[TriedOut] = Field(description="the policies tried, in order")
    reference_path: PathOut = Field(description="Algorithm 2's reference path [m]")
    reference_h_signature: HSignatureOut = Field(description="its class")
    training_path: PathOut = Field(description="the path the reward followed [m]")
    guide_path: PathOut = Field(description="the guide: the reference class with room [m]")
    guide_tracking: GuideTrackingOut | None = Field(
        default=None, description="the guide tracked the same way, for comparison"
    )
    training: TrainingProgressOut | None = Field(
        default=None, description="the last training progress (absent for a replay)"
    )


class JobResultOut(PlanOut):
    """A succeeded job's result: its plan and the stored policy."""

    policy_id: str = Field(description="the trained policy, at /v1/policies/{policy_id}")
    policy_sha256: str = Field(description="SHA-256 of the policy zip (hex)")
    policy_size_bytes: int = Field(description="size of the policy zip [bytes]")


class JobErrorOut(_Out):
    """Why a job failed."""

    type: str = Field(
        description="time_limit, a core error (InvalidProblem, ...), or the exception's name"
    )
    message: str = Field(description="what went wrong")
    field: str | None = Field(default=None, description="the offending field, if any")


class RolloutOut(PlanOut):
    """A stored policy replayed greedily: its plan."""

    policy_id: str = Field(description="the replayed policy")


# ---------------------------------------------------------------------------------------
# Operations
# ---------------------------------------------------------------------------------------


class HealthOut(_Out):
    """Liveness."""

    status: Literal["ok"] = Field(description="always ok while the process answers")


class ReadyChecksOut(_Out):
    """The readiness checks."""

    redis: bool = Field(description="Redis answered a ping")
    workers: int = Field(description="workers that answered a Celery ping")
    redis_error: str | None = Field(default=None, description="why Redis did not answer")
    workers_error: str | None = Field(default=None, description="why no worker answered")


class ReadyOut(_Out):
    """Readiness: Redis and at least one worker answer."""

    status: Literal["ready", "not ready"] = Field(description="the verdict")
    checks: ReadyChecksOut = Field(description="what was checked")
