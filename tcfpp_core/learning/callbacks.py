"""stable-baselines3 callbacks of TCFPP training, one job each (as SB3's own callbacks).

* :class:`EpisodeStats` counts finished episodes and keeps the returns and goal flags of
  the last :data:`STATS_WINDOW` of them (as SB3's logger does);
* :class:`ReportProgress` sends a :class:`~tcfpp_core.learning.train.TrainingProgress`
  every ``interval_s`` seconds of wall time;
* :class:`StopOnRequest` polls ``should_stop`` every ``interval_s`` seconds and stops
  training cooperatively (``_on_step`` returning ``False``) when it answers true;
* :class:`SaveCheckpoints` saves the model (and its replay buffer when it is small) every
  ``interval_s`` seconds and hands the :class:`Checkpoint` on, so that an interrupted run
  can resume from it (:func:`~tcfpp_core.learning.train.train_dqn`'s ``resume_from``);
* :class:`GreedySnapshots` rolls the current policy out greedily every ``eval_interval``
  steps in a separate environment and keeps the ``keep`` best snapshots (by greedy
  return) whose rollout reached the goal.

This module imports stable-baselines3 at module level; it is imported only when training
starts (``tcfpp_core.learning`` itself stays light).
"""

from __future__ import annotations

import copy
import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

__all__ = [
    "STATS_WINDOW",
    "Checkpoint",
    "EpisodeStats",
    "GreedySnapshots",
    "ReportProgress",
    "SaveCheckpoints",
    "Snapshot",
    "StopOnRequest",
    "greedy_episode",
]

STATS_WINDOW = 100
"""Episodes over which the mean return and the goal-reached rate are taken [episodes]."""


class EpisodeStats(BaseCallback):
    """Counts finished episodes; keeps the last :data:`STATS_WINDOW` returns and goal flags.

    The returns are the ``Monitor`` wrapper's ``info["episode"]["r"]``; the goal flag is the
    environment's ``info["reached_goal"]`` on the episode's last step.
    """

    def __init__(self) -> None:
        super().__init__(verbose=0)
        self.episodes = 0
        self.returns: deque[float] = deque(maxlen=STATS_WINDOW)
        self.reached: deque[bool] = deque(maxlen=STATS_WINDOW)
        self.t0 = time.monotonic()

    def _on_training_start(self) -> None:
        self.t0 = time.monotonic()

    def _on_step(self) -> bool:
        dones = self.locals.get("dones")
        if dones is None:
            return True
        for done, info in zip(dones, self.locals.get("infos") or (), strict=False):
            if not done:
                continue
            self.episodes += 1
            ep = info.get("episode")
            if ep is not None:
                self.returns.append(float(ep["r"]))
                self.reached.append(bool(info.get("reached_goal", False)))
        return True

    @property
    def mean_return(self) -> float | None:
        """Mean return of the kept episodes, ``None`` before the first one ends."""
        return sum(self.returns) / len(self.returns) if self.returns else None

    @property
    def goal_rate(self) -> float | None:
        """Fraction of the kept episodes that reached the goal, ``None`` before the first."""
        return sum(self.reached) / len(self.reached) if self.reached else None

    @property
    def elapsed_s(self) -> float:
        """Wall time since training started [s]."""
        return time.monotonic() - self.t0


class _Every(BaseCallback):
    """Runs :meth:`_tick` on the first step and then every ``interval_s`` of wall time."""

    def __init__(self, interval_s: float) -> None:
        super().__init__(verbose=0)
        self.interval_s = interval_s
        self._last = -math.inf

    def _on_step(self) -> bool:
        now = time.monotonic()
        if now - self._last < self.interval_s:
            return True
        self._last = now
        return self._tick()

    def _tick(self) -> bool:  # pragma: no cover - overridden
        return True


class ReportProgress(_Every):
    """Calls ``report()`` every ``interval_s`` seconds (it builds and sends the progress)."""

    def __init__(self, report: Callable[[], None], interval_s: float) -> None:
        super().__init__(interval_s)
        self._report = report

    def _tick(self) -> bool:
        self._report()
        return True


class StopOnRequest(_Every):
    """Stops training when ``should_stop()`` is true, polled every ``interval_s`` seconds.

    Polling on a wall-time interval reads a remote flag (Redis) about once per interval
    rather than at every step.
    """

    def __init__(self, should_stop: Callable[[], bool], interval_s: float) -> None:
        super().__init__(interval_s)
        self._should_stop = should_stop
        self.stopped = False

    def _tick(self) -> bool:
        if self._should_stop():
            self.stopped = True
            return False
        return True


