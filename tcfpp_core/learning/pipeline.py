"""Train and plan: the one use case "reference path → guide → train → roll out → evaluate".

Every caller (the service's training job, ``tcfpp train``, policy replay and the paper's
experiment) goes through :func:`train_and_plan` or :func:`replay_policy`, with the same
:class:`PipelineParams`, so that what the experiment measures is what a user's job does.

The stages, in order (reported in :attr:`TrainingProgress.stage`):

1. ``reference``: Algorithm 2's reference path (``compute_reference_path``); an infeasible
   goal raises :class:`~tcfpp_core.exceptions.InfeasibleGoal`. Then the training path:
   the guide (:func:`~tcfpp_core.learning.guide.guide_path`, the reference class drawn
   with room to spare) or, with ``reference="shortest"``, Algorithm 2's path itself, as
   the paper trains.
2. ``training``: DQN training (:func:`~tcfpp_core.learning.train.train_dqn`) with greedy
   snapshots every ``eval_interval`` steps.
3. ``planning``: the candidates, in order, are the final policy (if its greedy rollout
   reached the goal) and then the kept snapshots, best greedy return first. Each is rolled
   out greedily, the rollout simplified to waypoints, and the waypoints tracked with pure
   pursuit (``evaluate_path``); with the fast preset, the waypoints' start is straightened
   first where tracking shows that this removes contact steps
   (:mod:`tcfpp_core.learning.departure`). The plan is the first candidate whose tracking
   reaches the goal; its ``plan_source`` is ``"final"`` or ``"snapshot@N"``.
4. When none does, ``plan_source`` is ``"none"``, ``reached_goal`` is false, the planned
   path is the final policy's attempt, and the result carries a fallback: the guide path,
   tracked the same way and flagged as such, with advice.

So ``reached_goal`` always comes from tracking the planned path, ``plan_source`` is
``"none"`` exactly when it is false, and there is one ``termination``: the tracking's.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from tcfpp_core._types import Polyline
from tcfpp_core.env.reward import RewardParams, reward_params_from_dict
from tcfpp_core.exceptions import InfeasibleGoal, InvalidOption
from tcfpp_core.homotopy.reference import ReferencePathResult, compute_reference_path
from tcfpp_core.learning.departure import shortcut_departure
from tcfpp_core.learning.guide import DEFAULT_GUIDE, GuideParams, guide_path
from tcfpp_core.learning.params import DQNParams, FastParams
from tcfpp_core.learning.rollout import DEFAULT_SIMPLIFY_TOLERANCE, PlannedPath, plan_with_model
from tcfpp_core.learning.train import (
    TrainingProgress,
    package_versions,
    problem_hash,
    read_policy_metadata,
    save_policy,
    train_dqn,
)
from tcfpp_core.problem import Frame, Problem, problem_from_dict, problem_to_dict
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.metrics import Metrics
from tcfpp_core.sim.params import DEFAULT_SIM, SimParams, sim_params_from_dict

__all__ = [
    "FORMAT",
    "OUTCOMES",
    "PLAN_NOT_REACHED",
    "PLAN_REACHED",
    "REFERENCE_KINDS",
    "TRAINING_GOAL_TOLERANCE",
    "Fallback",
    "PipelineParams",
    "PlanResult",
    "TrainingStopped",
    "Tried",
    "replay_policy",
    "stored_pipeline_params",
    "train_and_plan",
]

FORMAT = "tcfpp-policy/2"
"""The policy metadata format written by this module."""

TRAINING_GOAL_TOLERANCE = 0.5
"""Goal tolerance [m] of the training environment: the robot radius of §5.3, i.e. the goal
lies under the robot's disc. The simulator's default (0.25 m) is close to the 0.2 m state
grid of §6.1, and greedy policies that had found the route then often passed 0.3–0.4 m
from the goal and drove on. Tracking keeps the simulator's default; the planned path ends
on the goal itself."""

TRAINING_SIM = SimParams(goal_tolerance=TRAINING_GOAL_TOLERANCE)
"""Simulation parameters of the training environment (defaults but the goal tolerance)."""

DEFAULT_EVAL_INTERVAL = 2_000
"""Steps between greedy evaluations during training [environment steps]. The greedy policy
changes a lot from one evaluation to the next on the bundled maps, so evaluations are
frequent; each costs one greedy episode, about 5 % of the training time in all."""

REFERENCE_KINDS = ("guide", "shortest")
"""What the reward g follows: the guide, or Algorithm 2's shortest path (the paper)."""

