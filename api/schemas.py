"""Pydantic v2 schemas of the HTTP edge: they check shapes, and document them in OpenAPI.

Meaning is checked by the core (``problem_from_dict``, ``DQNParams.from_dict``), which
names the offending field; these models only make sure the JSON has the right form.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, Strict

from api.responses import (
    JobErrorOut,
    JobResultOut,
    ReferenceAnswerBase,
    ReferencePathOut,
    TrainingParamsOut,
    TrainingProgressOut,
)
from tcfpp_core.problem import LINK_LENGTH_RANGE

__all__ = [
    "JOB_EVENTS",
    "AdviceOut",
    "CableIn",
    "CableStateOut",
    "EvaluationIn",
    "HistoryRowOut",
    "JobGoneEventOut",
    "JobStateEventOut",
    "LegAnswerOut",
    "LegIn",
    "LegJobOut",
    "LegOut",
    "LegPlanOut",
    "MapIn",
    "MissionIn",
    "MissionOut",
    "MissionStateOut",
    "PlannerIn",
    "PlannerOut",
    "PolicyOut",
    "ProblemIn",
    "ProblemOut",
    "ProgressIn",
    "ReportOut",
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

    type: Literal["rectangle"] = Field(description="the obstacle's shape")
    min: PointIn = Field(description="lower-left corner [x, y] [m]")
    max: PointIn = Field(description="upper-right corner [x, y] [m]")


class PolygonIn(_In):
    """A simple polygon [m], vertices in either orientation."""

    type: Literal["polygon"] = Field(description="the obstacle's shape")
    vertices: list[PointIn] = Field(
        min_length=3, max_length=256, description="the vertices [x, y] [m], not repeated"
    )


ObstacleIn = Annotated[RectangleIn | PolygonIn, Field(discriminator="type")]


class FrameIn(_In):
    """Where the grid frame lies in the map frame (a map_server YAML's ``origin``)."""

    frame_id: str = Field(
        default="map", min_length=1, max_length=200, description="the map frame's name"
    )
    origin: list[Num] = Field(
        default_factory=lambda: [0.0, 0.0, 0.0],
        min_length=2,
        max_length=3,
        description="[x, y, yaw] [m, m, rad]",
    )


class MapIn(_In):
    """The world ``[0, width] x [0, height]`` [m]; obstacle k is the k-th entry (1-based).

    ``boundary`` (the free space's outer wall) and ``frame`` come from an imported map
    (``POST /v1/maps``, ``docs/real-maps.md``)."""

    width: Num = Field(gt=0, description="world width [m]")
    height: Num = Field(gt=0, description="world height [m]")
    obstacles: list[ObstacleIn] = Field(
        default_factory=list, description="the obstacles; obstacle k is the k-th (1-based)"
    )
    boundary: list[PointIn] | None = Field(
        default=None,
        min_length=3,
        max_length=4096,
        description="the free space's outer wall, a simple polygon [m] (grid frame); "
        "omitted: the world rectangle",
    )
    frame: FrameIn | None = Field(
        default=None, description="where the grid frame lies in the map frame (origin)"
    )


class RobotIn(_In):
    """The robot disc."""

    radius: Num = Field(default=0.5, gt=0, description="robot radius [m], paper §5.3: 0.5")
    clearance: Num | None = Field(
        default=None, ge=0, le=10, description="safety margin beyond the radius [m], default 0.1"
    )


class PoseIn(_In):
    """A pose: position [m] and heading [rad]."""

    x: Num = Field(description="[m]")
    y: Num = Field(description="[m]")
    theta: Num | None = Field(default=None, description="heading [rad] from +x; default 0")


class CableIn(_In):
    """The cable: base [m], length [m], the deployed cable (Scenario 2) if any, and the
    length of its simulated links if not the simulator's."""

    base: PointIn = Field(description="where the cable is fixed [x, y] [m]")
    length: Num = Field(gt=0, description="total cable length L [m]")
    nodes: list[PointIn] | None = Field(
        default=None,
        max_length=5000,
        description="Scenario 2: the deployed cable, base first, robot last [m]; omitted: "
        "Scenario 1 (straight from the base)",
    )
    link_length: Num | None = Field(
        default=None,
        ge=LINK_LENGTH_RANGE[0],
        le=LINK_LENGTH_RANGE[1],
        description="length ℓ [m] of one link of the cable as it is simulated (training, "
        "tracking, a mission's driven legs), 0.01-5; omitted: the simulator's 0.2 m (the "
        "paper's Eq. 6-7 use unit links, 1 m)",
    )


class ProblemIn(_In):
    """A planning problem (the body of ``POST /v1/reference-paths``): ``map`` inline, or
    ``map_id`` naming a map stored with ``POST /v1/maps``."""

    map: MapIn | None = Field(
        default=None, description="the world and its obstacles (or give map_id)"
    )
    map_id: str | None = Field(
        default=None,
        min_length=1,
        max_length=100,
        description="a map stored with POST /v1/maps, in place of map",
    )
    robot: RobotIn | None = Field(default=None, description="the robot; default radius 0.5 m")
    start: PoseIn = Field(description="the robot's start pose")
    goal: PoseIn = Field(description="the goal (theta: goal heading, optional)")
    cable: CableIn = Field(description="the cable")
    name: str | None = Field(default=None, max_length=200, description="a name for people")
    description: str | None = Field(
        default=None, max_length=2000, description="a description for people"
    )

    def to_core(self) -> dict[str, Any]:
        """The decoded-JSON form the core validates."""
        return self.model_dump(mode="json", exclude_none=True)


class ProblemOut(ProblemIn):
    """A planning problem, as stored or bundled."""

    model_config = ConfigDict(extra="allow")


class ImportedObstacleOut(BaseModel):
    """One obstacle of an imported map."""

    id: int = Field(description="its id: its 1-based index in map.obstacles, stable")
    area: float = Field(description="its area [m^2]")
    anchor: list[float] = Field(description="its h-signature anchor [x, y] (map frame) [m]")


class MapSourceOut(BaseModel):
    """What a map was imported from, and how."""

    model_config = ConfigDict(extra="allow")

    format: str = Field(description="map_server, occupancy_grid or geojson")
    image: str | None = Field(default=None, description="map_server: the image file named")
    resolution: float | None = Field(default=None, description="grid cell size [m]")
    origin: list[float] | None = Field(default=None, description="[x, y, yaw] [m, m, rad]")
    negate: int | None = Field(default=None, description="map_server: negate")
    occupied_thresh: float | None = Field(default=None, description="map_server threshold")
    free_thresh: float | None = Field(default=None, description="map_server threshold")
    mode: str | None = Field(default=None, description="map_server: trinary, scale or raw")
    cells: list[int] | None = Field(default=None, description="[width, height] [cells]")
    blocked_cells: int | None = Field(default=None, description="cells counted blocked")
    unknown_cells: int | None = Field(default=None, description="cells of unknown occupancy")
    free_region_cells: int | None = Field(default=None, description="cells of the free region")
    dropped_obstacles: int | None = Field(default=None, description="blobs under the min area")
    simplify_tolerance: float | None = Field(default=None, description="[m]")
    unknown_is_free: bool | None = Field(default=None, description="unknown cells taken as free")
    features: int | None = Field(default=None, description="geojson: features read")


class StoredMapOut(BaseModel):
    """An imported map, stored for the caller (``map_id`` in a problem names it)."""

    id: str = Field(description="the map's id (m-..., content-addressed)")
    name: str = Field(description="the name it was imported under")
    created_at: str = Field(description="when it was stored (ISO 8601, UTC)")
    created: bool | None = Field(
        default=None, description="POST only: false when the same map was stored already"
    )
    frame_id: str = Field(description="the map frame's name")
    map: MapIn = Field(description="the imported map, ready for a problem's map")
    obstacles: list[ImportedObstacleOut] = Field(description="the obstacles with their anchors")
    source: MapSourceOut = Field(description="what it was imported from")


class EvaluationIn(_In):
    """A problem and a path to track."""

    problem: ProblemIn = Field(description="the problem (map, robot, start pose, cable)")
    path: list[PointIn] = Field(
        min_length=2, max_length=10_000, description="waypoints [x, y] to track, inside the map [m]"
    )
    record_trace: Bool = Field(default=False, description="also return the per-step trace")


class TrainingIn(_In):
    """A training preset and DQN options overriding it (every field optional)."""

    preset: Literal["fast", "table1", "paper"] | None = Field(
        default=None,
        description="fast (default: demonstrations, pre-training, early stop; a plan in "
        "seconds), table1 (Table 1, 300000 steps, reward g on the guide) or paper (Table 1, "
        "reward g on Algorithm 2's shortest path)",
    )
    total_timesteps: Int | None = Field(
        default=None,
        description="training budget [environment steps]; default the preset's "
        "(fast 40000, else 300000)",
    )
    seed: Int | None = Field(default=None, description="seeds everything; default 0")
    learning_rate: Num | None = Field(default=None, description="Adam learning rate; 1e-3")
    gamma: Num | None = Field(default=None, description="discount factor γ; 0.9")
    buffer_size: Int | None = Field(
        default=None, description="replay buffer size [transitions]; 10000"
    )
    batch_size: Int | None = Field(default=None, description="minibatch size; 32")
    target_update_interval: Int | None = Field(
        default=None, description="target network update period [steps]; 30"
    )
    learning_starts: Int | None = Field(
        default=None, description="steps before learning starts; 5000"
    )
    exploration_fraction: Num | None = Field(
        default=None, description="fraction of the budget ε decays over; 0.6"
    )
    exploration_initial_eps: Num | None = Field(default=None, description="initial ε; 0.9")
    exploration_final_eps: Num | None = Field(default=None, description="final ε; 0.05")
    net_arch: list[Int] | None = Field(
        default=None, max_length=8, description="hidden layer widths; [256, 256]"
    )
    fourier_octaves: Int | None = Field(
        default=None, description="Fourier-feature octaves of the observation (fast: 6)"
    )
    train_freq: Int | None = Field(
        default=None, description="environment steps per gradient update round; 4"
    )
    gradient_steps: Int | None = Field(default=None, description="gradient steps per round; 1")
    max_grad_norm: Num | None = Field(default=None, description="gradient clipping norm; 10")


class TrainingJobIn(_In):
    """The body of ``POST /v1/training-jobs``."""

    problem: ProblemIn = Field(description="the problem to learn a path for")
    training: TrainingIn = Field(
        default_factory=TrainingIn, description="DQN options (Table 1 defaults)"
    )

    def to_core(self) -> dict[str, Any]:
        """Decoded JSON, unset options left out (so defaults apply)."""
        return {
            "problem": self.problem.to_core(),
            "training": self.training.model_dump(mode="json", exclude_none=True),
        }


class RolloutIn(_In):
    """Replay options; without a problem the policy replays the one it was trained on."""

    problem: ProblemIn | None = Field(
        default=None, description="the problem to replay; default: the policy's own"
    )


class PlannerIn(_In):
    """Algorithm 2's method and budgets for every leg of a mission (``HomotopyParams``)."""

    method: Literal["default", "yen"] | None = Field(
        default=None, description="enumeration method; yen only where TCFPP_ALLOW_YEN is on"
    )
    k: Int | None = Field(default=None, ge=1, le=500, description="Yen's k (method yen)")
    grid_resolution: Num | None = Field(default=None, description="grid resolution [m], method yen")
    quad_segs: Int | None = Field(
        default=None, description="segments per quarter circle of the inflated obstacles"
    )
    bound_margin: Num | None = Field(
        default=None, description="slack added to the enumeration's length bound [m]"
    )
    max_expansions: Int | None = Field(
        default=None, ge=1, le=100_000, description="search budget [expanded states]"
    )
    max_candidates: Int | None = Field(
        default=None, ge=1, le=500, description="most classes examined"
    )


class MissionIn(_In):
    """The body of ``POST /v1/missions``: a map (inline), a robot, a cable and a start."""

    map: MapIn | None = Field(default=None, description="the map, inline")
    map_id: str | None = Field(default=None, max_length=200, description="a stored map")
    robot: RobotIn | None = Field(default=None, description="the robot; default radius 0.5 m")
    cable: CableIn = Field(description="the cable at the start")
    start: PoseIn = Field(description="the robot's start pose")
    planner: PlannerIn | None = Field(
        default=None, description="Algorithm 2's method and budgets for every leg"
    )
    name: str | None = Field(default=None, max_length=200, description="a name for people")
    description: str | None = Field(
        default=None, max_length=2000, description="a description for people"
    )

    def to_core(self) -> dict[str, Any]:
        """The decoded-JSON form the core validates."""
        return self.model_dump(mode="json", exclude_none=True)


class GoalIn(_In):
    """A goal position [m]."""

    x: Num = Field(description="[m]")
    y: Num = Field(description="[m]")


class LegIn(_In):
    """The body of ``POST /v1/missions/{id}/legs``."""

    goal: GoalIn = Field(description="the leg's goal")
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


# ---------------------------------------------------------------------------------------
# Answers that name the inputs above (the others are in api.responses)
# ---------------------------------------------------------------------------------------


class _Out(BaseModel):
    model_config = ConfigDict(extra="allow")


class TrainingJobOut(_Out):
    """A training job."""

    id: str = Field(description="the job's id (job_<32 hex>)")
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"] = Field(
        description="its state"
    )
    created_at: str = Field(description="when it was submitted (ISO 8601, UTC)")
    updated_at: str = Field(description="its last state change (ISO 8601, UTC)")
    started_at: str | None = Field(description="when its first attempt began")
    finished_at: str | None = Field(description="when it ended")
    attempts: int = Field(description="attempts begun (a worker lost mid-run adds one)")
    redeliveries: int = Field(description="times its message was delivered again")
    handbacks: int | None = Field(
        default=None,
        description="times a stopping worker gave it back to the queue (not counted as attempts)",
    )
    cancel_requested: bool = Field(description="a cancel was asked for")
    heartbeat_at: str | None = Field(
        default=None, description="the running attempt's last heartbeat (ISO 8601, UTC)"
    )
    time_limit_s: float | None = Field(default=None, description="its time limit [s]")
    training: TrainingParamsOut = Field(description="the DQN settings it trains with")
    progress: TrainingProgressOut = Field(description="training progress")
    reference_path: ReferencePathOut | None = Field(
        description="Algorithm 2's answer for its problem, planned at submission"
    )
    result: JobResultOut | None = Field(description="once succeeded: the plan and policy")
    error: JobErrorOut | None = Field(description="once failed: why")
    problem: ProblemOut | None = Field(
        default=None, description="the submitted problem (on GET of one job)"
    )
    links: dict[str, str] = Field(
        description="self; once succeeded: policy and policy_download (URL paths)"
    )


