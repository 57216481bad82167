"""Training a TCFPP policy with stable-baselines3's DQN (paper §4.3, §6.1, Table 1).

:func:`train_policy` builds ``tcfpp/TetheredRobot-v0`` for a problem and its reference
path, trains a DQN on CPU with every seed set, reports progress through a callback and
saves the policy as stable-baselines3's zip with our metadata.

Cancellation: ``should_stop`` is polled at every progress check (every
``progress_interval_s`` seconds of wall time, and on the first step); when it returns true
training stops cooperatively at that step and :func:`train_policy` **returns**
``TrainingOutcome(cancelled=True, policy_path=None)``. It never raises for a cancellation
and saves nothing for a cancelled run.

Snapshot selection (stable-baselines3's ``EvalCallback`` practice): every
``eval_interval`` steps the current policy is rolled out greedily in a separate environment;
the best snapshot (highest return) whose rollout reaches the goal is kept in memory. At the
end the final policy is saved if its greedy rollout reaches the goal, otherwise the kept
snapshot if there is one (the metadata's ``selected_policy`` says which). Evaluation draws
no random numbers, so the training itself is the same with or without it.

Metadata: the zip holds an extra member ``tcfpp_metadata.json`` (ignored by
stable-baselines3's loader), and the same JSON is written beside it as
``<policy>.json``: problem hash, problem, reference path, all parameters, seed and package
versions.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import time
import zipfile
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, is_dataclass
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tcfpp_core._types import Point
from tcfpp_core.exceptions import InvalidOption, InvalidPath
from tcfpp_core.learning.params import DQNParams
from tcfpp_core.problem import Problem, problem_to_dict

if TYPE_CHECKING:  # pragma: no cover
    from stable_baselines3 import DQN

__all__ = [
    "DEFAULT_EVAL_INTERVAL",
    "METADATA_MEMBER",
    "TrainingOutcome",
    "TrainingProgress",
    "build_env",
    "metadata_path_for",
    "problem_hash",
    "read_policy_metadata",
    "train_policy",
]

METADATA_MEMBER = "tcfpp_metadata.json"
"""Name of the metadata member added to the stable-baselines3 zip."""

DEFAULT_EVAL_INTERVAL = 2_000
"""Steps between greedy evaluations of the policy during training [environment steps].
The greedy policy changes a lot from one evaluation to the next on the bundled maps, so
evaluations are frequent; each costs one greedy episode, about 5% of the training time in
all at this interval."""

_STATS_WINDOW = 100
"""Episodes over which mean reward and goal-reached rate are taken (as SB3's logger)."""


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
    """

    timesteps: int
    total_timesteps: int
    episodes: int
    mean_episode_reward: float | None
    goal_reached_rate: float | None
    elapsed_s: float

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
        """Estimated remaining wall time [s] at the mean speed so far."""
        rate = self.steps_per_s
        if rate <= 0:
            return None
        return max(0.0, (self.total_timesteps - self.timesteps) / rate)

    def to_dict(self) -> dict[str, Any]:
        """JSON form, with ``fraction``, ``steps_per_s`` and ``eta_s``."""
        out = asdict(self)
        out.update(fraction=self.fraction, steps_per_s=self.steps_per_s, eta_s=self.eta_s)
        return out


@dataclass(frozen=True)
class TrainingOutcome:
    """What :func:`train_policy` returns.

    Attributes:
        cancelled: ``True`` when ``should_stop`` stopped the run (nothing saved then).
        policy_path: the stable-baselines3 zip, or ``None`` if cancelled.
        metadata_path: the JSON sidecar, or ``None`` if cancelled.
        progress: the last progress report (also sent to ``progress`` at the end).
        metadata: the metadata dictionary (also stored in the zip and the sidecar).
    """

    cancelled: bool
    policy_path: Path | None
    metadata_path: Path | None
    progress: TrainingProgress
    metadata: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {
            "cancelled": self.cancelled,
            "policy_path": str(self.policy_path) if self.policy_path else None,
            "metadata_path": str(self.metadata_path) if self.metadata_path else None,
            "progress": self.progress.to_dict(),
        }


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


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("tcfpp", "stable-baselines3", "torch", "gymnasium", "numpy", "shapely"):
        try:
            out[dist] = importlib_metadata.version(dist)
        except importlib_metadata.PackageNotFoundError:
            out[dist] = "unknown"
    return out


def _jsonable(obj: Any) -> Any:
    if is_dataclass(obj) and not isinstance(obj, type):
        return {k: _jsonable(v) for k, v in asdict(obj).items()}
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    return str(obj)


def _greedy_eval(model: Any, env: Any) -> tuple[bool, float]:
    """One greedy episode in ``env``: (reached the goal, return).

    The action is the arg-max of the Q-network, which is what ``predict(deterministic=True)``
    returns for DQN (its observation preprocessing is the identity for our ``Box``), without
    its per-call overhead: evaluations are frequent. It draws no random numbers and ``env``
    is not the training environment, so evaluating leaves the training trajectory exactly
    as it would be without it.
    """
    import torch

    q_net = model.q_net
    obs, _ = env.reset(seed=0)
    total = 0.0
    with torch.no_grad():
        while True:
            q = q_net(torch.as_tensor(obs, device=model.device).unsqueeze(0))
            obs, reward, terminated, truncated, info = env.step(int(q.argmax(dim=1).item()))
            total += float(reward)
            if terminated or truncated:
                return bool(info.get("reached_goal", False)), total


def _make_callback(
    total: int,
    progress: Callable[[TrainingProgress], None] | None,
    should_stop: Callable[[], bool] | None,
    interval_s: float,
    eval_env: Any = None,
    eval_interval: int | None = None,
) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class _ProgressCallback(BaseCallback):
        """Counts episodes, reports progress and stops when asked (cooperatively).

        ``should_stop`` is polled only at progress checks, so a remote flag (Redis) is
        read about once per ``interval_s`` rather than at every step.
        """

        def __init__(self) -> None:
            super().__init__(verbose=0)
            self.episodes = 0
            self.returns: deque[float] = deque(maxlen=_STATS_WINDOW)
            self.reached: deque[bool] = deque(maxlen=_STATS_WINDOW)
            self.cancelled = False
            self.t0 = time.monotonic()
            self.last_check = -math.inf
            # Best greedy snapshot that reached the goal: (return, timesteps, state_dict).
            self.best: tuple[float, int, dict[str, Any]] | None = None
            self.evals = 0

        def snapshot(self) -> TrainingProgress:
            n = len(self.returns)
            return TrainingProgress(
                timesteps=int(self.num_timesteps),
                total_timesteps=total,
                episodes=self.episodes,
                mean_episode_reward=(sum(self.returns) / n) if n else None,
                goal_reached_rate=(sum(self.reached) / n) if n else None,
                elapsed_s=time.monotonic() - self.t0,
            )

        def _on_training_start(self) -> None:
            self.t0 = time.monotonic()

        def _on_step(self) -> bool:
            dones = self.locals.get("dones")
            infos = self.locals.get("infos") or ()
            if dones is not None:
                for done, info in zip(dones, infos, strict=False):
                    if not done:
                        continue
                    self.episodes += 1
                    ep = info.get("episode")
                    if ep is not None:
                        self.returns.append(float(ep["r"]))
                        self.reached.append(bool(info.get("reached_goal", False)))
            if (
                eval_env is not None
                and eval_interval
                and self.num_timesteps % eval_interval == 0
                and self.num_timesteps < total
            ):
                self._evaluate()
            now = time.monotonic()
            if now - self.last_check >= interval_s:
                self.last_check = now
                if progress is not None:
                    progress(self.snapshot())
                if should_stop is not None and should_stop():
                    self.cancelled = True
                    return False
            return True

        def _evaluate(self) -> None:
            import copy

            self.evals += 1
            reached, ret = _greedy_eval(self.model, eval_env)
            if reached and (self.best is None or ret > self.best[0]):
                state = copy.deepcopy(self.model.policy.state_dict())
                self.best = (ret, int(self.num_timesteps), state)

    return _ProgressCallback()


def _save_policy(model: DQN, out_path: Path, meta: dict[str, Any]) -> tuple[Path, Path]:
    out_path.parent.mkdir(parents=True, exist_ok=True)
    model.save(out_path)
    text = json.dumps(meta, indent=2, sort_keys=True, allow_nan=False)
    with zipfile.ZipFile(out_path, "a", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr(METADATA_MEMBER, text)
    side = metadata_path_for(out_path)
    side.write_text(text + "\n", encoding="utf-8")
    return out_path, side


def train_policy(
    problem: Problem,
    reference_path: Sequence[Point],
    params: DQNParams = DQNParams(),  # noqa: B008 - frozen, immutable default
    *,
    seed: int = 0,
    reward: Any = None,
    sim: Any = None,
    max_steps: int | None = None,
    use_reference: bool = True,
    out_path: Path,
    progress: Callable[[TrainingProgress], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress_interval_s: float = 1.0,
    eval_interval: int | None = DEFAULT_EVAL_INTERVAL,
) -> TrainingOutcome:
    """Train a DQN policy for ``problem`` guided by ``reference_path`` (paper §4.3).

    Args:
        problem: the validated problem.
        reference_path: the homotopy-aware reference path (start to goal).
        params: DQN hyper-parameters (Table 1 defaults).
        seed: seeds Python, NumPy and torch (``set_random_seed``), the action space and the
            environment's resets. Same seed, same parameters, same machine: same policy.
        reward: the environment's ``RewardParams`` (paper values if ``None``).
        sim: the environment's ``SimParams`` (defaults if ``None``).
        max_steps: episode step limit (the environment derives one if ``None``).
        use_reference: ``False`` drops the reference-path reward g (§6.3.4 ablation).
        out_path: where to write the policy zip (``.zip`` is appended if missing).
        progress: called with a :class:`TrainingProgress` every ``progress_interval_s``
            and once at the end.
        should_stop: polled at each progress check; true stops training (see module doc).
        progress_interval_s: wall time between progress checks [s].
        eval_interval: every this many steps, roll the current policy out greedily in a
            separate environment and keep the best snapshot that reaches the goal (see the
            module doc); ``None`` or 0 turns it off.

    Returns:
        A :class:`TrainingOutcome`; ``cancelled=True`` if ``should_stop`` stopped it.

    Raises:
        InvalidOption: ``seed`` or ``progress_interval_s`` out of range.
        InvalidPath: a malformed reference path.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise InvalidOption("must be an integer in [0, 2**32)", "training.seed")
    if not (math.isfinite(progress_interval_s) and progress_interval_s >= 0):
        raise InvalidOption("must be a non-negative number of seconds", "progress_interval_s")
    ref = _check_reference(reference_path)
    out_path = Path(out_path)
    if out_path.suffix != ".zip":
        out_path = out_path.with_name(out_path.name + ".zip")

    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(params.torch_threads)
    set_random_seed(seed)
    env = Monitor(
        build_env(
            problem,
            ref,
            reward=reward,
            sim=sim,
            max_steps=max_steps,
            use_reference=use_reference,
        )
    )
    env.reset(seed=seed)
    env.action_space.seed(seed)
    model = DQN("MlpPolicy", env, seed=seed, verbose=0, **params.sb3_kwargs())
    eval_env = None
    if eval_interval:
        eval_env = build_env(
            problem, ref, reward=reward, sim=sim, max_steps=max_steps, use_reference=use_reference
        )
    callback = _make_callback(
        params.total_timesteps,
        progress,
        should_stop,
        progress_interval_s,
        eval_env,
        eval_interval,
    )
    model.learn(total_timesteps=params.total_timesteps, callback=callback, progress_bar=False)
    final = callback.snapshot()
    selected: dict[str, Any] = {"timesteps": final.timesteps, "reason": "final"}
    if eval_env is not None and not callback.cancelled:
        reached, _ = _greedy_eval(model, eval_env)
        selected["final_reached_goal"] = reached
        if not reached and callback.best is not None:
            best_ret, best_t, state = callback.best
            model.policy.load_state_dict(state)
            selected = {
                "timesteps": best_t,
                "reason": "best greedy snapshot reaching the goal (final policy did not)",
                "final_reached_goal": False,
                "return": best_ret,
            }
        eval_env.close()
    if progress is not None:
        progress(final)
    env.close()
    base_env = env.unwrapped
    meta: dict[str, Any] = {
        "format": "tcfpp-policy/1",
        "algorithm": "DQN",
        "problem_hash": problem_hash(problem),
        "problem": problem_to_dict(problem),
        "reference_path": [list(p) for p in ref],
        "training": params.to_dict(),
        "seed": seed,
        "use_reference": use_reference,
        "max_steps": max_steps,
        "reward": _jsonable(getattr(base_env, "reward_params", reward)),
        "sim": _jsonable(getattr(base_env, "sim_params", sim)),
        "timesteps": final.timesteps,
        "episodes": final.episodes,
        "elapsed_s": final.elapsed_s,
        "final_progress": final.to_dict(),
        "eval_interval": eval_interval,
        "selected_policy": selected,
        "versions": _versions(),
    }
    if callback.cancelled:
        return TrainingOutcome(True, None, None, final, meta)
    policy_path, side = _save_policy(model, out_path, _jsonable(meta))
    return TrainingOutcome(False, policy_path, side, final, meta)
