"""Training a DQN policy with stable-baselines3 (paper §4.3, §6.1, Table 1).

:func:`train_dqn` builds ``tcfpp/TetheredRobot-v0`` for a problem and the path that
guides it, trains a DQN on CPU with every seed set and returns the model in memory with
the greedy snapshots kept along the way (:class:`~tcfpp_core.learning.callbacks.GreedySnapshots`).
It saves nothing and chooses nothing: which policy becomes the plan is the pipeline's
rule (:mod:`tcfpp_core.learning.pipeline`). :func:`save_policy` writes a model as
stable-baselines3's zip with our metadata.

Cancellation: ``should_stop`` is polled every ``progress_interval_s`` seconds of wall time
(and on the first step); when it returns true training stops cooperatively at that step
and the result says ``stopped=True``.

Checkpoints: with ``checkpoint_dir`` and ``on_checkpoint``, the model (and its replay
buffer when small) is saved every ``checkpoint_interval_s``; ``resume_from`` continues
such a checkpoint up to the same ``total_timesteps``, with the exploration schedule where
it was. A resumed run is not bit-for-bit the uninterrupted one (the random streams restart
from ``seed`` and the step count), and greedy snapshots taken before the checkpoint are not
carried over.

Metadata: the zip holds an extra member ``tcfpp_metadata.json`` (ignored by
stable-baselines3's loader), and the same JSON is written beside it as ``<policy>.json``.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, is_dataclass, replace
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tcfpp_core._types import Point
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.problem import Problem, problem_to_dict

if TYPE_CHECKING:  # pragma: no cover
    from tcfpp_core.learning.callbacks import Checkpoint, Snapshot

__all__ = [
    "METADATA_MEMBER",
    "STAGES",
    "TrainedModel",
    "TrainingProgress",
    "build_env",
    "jsonable",
    "metadata_path_for",
    "package_versions",
    "problem_hash",
    "read_policy_metadata",
    "save_policy",
    "train_dqn",
]

METADATA_MEMBER = "tcfpp_metadata.json"
"""Name of the metadata member added to the stable-baselines3 zip."""

STAGES = (
    "reference",
    "demonstrations",
    "pretraining",
    "evaluating",
    "training",
    "planning",
    "done",
)
"""Stages a train-and-plan run reports, in order: the reference path and its guide; for the
fast preset, the guide controller's demonstrations, the Q-network's pre-training on them
and the check of the pre-trained policy; DQN training; the choice of the plan (greedy
rollouts and their tracking); finished."""


@dataclass(frozen=True)
class TrainingProgress:
    """A progress report.

    Attributes:
        timesteps: environment steps done so far.
        total_timesteps: the budget.
        episodes: episodes finished so far.
        mean_episode_reward: mean return of the last 100 finished episodes, or ``None``
            before the first one ends.
        goal_reached_rate: fraction of the last 100 finished episodes that reached the
            goal, or ``None`` before the first one ends.
        elapsed_s: wall time since training started [s].
        stage: one of :data:`STAGES`.
    """

    timesteps: int
    total_timesteps: int
    episodes: int
    mean_episode_reward: float | None
    goal_reached_rate: float | None
    elapsed_s: float
    stage: str = "training"

    @property
    def fraction(self) -> float:
        """Fraction of the budget done, in [0, 1]."""
        return min(1.0, self.timesteps / self.total_timesteps) if self.total_timesteps else 1.0

    @property
    def steps_per_s(self) -> float:
        """Mean training speed so far [environment steps / s]."""
        return self.timesteps / self.elapsed_s if self.elapsed_s > 0 else 0.0

    @property
    def eta_s(self) -> float | None:
        """Estimated remaining training time [s] at the mean speed so far."""
        rate = self.steps_per_s
        if rate <= 0:
            return None
        return max(0.0, (self.total_timesteps - self.timesteps) / rate)

    def at_stage(self, stage: str) -> TrainingProgress:
        """The same report in another stage."""
        return replace(self, stage=stage)

    def to_dict(self) -> dict[str, Any]:
        """JSON form, with ``fraction``, ``steps_per_s`` and ``eta_s``."""
        out = asdict(self)
        out.update(fraction=self.fraction, steps_per_s=self.steps_per_s, eta_s=self.eta_s)
        return out


@dataclass(frozen=True)
class TrainedModel:
    """What :func:`train_dqn` returns.

    Attributes:
        model: the stable-baselines3 ``DQN`` with its final weights.
        snapshots: the kept greedy snapshots that reached the goal, best return first.
        progress: the last progress report.
        stopped: ``should_stop`` ended training before the budget.
        evaluations: greedy evaluations made during training.
    """

    model: Any
    snapshots: tuple[Snapshot, ...]
    progress: TrainingProgress
    stopped: bool
    evaluations: int = 0
    env_params: dict[str, Any] = field(default_factory=dict)


def problem_hash(problem: Problem) -> str:
    """SHA-256 (hex) of the problem's canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(problem_to_dict(problem), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def metadata_path_for(policy_path: Path) -> Path:
    """The JSON sidecar of a policy zip: ``policy.zip`` -> ``policy.json``."""
    return policy_path.with_suffix(".json")