class JobStateEventOut(_Out):
    """The data of a ``state`` event: the job's state, sent on every change of it."""

    id: str = Field(description="the job's id (job_<32 hex>)")
    status: Literal["queued", "running", "succeeded", "failed", "cancelled"] = Field(
        description="its new state"
    )
    attempts: int = Field(description="attempts begun")
    cancel_requested: bool = Field(description="a cancel was asked for")


class JobGoneEventOut(_Out):
    """The data of a ``gone`` event: the job's record expired; the stream ends."""

    id: str = Field(description="the job's id")
    detail: str = Field(description="what happened")


JOB_EVENTS: dict[str, type[BaseModel]] = {
    "state": JobStateEventOut,
    "progress": TrainingProgressOut,
    "result": TrainingJobOut,
    "gone": JobGoneEventOut,
}
"""The events of ``GET /v1/training-jobs/{id}/events``, by name, and the model of each
one's JSON ``data``."""


class TrainingJobList(_Out):
    """A page of jobs, newest first."""

    items: list[TrainingJobOut] = Field(description="the jobs of this page")
    next_page_token: str | None = Field(
        description="pass it as page_token for the next page; null on the last"
    )


class PolicyOut(_Out):
    """A stored policy (the zip is at ``links.download``)."""

    id: str = Field(description="the policy's id")
    job_id: str = Field(description="the training job that made it")
    sha256: str = Field(description="SHA-256 of the zip (hex)")
    size_bytes: int = Field(description="size of the zip [bytes]")
    created_at: str = Field(description="when it was stored (ISO 8601, UTC)")
    format: str | None = Field(default=None, description="the metadata format")
    algorithm: str | None = Field(default=None, description="DQN")
    problem_hash: str | None = Field(default=None, description="hash of its problem")
    training: TrainingParamsOut | None = Field(
        default=None, description="the DQN settings it was trained with"
    )
    seed: int | None = Field(default=None, description="its seed")
    timesteps: int | None = Field(default=None, description="steps it was trained for")
    reference_path: list[list[float]] | None = Field(
        default=None, description="the reference path it followed [m]"
    )
    versions: dict[str, str] | None = Field(
        default=None, description="package versions it was trained with"
    )
    links: dict[str, str] = Field(description="self, download, rollout, job (URL paths)")


