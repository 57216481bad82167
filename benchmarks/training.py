"""DQN training speed: TCFPP on a bundled problem vs. a trivial 3-D environment, and the
physical floor: plain torch doing the same gradient steps of the same network.

Part 1. Both runs use the same stable-baselines3 DQN, network and hyper-parameters (paper
Table 1, ``DQNParams()``), the same budget and one torch thread, in this one process, so
that the ratio shows what the tethered-robot simulator costs next to learning itself (the
target is a ratio of at least 0.8). The TCFPP run includes the pipeline's greedy
evaluations every 2,000 steps.

Part 2 (the floor). For each preset (``--presets``), one train-and-plan run on the map as
a job runs it, and a plain-torch loop that makes exactly the gradient steps that run made
(for DQN: ``(steps − learning_starts) / train_freq × gradient_steps``; for the fast preset
also its pre-training steps), on the same network (its Fourier features included), batch
size, Adam and one thread, with random mini-batches and nothing else: no environment, no
replay buffer, no target network. Each preset's wall time is printed as a ratio to that
floor. The ``table1`` and ``paper`` presets run with ``--timesteps`` (their 300,000 steps
take minutes; the ratio does not depend much on the budget).

    ./dev bench training [--timesteps 20000] [--map dots-1] [--presets fast table1]
"""

from __future__ import annotations

import argparse
import time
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


def floor_s(params: DQNParams, obs_space: spaces.Box, gradient_steps: int, seed: int = 0) -> float:
    """Wall time [s] of ``gradient_steps`` plain-torch Adam steps of the Q-network of
    ``params`` (Huber loss on random mini-batches of ``batch_size``)."""
    import torch
    from stable_baselines3 import DQN

    torch.set_num_threads(params.torch_threads)
    torch.manual_seed(seed)

    class _Space(gym.Env[np.ndarray, np.int64]):
        observation_space = obs_space
        action_space = spaces.Discrete(3)

    # SB3 builds the very same network (features, widths, activations); only its q_net is used
    q_net = DQN("MlpPolicy", _Space(), seed=seed, **params.sb3_kwargs()).q_net
    opt = torch.optim.Adam(q_net.parameters(), lr=params.learning_rate)
    high = torch.as_tensor(obs_space.high, dtype=torch.float32)
    b = params.batch_size
    t0 = time.perf_counter()
    for _ in range(gradient_steps):
        obs = torch.rand(b, 3) * high
        act = torch.randint(0, 3, (b, 1))
        target = torch.rand(b)
        loss = torch.nn.functional.smooth_l1_loss(q_net(obs).gather(1, act).squeeze(1), target)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return time.perf_counter() - t0


def _gradient_steps(params: Any, timesteps: int, meta: dict[str, Any]) -> int:
    d = params.dqn
    rl = max(0, timesteps - d.learning_starts) // d.train_freq * d.gradient_steps
    pre = 0
    if params.fast is not None:
        rounds = int((meta.get("fast") or {}).get("dagger_rounds", 0))
        pre = params.fast.pretrain_steps + rounds * (params.fast.pretrain_steps // 2)
    return rl + pre


def floor_report(map_name: str, presets: list[str], timesteps: int) -> None:
    """Part 2 of the module doc."""
    import tempfile
    from pathlib import Path

    from tcfpp_core.learning.pipeline import train_and_plan
    from tcfpp_core.learning.presets import preset_params
    from tcfpp_core.maps import load_problem

    problem = load_problem(map_name)
    for name in presets:
        over = {} if name == "fast" else {"total_timesteps": timesteps}
        params = preset_params(name, over)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            plan = train_and_plan(problem, params, seed=0, out_path=Path(tmp) / "p.zip")
            wall = time.perf_counter() - t0
        assert plan.progress is not None
        steps = plan.progress.timesteps
        grads = _gradient_steps(params, steps, plan.metadata)
        w, h = problem.map.width, problem.map.height
        box = spaces.Box(
            low=np.array([0.0, 0.0, -np.pi], dtype=np.float32),
            high=np.array([w, h, np.pi], dtype=np.float32),
        )
        floor = floor_s(params.dqn, box, grads)
        print(
            f"preset {name:6}: {steps:6d} env steps, {grads:6d} gradient steps, net "
            f"{list(params.dqn.net_arch)} | run {wall:7.1f} s | plain-torch floor "
            f"{floor:6.1f} s ({1000 * floor / max(grads, 1):.2f} ms/step) | ratio "
            f"{wall / floor if floor > 0 else float('nan'):5.1f} | reached {plan.reached_goal}"
        )


def main() -> None:
    from tcfpp_core.homotopy.reference import compute_reference_path
    from tcfpp_core.learning.pipeline import DEFAULT_EVAL_INTERVAL
    from tcfpp_core.learning.train import train_dqn
    from tcfpp_core.maps import load_problem

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--map", default="dots-1")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument(
        "--presets", nargs="*", default=["fast", "table1"], help="presets of part 2 (none: skip)"
    )
    ap.add_argument("--skip-sb3", action="store_true", help="skip part 1")
    args = ap.parse_args()
    if args.presets:
        floor_report(args.map, args.presets, args.timesteps)
    if args.skip_sb3:
        return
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
        out = train_dqn(
            problem, ref.reference_path, params, seed=rep, eval_interval=DEFAULT_EVAL_INTERVAL
        )
        tcfpp = out.progress.steps_per_s
        print(
            f"run {rep}: SB3 DQN on TrivialEnv: {trivial:8.0f} steps/s | "
            f"TCFPP on {args.map}: {tcfpp:8.0f} steps/s | ratio {tcfpp / trivial:.2f}"
        )


if __name__ == "__main__":
    main()