def read_policy_metadata(policy_path: Path) -> dict[str, Any]:
    """The metadata stored inside a policy zip (``{}`` if it has none)."""
    with zipfile.ZipFile(policy_path) as archive:
        if METADATA_MEMBER not in archive.namelist():
            return {}
        data = json.loads(archive.read(METADATA_MEMBER).decode("utf-8"))
    return data if isinstance(data, dict) else {}


def _check_reference(reference_path: Sequence[Point]) -> tuple[Point, ...]:
    if reference_path is None or len(reference_path) < 2:
        raise InvalidPath("the reference path needs at least two points", "reference_path")
    out: list[Point] = []
    for i, p in enumerate(reference_path):
        try:
            x, y = float(p[0]), float(p[1])
        except (TypeError, ValueError, IndexError):
            raise InvalidPath("must be a pair [x, y] of numbers", f"reference_path[{i}]") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InvalidPath("must be finite", f"reference_path[{i}]")
        out.append((x, y))
    return tuple(out)


def build_env(
    problem: Problem,
    reference_path: Sequence[Point],
    *,
    reward: Any = None,
    sim: Any = None,
    max_steps: int | None = None,
    use_reference: bool = True,
) -> Any:
    """A ``TetheredRobotEnv`` for the problem (``reward``/``sim`` default to the paper's)."""
    from tcfpp_core.env import TetheredRobotEnv

    kwargs: dict[str, Any] = {"max_steps": max_steps, "use_reference": use_reference}
    if reward is not None:
        kwargs["reward"] = reward
    if sim is not None:
        kwargs["sim"] = sim
    return TetheredRobotEnv(problem, reference_path, **kwargs)