class PolicyList(_Out):
    """A page of stored policies, newest first."""

    items: list[PolicyOut] = Field(description="the policies of this page")
    next_page_token: str | None = Field(
        description="pass it as page_token for the next page; null on the last"
    )


class AdviceOut(_Out):
    """What to do when a leg is refused: a via-point that unwinds the cable, or the nearest
    reachable point."""

    kind: str = Field(description="via_point, nearest_reachable, or none")
    message: str = Field(description="the advice for people")
    cable_length: float = Field(description="the cable's length L [m]")
    min_required_length: float | None = Field(
        description="the least cable length any examined class needs [m]"
    )
    via_point: list[float] | None = Field(description="via_point: the point [x, y] [m]")
    h_signature: list[int] | None = Field(description="via_point: class of the return leg")
    unwound: list[int] = Field(description="via_point: the cable letters the return undoes")
    via_cable_h_signature: list[int] | None = Field(
        description="via_point: the cable's class there"
    )
    via_required_length: float | None = Field(description="via_point: taut cable there [m]")
    via_path: list[list[float]] = Field(description="via_point: the return leg's path [m]")
    then_h_signature: list[int] | None = Field(
        description="via_point: class of the path via-point→goal"
    )
    then_required_length: float | None = Field(
        description="via_point: the cable it needs at the goal [m]"
    )
    point: list[float] | None = Field(description="nearest_reachable: the point [m]")
    distance_to_goal: float | None = Field(description="nearest_reachable: [m]")
    checks: int = Field(description="Algorithm 2 runs made")