PLAN_REACHED = "reached_goal"
PLAN_NOT_REACHED = "goal_not_reached"
OUTCOMES = (PLAN_REACHED, PLAN_NOT_REACHED)
"""The label at the top of a result: does the planned path reach the goal by tracking."""


class TrainingStopped(Exception):
    """Training was stopped by ``should_stop`` (cancellation, a deadline) before the plan.

    Attributes:
        progress: the last progress report.
    """

    def __init__(self, progress: TrainingProgress) -> None:
        super().__init__("training was stopped before it finished")
        self.progress: TrainingProgress = progress


@dataclass(frozen=True)
class PipelineParams:
    """Every setting of train-and-plan (recorded in the policy's metadata).

    Attributes:
        dqn: DQN hyper-parameters (paper Table 1).
        reward: reward weights (Eq. 1–4).
        train_sim: simulation parameters of the training environment (the goal tolerance
            is :data:`TRAINING_GOAL_TOLERANCE`).
        track_sim: simulation and pure-pursuit parameters of the tracking that validates
            a plan (§6.2; the simulator's defaults).
        guide: how the guide is drawn.
        reference: what the reward g follows, one of :data:`REFERENCE_KINDS`.
        use_reference: ``False`` drops the reward g altogether (the §6.3.4 ablation).
        eval_interval: steps between greedy evaluations (0: none, so only the final
            policy is a candidate) [environment steps].
        keep_snapshots: goal-reaching snapshots kept as candidates [1].
        simplify_tolerance: RDP tolerance of the rollout's simplification [m].
        fast: the fast preset's demonstrations, pre-training and early stop
            (:mod:`tcfpp_core.learning.fast`); ``None``: plain DQN training.
        prefer_guide_contacts: of the candidates whose plan reaches the goal, choose the
            first whose N_co and N_cr are no worse than the tracked guide's, and only if
            there is none the first that reaches the goal.
    """

    dqn: DQNParams = field(default_factory=DQNParams)
    reward: RewardParams = field(default_factory=RewardParams)
    train_sim: SimParams = TRAINING_SIM
    track_sim: SimParams = DEFAULT_SIM
    guide: GuideParams = DEFAULT_GUIDE
    reference: str = "guide"
    use_reference: bool = True
    eval_interval: int = DEFAULT_EVAL_INTERVAL
    keep_snapshots: int = 3
    simplify_tolerance: float = DEFAULT_SIMPLIFY_TOLERANCE
    fast: FastParams | None = None
    prefer_guide_contacts: bool = False

    def __post_init__(self) -> None:
        if self.reference not in REFERENCE_KINDS:
            raise InvalidOption(f"must be one of {list(REFERENCE_KINDS)}", "pipeline.reference")
        for name in ("use_reference", "prefer_guide_contacts"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidOption("must be true or false", f"pipeline.{name}")
        if self.fast is not None and not isinstance(self.fast, FastParams):
            raise InvalidOption("must be a FastParams or None", "pipeline.fast")
        for name, lo, hi in (("eval_interval", 0, 10**7), ("keep_snapshots", 1, 20)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InvalidOption(f"must be an integer in [{lo}, {hi}]", f"pipeline.{name}")
        tol = self.simplify_tolerance
        if isinstance(tol, bool) or not isinstance(tol, int | float) or not 0 < tol <= 1.0:
            raise InvalidOption("must be a number in (0, 1]", "pipeline.simplify_tolerance")

    def to_dict(self) -> dict[str, Any]:
        """JSON form; :meth:`from_dict` round-trips it."""
        return {
            "dqn": self.dqn.to_dict(),
            "reward": self.reward.to_dict(),
            "train_sim": self.train_sim.to_dict(),
            "track_sim": self.track_sim.to_dict(),
            "guide": {f.name: getattr(self.guide, f.name) for f in fields(self.guide)},
            "reference": self.reference,
            "use_reference": self.use_reference,
            "eval_interval": self.eval_interval,
            "keep_snapshots": self.keep_snapshots,
            "simplify_tolerance": self.simplify_tolerance,
            "fast": None if self.fast is None else self.fast.to_dict(),
            "prefer_guide_contacts": self.prefer_guide_contacts,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PipelineParams:
        """Build from JSON; a missing key keeps its default.

        Raises:
            InvalidOption: an unknown key or a bad value, naming ``pipeline.<key>...``.
        """
        if not isinstance(data, Mapping):
            raise InvalidOption("must be an object", "pipeline")
        known = {f.name for f in fields(cls)}
        for key in data:
            if key not in known:
                raise InvalidOption(
                    f"unknown setting; known are {sorted(known)}", f"pipeline.{key}"
                )
        kw: dict[str, Any] = {}
        if "dqn" in data:
            kw["dqn"] = DQNParams.from_dict(data["dqn"])
        if "reward" in data:
            kw["reward"] = reward_params_from_dict(data["reward"], "pipeline.reward")
        for name in ("train_sim", "track_sim"):
            if name in data:
                base = TRAINING_SIM if name == "train_sim" else DEFAULT_SIM
                over = sim_params_from_dict(data[name], f"pipeline.{name}")
                kw[name] = replace(base, **{k: getattr(over, k) for k in data[name]})
        if "guide" in data:
            g = data["guide"]
            if not isinstance(g, Mapping):
                raise InvalidOption("must be an object", "pipeline.guide")
            try:
                kw["guide"] = GuideParams(**dict(g))
            except TypeError:
                raise InvalidOption("unknown guide setting", "pipeline.guide") from None
        if data.get("fast") is not None:
            f = data["fast"]
            if not isinstance(f, Mapping):
                raise InvalidOption("must be an object or null", "pipeline.fast")
            try:
                kw["fast"] = FastParams(**dict(f))
            except TypeError:
                raise InvalidOption("unknown fast setting", "pipeline.fast") from None
        names = ("reference", "use_reference", "eval_interval", "keep_snapshots")
        for name in (*names, "prefer_guide_contacts"):
            if name in data:
                kw[name] = data[name]
        if "simplify_tolerance" in data:
            kw["simplify_tolerance"] = data["simplify_tolerance"]
        return cls(**kw)


@dataclass(frozen=True)
class Tried:
    """A policy tried as the plan, and what tracking its planned path gave.

    Attributes:
        source: ``"final"`` or ``"snapshot@N"``.
        rollout: its greedy rollout, simplified.
        tracking: the tracked metrics of the simplified path.
        departure_m: the departure shortcut's arc length [m] when it straightened the
            path's start (:mod:`tcfpp_core.learning.departure`), else 0.
    """

    source: str
    rollout: PlannedPath
    tracking: Metrics
    departure_m: float = 0.0

    @property
    def reaches_goal(self) -> bool:
        """Tracking its planned path reaches the problem's goal."""
        return bool(self.tracking.reached_goal)

    def to_dict(self) -> dict[str, Any]:
        """JSON summary (the path itself is the plan's or not needed)."""
        why = "chosen" if self.reaches_goal else _why_not(self)
        return {
            "source": self.source,
            "rollout_steps": self.rollout.steps,
            "rollout_end": self.rollout.termination,
            "tracking_reaches_goal": self.reaches_goal,
            "departure_shortcut_m": self.departure_m,
            "verdict": why,
        }


_ROLLOUT_ENDS = {"collision": "crashed into an obstacle", "step_limit": "ran out of steps"}


def _why_not(t: Tried) -> str:
    if not t.rollout.reached_goal:
        end = _ROLLOUT_ENDS.get(t.rollout.termination, t.rollout.termination)
        return f"its greedy rollout {end}"
    return "its greedy rollout reached the goal but tracking its waypoints did not"


@dataclass(frozen=True)
class Fallback:
    """What the user can drive instead when no policy's plan reaches the goal.

    Attributes:
        kind: ``"guide"``: the guide path (the reference class drawn with room to spare,
            no learning).
        path: its waypoints [m].
        metrics: its tracked metrics.
    """

    kind: str
    path: Polyline
    metrics: Metrics

    def to_dict(self, frame: Frame | None = None) -> dict[str, Any]:
        """JSON form, its path and pose in ``frame``'s map frame (``None``: grid frame)."""
        return {
            "kind": self.kind,
            "path": _points(self.path, frame),
            "reached_goal": bool(self.metrics.reached_goal),
            "termination": self.metrics.termination,
            "metrics": _metrics_view(self.metrics, frame),
        }


_ENDS = {
    "goal": "at the goal",
    "path_end": "at the end of its path, away from the goal",
    "time_limit": "at the time limit",
    "tether_limit": "held by the cable at its full length",
}
"""How tracking ended, in words (keys: ``Metrics.termination``)."""


def _ended(termination: str) -> str:
    return _ENDS.get(termination, termination.replace("_", " "))


def _points(path: Polyline, frame: Frame | None) -> list[list[float]]:
    """A grid-frame path in ``frame``'s map frame (``None``: as it is)."""
    return [list(p) for p in path] if frame is None else frame.path_to_map(path)


def _metrics_view(m: Metrics, frame: Frame | None = None) -> dict[str, Any]:
    """The tracked metrics without the fields the result states once at its top, the final
    pose in ``frame``'s map frame (``None``: grid frame)."""
    out = m.to_dict()
    for k in ("reached_goal", "reached_path_end", "termination"):
        out.pop(k, None)
    if frame is not None and not frame.is_identity:
        x, y, th = m.final_pose
        out["final_pose"] = [*frame.to_map((x, y)), frame.heading_to_map(th)]
    return out


@dataclass(frozen=True)
class PlanResult:
    """The answer of :func:`train_and_plan` and :func:`replay_policy`.

    Attributes:
        reached_goal: tracking the planned path reaches the problem's goal.
        plan_source: ``"final"``, ``"snapshot@N"`` (the policy that produced the plan;
            for the fast preset also ``"pretrained"`` or ``"dagger@k"``, the policy after
            pre-training or after the k-th DAgger round), or ``"none"`` when no policy's
            plan reaches the goal.
        planned_path: the plan's waypoints [m] (when ``plan_source`` is ``"none"``: the
            final policy's attempt).
        metrics: the tracked metrics of ``planned_path`` (L_path, N_co, N_cr per minute).
        reference: Algorithm 2's answer for the problem.
        training_path: the path the reward g followed (the guide, or the shortest path).
        guide: the guide path.
        tried: the policies tried, in order.
        fallback: set when ``reached_goal`` is false.
        progress: the last training progress (``None`` for a replay).
        policy_path: the saved policy (train_and_plan with ``out_path``), else ``None``.
        metadata: the policy's metadata (train_and_plan), else ``{}``.
        params: the settings used.
        plan_h_signature: the planned path's h-signature.
        guide_metrics: the tracked guide's metrics, when the run measured them (the fast
            preset, or ``prefer_guide_contacts``), else ``None``.
    """

    reached_goal: bool
    plan_source: str
    planned_path: Polyline
    metrics: Metrics
    reference: ReferencePathResult
    training_path: Polyline
    guide: Polyline
    tried: tuple[Tried, ...]
    fallback: Fallback | None
    params: PipelineParams
    progress: TrainingProgress | None = None
    policy_path: Path | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    plan_h_signature: tuple[int, ...] = ()
    guide_metrics: Metrics | None = None

    @property
    def outcome(self) -> str:
        """:data:`PLAN_REACHED` or :data:`PLAN_NOT_REACHED`."""
        return PLAN_REACHED if self.reached_goal else PLAN_NOT_REACHED

    @property
    def termination(self) -> str:
        """Why tracking the planned path stopped (``"goal"``, ``"path_end"``,
        ``"time_limit"`` or ``"tether_limit"``)."""
        return self.metrics.termination

    @property
    def summary(self) -> str:
        """One line for people: what the plan is worth."""
        m = self.metrics
        if self.reached_goal:
            return (
                f"The planned path ({self.plan_source} policy) reaches the goal by tracking: "
                f"L_path {m.path_length:.2f} m, N_co {m.n_co_per_min:.1f}/min, "
                f"N_cr {m.n_cr_per_min:.1f}/min."
            )
        return (
            "No trained policy's plan reaches the goal (tracking it ended "
            f"{_ended(m.termination)}); see 'advice' and 'fallback'."
        )

    @property
    def advice(self) -> str | None:
        """What the user can do instead when the plan does not reach the goal."""
        if self.reached_goal or self.fallback is None:
            return None
        budget = self.params.dqn.total_timesteps
        more = f"train with a larger budget than {budget} steps (training.total_timesteps)"
        fb = self.fallback.metrics
        if fb.reached_goal:
            return (
                "Drive the fallback instead: the guide path, the reference class drawn with "
                "room to spare (no learning), reaches the goal by tracking with "
                f"N_co {fb.n_co_per_min:.1f}/min and N_cr {fb.n_cr_per_min:.1f}/min; "
                f"or {more}."
            )
        return (
            "The guide path does not reach the goal by tracking either (it ended "
            f"{_ended(fb.termination)}); {more}, or redefine the goal."
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON form, the label first: ``outcome``, ``summary``, ``reached_goal``,
        ``plan_source``, ``termination``, then the path, its metrics and the rest. Paths
        and poses are in the map's frame (``map.frame``), as the problem was given and as
        a reference path is answered."""
        fr = self.reference.frame
        out: dict[str, Any] = {
            "outcome": self.outcome,
            "summary": self.summary,
            "reached_goal": self.reached_goal,
            "plan_source": self.plan_source,
            "termination": self.termination,
            "planned_path": _points(self.planned_path, fr),
            "metrics": _metrics_view(self.metrics, fr),
            "h_signature": list(self.plan_h_signature),
            "advice": self.advice,
            "fallback": None if self.fallback is None else self.fallback.to_dict(fr),
            "tried": [t.to_dict() for t in self.tried],
            "reference_path": _points(self.reference.reference_path or (), fr),
            "reference_h_signature": list(self.reference.h_signature or ()),
            "training_path": _points(self.training_path, fr),
            "guide_path": _points(self.guide, fr),
        }
        if self.guide_metrics is not None:
            g = self.guide_metrics
            out["guide_tracking"] = {
                "reached_goal": bool(g.reached_goal),
                "metrics": _metrics_view(g, fr),
                "plan_no_worse": bool(self.reached_goal and no_worse_than(self.metrics, g)),
            }
        if self.progress is not None:
            out["training"] = self.progress.to_dict()
        return out


@dataclass(frozen=True)
class _Prepared:
    reference: ReferencePathResult
    guide: Polyline
    training_path: Polyline


def _prepare(problem: Problem, params: PipelineParams) -> _Prepared:
    """Stage 1: the reference path, the guide and the training path."""
    ref = compute_reference_path(problem)
    if not ref.feasible or ref.reference_path is None:
        raise InfeasibleGoal(ref.message or "the goal is unreachable with this cable", "goal")
    shortest = tuple(ref.reference_path)
    guide = guide_path(problem, ref.h_signature or (), shortest, params.guide)
    training_path = guide if params.reference == "guide" else shortest
    return _Prepared(ref, guide, training_path)


def _try(problem: Problem, model: Any, source: str, prep: _Prepared, p: PipelineParams) -> Tried:
    """Roll ``model`` out greedily, simplify, track: one candidate of stage 3."""
    rollout = plan_with_model(
        model,
        problem,
        prep.training_path,
        reward=p.reward,
        sim=p.train_sim,
        use_reference=p.use_reference,
        tolerance=p.simplify_tolerance,
    )
    return _tracked(problem, source, rollout, p)


def _tracked(problem: Problem, source: str, rollout: PlannedPath, p: PipelineParams) -> Tried:
    """Track a rollout's waypoints; with the fast preset, straighten its departure where
    that removes contact steps (:mod:`tcfpp_core.learning.departure`)."""
    tracking = evaluate_path(problem, rollout.path, p.track_sim).metrics
    if p.fast is None or not p.fast.departure_distances:
        return Tried(source, rollout, tracking)
    rollout, tracking, s = shortcut_departure(
        problem, rollout, tracking, p.track_sim, p.fast.departure_distances
    )
    return Tried(source, rollout, tracking, departure_m=s)


def no_worse_than(m: Metrics, guide: Metrics) -> bool:
    """N_co and N_cr of ``m`` are at most the guide's (per minute, as Table 2)."""
    eps = 1e-9
    return m.n_co_per_min <= guide.n_co_per_min + eps and m.n_cr_per_min <= (
        guide.n_cr_per_min + eps
    )


def _choose(
    problem: Problem,
    candidates: list[tuple[str, Callable[[], Any]]],
    prep: _Prepared,
    params: PipelineParams,
    *,
    prefer: Metrics | None = None,
    known: Mapping[str, Tried] | None = None,
) -> tuple[Tried | None, tuple[Tried, ...]]:
    """Stage 3: the first candidate whose plan reaches the goal by tracking, and all tried.

    Each candidate is ``(source, load)``: ``load()`` puts its weights in the model and
    returns it, so that only one set of weights is live at a time. With ``prefer`` (the
    guide's tracked metrics), the first that reaches the goal *and* is no worse than it
    wins, else the first that reaches the goal. ``known`` holds candidates already tried
    (the fast preset's checks), which are not rolled out again.
    """
    tried: list[Tried] = []
    first: Tried | None = None
    for source, load in candidates:
        if known and source in known:
            t = known[source]
        else:
            t = _try(problem, load(), source, prep, params)
        tried.append(t)
        if not t.reaches_goal:
            continue
        if prefer is None or no_worse_than(t.tracking, prefer):
            return t, tuple(tried)
        first = first or t
    return first, tuple(tried)


def _result(
    problem: Problem,
    prep: _Prepared,
    params: PipelineParams,
    chosen: Tried | None,
    tried: tuple[Tried, ...],
    attempt: Tried,
    guide_metrics: Metrics | None = None,
    **extra: Any,
) -> PlanResult:
    fallback = None
    plan = chosen or attempt
    if chosen is None:
        metrics = guide_metrics or evaluate_path(problem, prep.guide, params.track_sim).metrics
        fallback = Fallback("guide", prep.guide, metrics)
    return PlanResult(
        reached_goal=chosen is not None,
        plan_source=chosen.source if chosen is not None else "none",
        planned_path=plan.rollout.path,
        metrics=plan.tracking,
        reference=prep.reference,
        training_path=prep.training_path,
        guide=prep.guide,
        tried=tried,
        fallback=fallback,
        params=params,
        plan_h_signature=plan.rollout.h_signature,
        guide_metrics=guide_metrics,
        **extra,
    )


def train_and_plan(
    problem: Problem,
    params: PipelineParams = PipelineParams(),
    *,
    seed: int = 0,
    out_path: Path | None = None,
    progress: Callable[[TrainingProgress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress_interval_s: float = 1.0,
    checkpointing: Mapping[str, Any] | None = None,
) -> PlanResult:
    """Plan ``problem`` with a newly trained policy (see the module doc for the stages).

    Args:
        problem: the validated problem.
        params: every setting.
        seed: the training seed (same seed, same settings, same machine: same plan).
        out_path: where to save the chosen policy (the final one when none reaches the
            goal) as a stable-baselines3 zip with metadata; ``None`` saves nothing.
        progress: called with a :class:`TrainingProgress` at each stage and every
            ``progress_interval_s`` during training.
        should_stop: polled during training; true raises :class:`TrainingStopped`.
        progress_interval_s: wall time between progress reports [s].
        checkpointing: ``train_dqn``'s checkpoint arguments (``checkpoint_dir``,
            ``checkpoint_interval_s``, ``on_checkpoint``, ``max_checkpoint_buffer_bytes``,
            ``resume_from``), passed on as they are.

    Raises:
        InfeasibleGoal: no homotopy class fits the cable (field ``goal``).
        TrainingStopped: ``should_stop`` stopped training.
        InvalidOption: a bad seed or interval (see ``train_dqn``).
    """
    t0 = time.monotonic()
    total = params.dqn.total_timesteps

    def stage(name: str, last: TrainingProgress | None = None) -> TrainingProgress:
        base = last or TrainingProgress(0, total, 0, None, None, time.monotonic() - t0)
        report = base.at_stage(name)
        if progress is not None:
            progress(report)
        return report

    stage("reference")
    prep = _prepare(problem, params)
    guide_metrics: Metrics | None = None
    if params.fast is not None or params.prefer_guide_contacts:
        guide_metrics = evaluate_path(problem, prep.guide, params.track_sim).metrics
    fast = _FastRun(problem, prep, params, guide_metrics, seed, stage) if params.fast else None
    trained = train_dqn(
        problem,
        prep.training_path,
        params.dqn,
        seed=seed,
        reward=params.reward,
        sim=params.train_sim,
        use_reference=params.use_reference,
        eval_interval=params.eval_interval or None,
        keep_snapshots=params.keep_snapshots,
        progress=progress,
        should_stop=should_stop,
        progress_interval_s=progress_interval_s,
        **dict(checkpointing or {}),
        before_learning=fast.before_learning if fast is not None else None,
        callbacks=fast.callbacks() if fast is not None else (),
    )
    if trained.stopped:
        raise TrainingStopped(trained.progress)
    last = stage("planning", trained.progress)
    model = trained.model
    final_state = {k: v.clone() for k, v in model.policy.state_dict().items()}
    states = {"final": final_state}
    known: dict[str, Tried] = {}
    if fast is not None:
        # newest passing check first: it had the most training
        for t_source, (t_tried, t_state) in reversed(fast.passed.items()):
            states[t_source] = t_state
            known[t_source] = t_tried
        if fast.stopped_early and fast.passed:
            # training stopped right at the last check: the final weights are its weights
            last_source = next(reversed(fast.passed))
            known["final"] = replace(fast.passed[last_source][0], source="final")
    states.update({s.source: s.state_dict for s in trained.snapshots})

    def load(source: str) -> Callable[[], Any]:
        def put() -> Any:
            model.policy.load_state_dict(states[source])
            return model

        return put

    # The final policy is always tried first: it is also the attempt shown when none
    # reaches the goal.
    prefer = guide_metrics if params.prefer_guide_contacts else None
    chosen, tried = _choose(
        problem, [(src, load(src)) for src in states], prep, params, prefer=prefer, known=known
    )
    model.policy.load_state_dict(states[chosen.source if chosen is not None else "final"])
    done = stage("done", last)
    policy_path = None
    meta: dict[str, Any] = {}
    if out_path is not None:
        meta = _metadata(problem, params, seed, prep, trained, chosen, tried, done)
        if fast is not None:
            meta["fast"] = fast.summary()
        policy_path, _ = save_policy(model, out_path, meta)
    return _result(
        problem,
        prep,
        params,
        chosen,
        tried,
        tried[0],
        progress=done,
        policy_path=policy_path,
        metadata=meta,
        guide_metrics=guide_metrics,
    )


class _FastRun:
    """The fast preset around DQN training: demonstrations, pre-training, checks.

    ``passed`` keeps, in check order, every check whose plan reached the goal by tracking
    (its :class:`Tried` and a copy of its weights), so that the plan need not be rolled
    out again; the early stop counts only those also no worse than the guide.
    """

    def __init__(
        self,
        problem: Problem,
        prep: _Prepared,
        params: PipelineParams,
        guide_metrics: Metrics | None,
        seed: int,
        stage: Callable[[str], TrainingProgress],
    ) -> None:
        assert params.fast is not None and guide_metrics is not None
        self.problem = problem
        self.prep = prep
        self.params = params
        self.fast: FastParams = params.fast
        self.guide_metrics: Metrics = guide_metrics
        self.seed = seed
        self.stage = stage
        self.passed: dict[str, tuple[Tried, dict[str, Any]]] = {}
        self.agreement = 0.0
        self.demo_transitions = 0
        self.teacher_reached_goal = False
        self.checks = 0
        self.rounds = 0
        self._stopper: Any = None

    def _env(self) -> Any:
        from tcfpp_core.learning.train import build_env

        p = self.params
        return build_env(
            self.problem,
            self.prep.training_path,
            reward=p.reward,
            sim=p.train_sim,
            use_reference=p.use_reference,
        )

    def check(self, model: Any, t: int, source: str | None = None) -> bool:
        """Does the greedy policy's plan reach the goal no worse than the guide?

        ``source`` labels the policy (default ``snapshot@t``)."""
        import copy

        from tcfpp_core.learning.rollout import plan_with_model

        self.checks += 1
        p = self.params
        rollout = plan_with_model(
            model,
            self.problem,
            self.prep.training_path,
            reward=p.reward,
            sim=p.train_sim,
            use_reference=p.use_reference,
            tolerance=p.simplify_tolerance,
        )
        if not rollout.reached_goal:
            return False
        tried = _tracked(self.problem, source or f"snapshot@{t}", rollout, p)
        tracking = tried.tracking
        if not tried.reaches_goal:
            return False
        self.passed[tried.source] = (tried, copy.deepcopy(model.policy.state_dict()))
        return no_worse_than(tracking, self.guide_metrics)

    def before_learning(self, model: Any) -> None:
        from tcfpp_core.learning.demo import collect_demonstrations
        from tcfpp_core.learning.fast import prefill_replay_buffer, pretrain_q_network

        self.stage("demonstrations")
        env = self._env()
        try:
            demos = collect_demonstrations(
                env,
                self.prep.training_path,
                episodes=self.fast.demo_episodes,
                noise=self.fast.demo_noise,
                seed=self.seed,
            )
        finally:
            env.close()
        self.demo_transitions = len(demos)
        self.teacher_reached_goal = demos.teacher_reached_goal
        self.stage("pretraining")
        prefill_replay_buffer(model, demos)
        self.agreement = pretrain_q_network(model, demos, self.fast, seed=self.seed)
        # Checks in a row: the pre-trained policy, then after each DAgger round; enough
        # passes in a row and DQN training stops at its first step.
        self.stage("evaluating")
        passes = 1 if self.check(model, 0, "pretrained") else 0
        for k in range(self.fast.dagger_rounds):
            if passes >= self.fast.patience:
                break
            self.stage("demonstrations")
            self.rounds += 1
            more = self._dagger(model, seed=self.seed + 1 + k)
            demos = demos + more
            prefill_replay_buffer(model, more)
            self.stage("pretraining")
            self.agreement = pretrain_q_network(
                model, demos, self.fast, seed=self.seed + 1 + k, steps=self.fast.pretrain_steps // 2
            )
            self.stage("evaluating")
            passes = passes + 1 if self.check(model, 0, f"dagger@{k + 1}") else 0
        self.demo_transitions = len(demos)
        if self._stopper is not None:
            self._stopper.passes = passes
        self.stage("training")

    def _dagger(self, model: Any, seed: int) -> Any:
        """One DAgger round: the greedy learner drives, the controller labels."""
        import torch

        from tcfpp_core.learning.demo import collect_demonstrations

        q_net = model.q_net

        def greedy(obs: Any) -> int:
            with torch.no_grad():
                q = q_net(torch.as_tensor(obs, device=model.device).unsqueeze(0))
            return int(q.argmax(dim=1).item())

        env = self._env()
        try:
            return collect_demonstrations(
                env,
                self.prep.training_path,
                episodes=self.fast.dagger_episodes,
                noise=self.fast.demo_noise / 2,
                seed=seed,
                driver=greedy,
            )
        finally:
            env.close()

    def callbacks(self) -> list[Any]:
        from tcfpp_core.learning.fast import StopWhenPlanned

        self._stopper = StopWhenPlanned(self.check, self.fast.check_interval, self.fast.patience)
        return [self._stopper]

    @property
    def stopped_early(self) -> bool:
        return bool(self._stopper is not None and self._stopper.stopped_early)

    def summary(self) -> dict[str, Any]:
        """What the fast preset did (for the policy's metadata)."""
        return {
            "demo_transitions": self.demo_transitions,
            "teacher_reached_goal": self.teacher_reached_goal,
            "pretrain_agreement": self.agreement,
            "dagger_rounds": self.rounds,
            "checks": self.checks,
            "passing_checks": list(self.passed),
            "stopped_early": self.stopped_early,
        }


def _metadata(
    problem: Problem,
    params: PipelineParams,
    seed: int,
    prep: _Prepared,
    trained: Any,
    chosen: Tried | None,
    tried: tuple[Tried, ...],
    done: TrainingProgress,
) -> dict[str, Any]:
    """The policy's metadata: the problem, every setting, the seed and the choice made."""
    return {
        "format": FORMAT,
        "algorithm": "DQN",
        "problem_hash": problem_hash(problem),
        "problem": problem_to_dict(problem),
        "pipeline": params.to_dict(),
        "training": params.dqn.to_dict(),
        "seed": seed,
        # in the map frame, as the problem above (informative: a replay plans them again)
        "reference_path": _points(prep.reference.reference_path or (), problem.map.frame),
        "reference_h_signature": list(prep.reference.h_signature or ()),
        "training_path": _points(prep.training_path, problem.map.frame),
        "env": trained.env_params,
        "timesteps": done.timesteps,
        "episodes": done.episodes,
        "elapsed_s": done.elapsed_s,
        "final_progress": done.to_dict(),
        "greedy_evaluations": trained.evaluations,
        "stored_weights": chosen.source if chosen is not None else "final",
        "plan_source": chosen.source if chosen is not None else "none",
        "tried": [t.to_dict() for t in tried],
        "versions": package_versions(),
    }


def stored_pipeline_params(data: Mapping[str, Any]) -> PipelineParams:
    """The settings a stored policy was trained with, from its metadata's ``pipeline``.

    Policies trained before the departure shortcut existed record fast settings without
    ``departure_max``; they were planned without it, so they replay without it.

    Raises:
        InvalidOption: as :meth:`PipelineParams.from_dict`.
    """
    fast = data.get("fast") if isinstance(data, Mapping) else None
    if isinstance(fast, Mapping) and "departure_max" not in fast:
        data = {**data, "fast": {**fast, "departure_max": 0.0}}
    return PipelineParams.from_dict(data)


def replay_policy(policy_path: Path | str, problem: Problem | None = None) -> PlanResult:
    """Plan with a saved policy: stages 1, 3 and 4 with the settings it was trained with.

    Only load policies from a trusted store: loading a stable-baselines3 zip unpickles it.

    Args:
        policy_path: a zip written by :func:`train_and_plan`.
        problem: the problem to plan; ``None`` replays the one it was trained on (the
            result then equals the training run's plan). A problem whose cable gives no
            link length of its own gets the trained problem's, if that one gave one.

    Raises:
        InvalidOption: the zip has no metadata of this format (field ``policy``).
        InfeasibleGoal: the goal of ``problem`` is unreachable with its cable.
    """
    from stable_baselines3 import DQN

    meta = read_policy_metadata(Path(policy_path))
    if meta.get("format") != FORMAT or not isinstance(meta.get("pipeline"), Mapping):
        raise InvalidOption(
            f"not a policy of format {FORMAT} (train it again with this version)", "policy"
        )
    params = stored_pipeline_params(meta["pipeline"])
    trained = problem_from_dict(meta["problem"])
    if problem is None:
        problem = trained
    elif problem.cable.link_length is None and trained.cable.link_length is not None:
        problem = replace(
            problem, cable=replace(problem.cable, link_length=trained.cable.link_length)
        )
    prep = _prepare(problem, params)
    model = DQN.load(str(policy_path), device="cpu")
    source = str(meta.get("stored_weights") or "final")
    chosen, tried = _choose(problem, [(source, lambda: model)], prep, params)
    return _result(problem, prep, params, chosen, tried, tried[0])