def package_versions() -> dict[str, str]:
    """Versions of Python and of the packages a policy depends on (for its metadata)."""
    out = {"python": platform.python_version()}
    for dist in ("tcfpp", "stable-baselines3", "torch", "gymnasium", "numpy", "shapely"):
        try:
            out[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            out[dist] = "unknown"
    return out


def jsonable(obj: Any) -> Any:
    if is_dataclass(obj) and not isinstance(obj, type):
        return {k: jsonable(v) for k, v in asdict(obj).items()}
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return str(obj)


def save_policy(model: Any, out_path: Path, meta: dict[str, Any]) -> tuple[Path, Path]:
    """Save ``model`` as a stable-baselines3 zip at ``out_path`` (``.zip`` appended if
    missing) with ``meta`` inside it and in the JSON sidecar; returns both paths."""
    out_path = Path(out_path)
    if out_path.suffix != ".zip":
        out_path = out_path.with_name(out_path.name + ".zip")
    meta = jsonable(meta)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    model.save(out_path)
    text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False)
    with zipfile.ZipFile(out_path, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(METADATA_MEMBER, text)
    side = metadata_path_for(out_path)
    side.write_text(text + "\n", encoding="utf-8")
    return out_path, side


def train_dqn(
    problem: Problem,
    guide: Sequence[Point],
    params: DQNParams = DQNParams(),  # noqa: B008 - frozen, immutable default
    *,
    seed: int = 0,
    reward: Any = None,
    sim: Any = None,
    max_steps: int | None = None,
    use_reference: bool = True,
    eval_interval: int | None = None,
    keep_snapshots: int = 1,
    progress: Callable[[TrainingProgress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress_interval_s: float = 1.0,
    checkpoint_dir: Path | None = None,
    checkpoint_interval_s: float = 30.0,
    on_checkpoint: Callable[[Checkpoint], None] | None = None,
    max_checkpoint_buffer_bytes: int = 64 * 1024 * 1024,
    resume_from: Checkpoint | None = None,
    before_learning: Callable[[Any], None] | None = None,
    callbacks: Sequence[Any] = (),
) -> TrainedModel:
    """Train a DQN for ``problem`` guided by ``guide`` (paper §4.3).

    Args:
        problem: the validated problem.
        guide: the path whose waypoints the reward g follows (start to goal) [m].
        params: DQN hyper-parameters (Table 1 defaults).
        seed: seeds Python, NumPy and torch (``set_random_seed``), the action space and the
            environment's resets. Same seed, same parameters, same machine: same model.
        reward: the environment's ``RewardParams`` (paper values if ``None``).
        sim: the environment's ``SimParams`` (defaults if ``None``).
        max_steps: episode step limit (the environment derives one if ``None``).
        use_reference: ``False`` drops the reference-path reward g (§6.3.4 ablation).
        eval_interval: every this many steps, roll the policy out greedily in a separate
            environment and keep the best ``keep_snapshots`` snapshots that reach the goal;
            ``None`` or 0 turns it off. Evaluation draws no random numbers, so training is
            the same with or without it.
        keep_snapshots: how many goal-reaching snapshots to keep [1].
        progress: called with a :class:`TrainingProgress` every ``progress_interval_s``
            and once at the end.
        should_stop: polled every ``progress_interval_s``; true stops training.
        progress_interval_s: wall time between progress reports and stop checks [s].
        checkpoint_dir: where checkpoints are saved; ``None`` (or no ``on_checkpoint``)
            saves none.
        checkpoint_interval_s: wall time between checkpoints [s].
        on_checkpoint: called with each saved checkpoint; it owns the files.
        max_checkpoint_buffer_bytes: the replay buffer is saved only up to this size [bytes].
        resume_from: a checkpoint of the same problem and parameters to continue.
        before_learning: called with the new model before ``learn`` (the fast preset fills
            its replay buffer and pre-trains it there).
        callbacks: more stable-baselines3 callbacks, run after ours (e.g. an early stop).

    Raises:
        InvalidOption: ``seed``, ``progress_interval_s`` or ``keep_snapshots`` out of range.
        InvalidPath: a malformed guide.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise InvalidOption("must be an integer in [0, 2**32)", "training.seed")
    if not (math.isfinite(progress_interval_s) and progress_interval_s >= 0):
        raise InvalidOption("must be a non-negative number of seconds", "progress_interval_s")
    if isinstance(keep_snapshots, bool) or not isinstance(keep_snapshots, int):
        raise InvalidOption("must be an integer", "keep_snapshots")
    if keep_snapshots < 1:
        raise InvalidOption("must be at least 1", "keep_snapshots")
    ref = _check_reference(guide)

    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.utils import set_random_seed

    from tcfpp_core.learning.callbacks import (
        EpisodeStats,
        GreedySnapshots,
        ReportProgress,
        StopOnRequest,
    )

    def make_env() -> Any:
        return build_env(
            problem, ref, reward=reward, sim=sim, max_steps=max_steps, use_reference=use_reference
        )

    torch.set_num_threads(params.torch_threads)
    set_random_seed(seed)
    env = Monitor(make_env())
    env.reset(seed=seed)
    env.action_space.seed(seed)
    total = params.total_timesteps
    if resume_from is None:
        model = DQN("MlpPolicy", env, seed=seed, verbose=0, **params.sb3_kwargs())
    else:
        model = _resume(DQN, resume_from, env, seed)
    done_before = int(model.num_timesteps)
    stats = EpisodeStats()

    def snapshot() -> TrainingProgress:
        return TrainingProgress(
            timesteps=int(model.num_timesteps),
            total_timesteps=total,
            episodes=stats.episodes,
            mean_episode_reward=stats.mean_return,
            goal_reached_rate=stats.goal_rate,
            elapsed_s=stats.elapsed_s,
        )

    if before_learning is not None and resume_from is None:
        before_learning(model)  # a resumed model has had it (its weights and buffer say so)
    cbs: list[BaseCallback] = [stats]
    eval_env = make_env() if eval_interval else None
    snaps = None
    if eval_env is not None and eval_interval:
        snaps = GreedySnapshots(eval_env, eval_interval, total, keep_snapshots)
        cbs.append(snaps)
    if progress is not None:
        report = progress
        cbs.append(ReportProgress(lambda: report(snapshot()), progress_interval_s))
    stop = StopOnRequest(should_stop, progress_interval_s) if should_stop is not None else None
    if stop is not None:
        cbs.append(stop)
    if checkpoint_dir is not None and on_checkpoint is not None and checkpoint_interval_s > 0:
        from tcfpp_core.learning.callbacks import SaveCheckpoints

        cbs.append(
            SaveCheckpoints(
                checkpoint_dir, checkpoint_interval_s, on_checkpoint, max_checkpoint_buffer_bytes
            )
        )
    cbs.extend(callbacks)
    # Resuming: SB3 counts the budget on top of the steps done (reset_num_timesteps=False).
    model.learn(
        total_timesteps=max(0, total - done_before),
        callback=CallbackList(cbs),
        progress_bar=False,
        reset_num_timesteps=resume_from is None,
    )
    final = snapshot()
    if progress is not None:
        progress(final)
    base_env = env.unwrapped
    env_params = {
        "reward": jsonable(getattr(base_env, "reward_params", reward)),
        "sim": jsonable(getattr(base_env, "sim_params", sim)),
        "max_steps": getattr(base_env, "max_steps", max_steps),
    }
    env.close()
    if eval_env is not None:
        eval_env.close()
    return TrainedModel(
        model=model,
        snapshots=tuple(snaps.kept) if snaps is not None else (),
        progress=final,
        stopped=bool(stop is not None and stop.stopped),
        evaluations=snaps.evaluations if snaps is not None else 0,
        env_params=env_params,
    )


def _resume(dqn_cls: Any, checkpoint: Checkpoint, env: Any, seed: int) -> Any:
    """The model of ``checkpoint`` on ``env``, its replay buffer restored if it was saved."""
    from stable_baselines3.common.utils import set_random_seed

    model = dqn_cls.load(checkpoint.model_path, env=env, device="cpu")
    if checkpoint.buffer_path is not None:
        model.load_replay_buffer(checkpoint.buffer_path)
    # Fresh random streams for the rest of the run, and a fresh episode on the new env.
    set_random_seed(seed + checkpoint.timesteps)
    model.set_random_seed(seed + checkpoint.timesteps)
    env.reset(seed=seed + checkpoint.timesteps)
    model._last_obs = None
    return model