class LegJobOut(_Out):
    """A leg's training job, or why it could not be submitted."""

    id: str | None = Field(default=None, description="the job's id")
    error: JobErrorOut | None = Field(default=None, description="why it was not submitted")
    job: dict[str, Any] | None = Field(
        default=None, description="the job as GET /v1/training-jobs/{id} returns it"
    )
    links: dict[str, str] | None = Field(default=None, description="self (URL path)")


class ReportOut(_Out):
    """A progress report of a leg."""

    source: str = Field(description="reported (poses sent) or assumed (the plan driven)")
    track: list[list[float]] = Field(description="the driven poses [x, y, θ] ([m], [rad])")
    measured: bool = Field(description="a measured cable came with it")
    state: int = Field(description="index of the state after it")
    termination: str | None = Field(description="assumed: how the simulated tracking ended")


class HistoryRowOut(_Out):
    """The cable at one state of a mission."""

    state: int = Field(description="index in states")
    leg: int | None = Field(description="the leg that led to it")
    pose: list[float] = Field(description="[x, y, θ] ([m], [rad])")
    h_signature: list[int] = Field(description="the cable's class")
    taut_length: float = Field(description="[m]")
    deployed_length: float = Field(description="[m]")
    remaining_length: float = Field(description="L − taut_length [m]")
    shape: str = Field(description="where the cable's shape came from")


