"""DQN training speed: TCFPP on a bundled Dots problem vs. a trivial 3-D environment.

Both runs use the same stable-baselines3 DQN, network and hyper-parameters (paper Table 1,
``DQNParams()``), the same budget and one torch thread, in this one process, so that the
ratio shows what the tethered-robot simulator costs next to learning itself. The target
is a ratio of at least 0.8.

    .venv/bin/python benchmarks/training.py [--timesteps 20000] [--map dots-1]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tcfpp_core.learning.params import DQNParams


class TrivialEnv(gym.Env[np.ndarray, np.int64]):
    """A 3-dimensional observation, 3 actions, constant dynamics, 100-step episodes."""

    def __init__(self) -> None:
        super().__init__()
        self.observation_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.action_space = spaces.Discrete(3)
        self._t = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._t = 0
        return np.zeros(3, dtype=np.float32), {}

    def step(self, action: np.int64 | int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._t += 1
        obs = np.full(3, (self._t % 10) / 10.0, dtype=np.float32)
        return obs, float(action == 1), False, self._t >= 100, {}


def _time_sb3(env: gym.Env[np.ndarray, np.int64], params: DQNParams, seed: int) -> float:
    import torch
    from stable_baselines3 import DQN
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(params.torch_threads)
    set_random_seed(seed)
    model = DQN("MlpPolicy", env, seed=seed, verbose=0, **params.sb3_kwargs())
    t0 = time.perf_counter()
    model.learn(total_timesteps=params.total_timesteps)
    return params.total_timesteps / (time.perf_counter() - t0)


def main() -> None:
    from tcfpp_core.homotopy.reference import compute_reference_path
    from tcfpp_core.learning.train import train_policy
    from tcfpp_core.maps import load_problem

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--map", default="dots-1")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    params = DQNParams(total_timesteps=args.timesteps)
    problem = load_problem(args.map)
    ref = compute_reference_path(problem)
    assert ref.reference_path is not None
    print(
        f"budget {args.timesteps} steps, learning_starts {params.learning_starts}, "
        f"net {list(params.net_arch)}, train_freq {params.train_freq}, 1 torch thread"
    )
    for rep in range(args.repeats):
        trivial = _time_sb3(TrivialEnv(), params, seed=rep)
        with tempfile.TemporaryDirectory() as tmp:
            out = train_policy(
                problem, ref.reference_path, params, seed=rep, out_path=Path(tmp) / "p.zip"
            )
        tcfpp = out.progress.steps_per_s
        print(
            f"run {rep}: SB3 DQN on TrivialEnv: {trivial:8.0f} steps/s | "
            f"TCFPP on {args.map}: {tcfpp:8.0f} steps/s | ratio {tcfpp / trivial:.2f}"
        )


if __name__ == "__main__":
    main()