@dataclass(frozen=True)
class Checkpoint:
    """A saved training state.

    Attributes:
        model_path: the model as stable-baselines3's ``save`` writes it (weights, optimizer,
            step count, exploration schedule).
        buffer_path: the replay buffer (``save_replay_buffer``), or ``None`` when it was
            larger than the limit and was not saved (a resumed run then refills it).
        timesteps: training steps done when it was saved.
    """

    model_path: Path
    buffer_path: Path | None
    timesteps: int


def _buffer_bytes(buffer: Any) -> int:
    import numpy as np

    return sum(v.nbytes for v in vars(buffer).values() if isinstance(v, np.ndarray))


class SaveCheckpoints(BaseCallback):
    """Saves a :class:`Checkpoint` into ``directory`` every ``interval_s`` seconds of wall
    time (the first one interval in) and passes it to ``on_saved``, which owns the files.

    Checkpoints are taken at a multiple of the model's ``train_freq``, where a rollout
    ends, so that a resumed run ends exactly at its budget. The replay buffer is saved
    with it only if its arrays take at most ``max_buffer_bytes``.
    """

    def __init__(
        self,
        directory: Path,
        interval_s: float,
        on_saved: Callable[[Checkpoint], None],
        max_buffer_bytes: int,
    ) -> None:
        super().__init__(verbose=0)
        self.directory = Path(directory)
        self.interval_s = interval_s
        self.on_saved = on_saved
        self.max_buffer_bytes = max_buffer_bytes
        self._last = time.monotonic()

    def _on_training_start(self) -> None:
        self._last = time.monotonic()

    def _on_step(self) -> bool:
        model: Any = self.model  # an off-policy algorithm (DQN): it has a replay buffer
        t = int(self.num_timesteps)
        every = int(getattr(getattr(model, "train_freq", None), "frequency", 1) or 1)
        if time.monotonic() - self._last < self.interval_s or t % every:
            return True
        self._last = time.monotonic()
        self.directory.mkdir(parents=True, exist_ok=True)
        model_path = self.directory / f"checkpoint-{t}.zip"
        model.save(model_path)
        buffer_path: Path | None = None
        buffer = getattr(model, "replay_buffer", None)
        if buffer is not None and _buffer_bytes(buffer) <= self.max_buffer_bytes:
            buffer_path = self.directory / f"buffer-{t}.pkl"
            model.save_replay_buffer(buffer_path)
        self.on_saved(Checkpoint(model_path, buffer_path, t))
        return True


@dataclass(frozen=True)
class Snapshot:
    """A copy of the Q-network's weights taken at a greedy evaluation.

    Attributes:
        timesteps: training steps done when it was taken.
        greedy_return: return of its greedy episode.
        state_dict: ``model.policy.state_dict()``, deep-copied.
    """

    timesteps: int
    greedy_return: float
    state_dict: dict[str, Any]

    @property
    def source(self) -> str:
        """``"snapshot@N"``: the label of a plan this snapshot produced."""
        return f"snapshot@{self.timesteps}"


def greedy_episode(model: Any, env: Any) -> tuple[bool, float]:
    """One greedy episode of ``model`` in ``env``: (reached the goal, return).

    The action is the arg-max of the Q-network, which is what ``predict(deterministic=True)``
    returns for DQN (its observation preprocessing is the identity for our ``Box``), without
    its per-call overhead. It draws no random numbers and ``env`` is not the training
    environment, so evaluating leaves the training trajectory exactly as it would be
    without it.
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


class GreedySnapshots(BaseCallback):
    """Greedy evaluation every ``eval_interval`` steps; keeps the best goal-reaching ones.

    stable-baselines3's ``EvalCallback`` practice, with our own selection: a snapshot is
    kept only if its greedy episode reached the goal, and of those the ``keep`` with the
    highest return, best first (:attr:`kept`). The last step of the budget is not evaluated
    here: the final policy is the pipeline's first candidate anyway.
    """

    def __init__(self, eval_env: Any, eval_interval: int, total: int, keep: int) -> None:
        super().__init__(verbose=0)
        self.eval_env = eval_env
        self.eval_interval = eval_interval
        self.total = total
        self.keep = keep
        self.evaluations = 0
        self.kept: list[Snapshot] = []

    def _on_step(self) -> bool:
        t = int(self.num_timesteps)
        if t % self.eval_interval == 0 and t < self.total:
            self.evaluations += 1
            reached, ret = greedy_episode(self.model, self.eval_env)
            if reached and self._worth_keeping(ret):
                state = copy.deepcopy(self.model.policy.state_dict())
                self.kept.append(Snapshot(t, ret, state))
                # Stable sort: of equal returns the earlier snapshot ranks first.
                self.kept.sort(key=lambda s: -s.greedy_return)
                del self.kept[self.keep :]
        return True

    def _worth_keeping(self, ret: float) -> bool:
        return len(self.kept) < self.keep or ret > self.kept[-1].greedy_return