class LegPlanOut(ReferenceAnswerBase):
    """A mission leg's plan: the reference-path answer for the leg, its goal, its guide
    and, when refused, the unwinding advice."""

    goal: GoalIn = Field(description="the leg's goal")
    requested_h_signature: list[int] | None = Field(
        description="the class asked for; null: Algorithm 2 chose"
    )
    guide: list[list[float]] | None = Field(description="the path to drive [m]")
    advice: AdviceOut | None = Field(description="when refused: the unwinding advice")


class LegAnswerOut(LegPlanOut):
    """The answer of ``POST /v1/missions/{id}/legs``."""

    mission_id: str = Field(description="the mission")
    version: int = Field(description="the mission's version after the call")
    leg: int | None = Field(default=None, description="the new leg's index; null if refused")
    training_job: LegJobOut | None = Field(
        default=None, description="the leg's training job, if asked for"
    )


class CableStateOut(_Out):
    """The cable at one moment."""

    base: list[float] = Field(description="[x, y] [m]")
    length: float = Field(description="the cable's length L [m]")
    nodes: list[list[float]] = Field(description="its shape, base first [m]")
    h_signature: list[int] = Field(description="its class")
    taut_length: float = Field(description="its taut (shortest in class) length [m]")
    taut_exact: bool = Field(description="taut_length is exact (not an upper bound)")
    remaining_length: float = Field(description="L − taut_length [m]")
    deployed_length: float = Field(description="length of nodes [m]")
    shape: str = Field(description="where nodes came from (initial, simulated, ...)")


class MissionStateOut(_Out):
    """A mission state: the robot's pose and the cable."""

    pose: list[float] = Field(description="[x, y, θ] ([m], [rad])")
    cable: CableStateOut = Field(description="the cable")


class LegOut(_Out):
    """A mission leg."""

    index: int = Field(description="its position in legs")
    goal: GoalIn | None = Field(description="its goal; null for a reported move")
    status: str = Field(description="planned, driving or driven")
    start_state: int = Field(description="index of the state it starts from")
    end_state: int | None = Field(description="index of the state after it")
    driven_by: str | None = Field(description="how it was driven (reported, assumed)")
    plan: LegPlanOut | None = Field(description="its plan")
    guide: list[list[float]] = Field(description="the path the default drive tracks [m]")
    reports: list[ReportOut] = Field(description="its progress reports")
    training_job: LegJobOut | None = Field(default=None, description="its training job, if any")


class PlannerOut(_Out):
    """Algorithm 2's method and budgets (``HomotopyParams``)."""

    method: str = Field(description="default or yen")
    k: int = Field(description="Yen's k")
    grid_resolution: float = Field(description="grid resolution of method yen [m]")
    quad_segs: int = Field(description="segments per quarter circle of inflated obstacles")
    bound_margin: float = Field(description="slack of the enumeration's length bound [m]")
    max_expansions: int = Field(description="search budget [expanded states]")
    max_candidates: int = Field(description="most classes examined")


class MissionOut(_Out):
    """A mission: its legs, every state, and the cable over time."""

    id: str = Field(description="the mission's id")
    version: int = Field(description="bumped on every change")
    created_at: str = Field(description="ISO 8601, UTC")
    updated_at: str = Field(description="ISO 8601, UTC")
    problem: dict[str, Any] | None = Field(
        default=None, description="the creation problem (map, robot, start, cable), as sent"
    )
    planner: PlannerOut | None = Field(default=None, description="the planner settings")
    state: MissionStateOut = Field(description="the current state")
    open_leg: int | None = Field(description="index of the leg being driven, if any")
    legs: list[LegOut] = Field(description="the legs, in order")
    history: list[HistoryRowOut] = Field(description="the cable over time, one row per state")
    states: list[MissionStateOut] | None = Field(default=None, description="every state")
    links: dict[str, str] = Field(description="self, legs, progress, picture (URL paths)")
