"""The fast preset's parts: demonstrations in the replay buffer, DQfD pre-training, early stop.

Beyond the paper. A Table 1 run takes 75,000 gradient steps of a [256, 256] network,
more than a minute on one core whatever happens around them; a plan in seconds needs
fewer gradient steps. So the fast preset (:data:`tcfpp_core.learning.presets.PRESETS`)

1. drives the training environment with the guide's heading controller
   (:mod:`tcfpp_core.learning.demo`) and puts those transitions in the DQN's replay
   buffer (:func:`prefill_replay_buffer`);
2. pre-trains the Q-network on them (:func:`pretrain_q_network`) with the loss of DQN from
   demonstrations (Hester et al. 2018, Eq. 2–3 there): the 1-step TD loss plus the
   large-margin classification loss ``max_a [Q(s, a) + l(a_E, a)] − Q(s, a_E)``, where
   ``l`` is ``margin`` for ``a ≠ a_E`` and 0 otherwise;
3. trains DQN from there with little exploration, a smaller network and a budget of at most
   40,000 steps, and stops early (:class:`StopWhenPlanned`, stable-baselines3's
   ``EvalCallback``/``StopTrainingOnRewardThreshold`` pattern) when the greedy policy's
   plan reaches the goal by tracking with contacts no worse than the guide's at
   ``patience`` consecutive checks.

The pre-training loop is written in plain torch because stable-baselines3's ``DQN.train``
has no supervised term; it updates the same ``q_net`` and ``q_net_target`` with the
model's own optimizer, so training continues from it unchanged.

This module imports stable-baselines3 at module level; it is imported only when training
starts.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from tcfpp_core.learning.demo import Demonstrations
from tcfpp_core.learning.params import FastParams

__all__ = [
    "StopWhenPlanned",
    "prefill_replay_buffer",
    "pretrain_q_network",
]


def prefill_replay_buffer(model: Any, demos: Demonstrations) -> int:
    """Add the demonstrations' transitions to ``model.replay_buffer``; returns how many.

    The buffer is stable-baselines3's ring buffer: with ``buffer_size`` larger than the
    budget plus the demonstrations, none of them is overwritten during training.
    """
    buf = model.replay_buffer
    for i in range(len(demos)):
        buf.add(
            demos.obs[i : i + 1],
            demos.next_obs[i : i + 1],
            demos.actions[i : i + 1].reshape(1, 1),
            demos.rewards[i : i + 1],
            demos.dones[i : i + 1],
            [{}],
        )
    return len(demos)


def pretrain_q_network(
    model: Any,
    demos: Demonstrations,
    params: FastParams,
    *,
    seed: int = 0,
    steps: int | None = None,
) -> float:
    """DQfD pre-training of ``model.q_net`` on ``demos`` (see the module doc).

    Args:
        model: a stable-baselines3 ``DQN``.
        demos: the transitions; the margin loss uses their ``expert_actions``.
        params: the pre-training settings.
        seed: seeds the mini-batch draws.
        steps: gradient steps (``params.pretrain_steps`` if ``None``).

    Returns:
        the fraction of demonstration states whose greedy action is the controller's.
    """
    import torch
    import torch.nn.functional as F

    if len(demos) == 0:
        return 0.0
    gen = torch.Generator().manual_seed(seed)
    device = model.device
    obs = torch.as_tensor(demos.obs, device=device)
    nxt = torch.as_tensor(demos.next_obs, device=device)
    act = torch.as_tensor(demos.actions, device=device).long().unsqueeze(1)
    expert = torch.as_tensor(demos.expert_actions, device=device).long().unsqueeze(1)
    rew = torch.as_tensor(demos.rewards, device=device)
    done = torch.as_tensor(demos.dones.astype(np.float32), device=device)
    q_net, q_target = model.q_net, model.q_net_target
    optimizer = model.policy.optimizer
    gamma = float(model.gamma)
    n = len(demos)
    batch = min(params.pretrain_batch_size, n)
    q_target.load_state_dict(q_net.state_dict())
    # stable-baselines3 sets the DQN's own learning rate again at every training call
    for group in optimizer.param_groups:
        group["lr"] = params.pretrain_learning_rate
    q_net.train(True)
    for step in range(params.pretrain_steps if steps is None else steps):
        idx = torch.randint(0, n, (batch,), generator=gen)
        q = q_net(obs[idx])
        with torch.no_grad():
            nq = q_target(nxt[idx]).max(dim=1).values
            target = rew[idx] + gamma * (1.0 - done[idx]) * nq
        td = F.smooth_l1_loss(q.gather(1, act[idx]).squeeze(1), target)
        e = expert[idx]
        margins = torch.full_like(q, params.margin).scatter(1, e, 0.0)
        large_margin = ((q + margins).max(dim=1).values - q.gather(1, e).squeeze(1)).mean()
        loss = td + params.margin_weight * large_margin
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(q_net.parameters(), float(model.max_grad_norm))
        optimizer.step()
        if (step + 1) % params.target_sync == 0:
            q_target.load_state_dict(q_net.state_dict())
    q_target.load_state_dict(q_net.state_dict())
    q_net.train(False)
    with torch.no_grad():
        agree = (q_net(obs).argmax(dim=1, keepdim=True) == expert).float().mean()
    return float(agree)


class StopWhenPlanned(BaseCallback):
    """Every ``interval`` steps, ``check(model, t)``; stop after ``patience`` passes in a row.

    ``check`` is the pipeline's test of the current greedy policy (its plan reaches the
    goal by tracking with contacts no worse than the guide's); the counter starts at
    ``initial_passes`` (the check made before training, right after pre-training).
    """

    def __init__(
        self,
        check: Callable[[Any, int], bool],
        interval: int,
        patience: int,
        initial_passes: int = 0,
    ) -> None:
        super().__init__(verbose=0)
        self._check = check
        self.interval = interval
        self.patience = patience
        self.passes = initial_passes
        self.checks = 0
        self.stopped_early = False

    def _on_step(self) -> bool:
        if self.passes >= self.patience:  # enough passes before training began
            self.stopped_early = True
            return False
        t = int(self.num_timesteps)
        if t % self.interval != 0:
            return True
        self.checks += 1
        self.passes = self.passes + 1 if self._check(self.model, t) else 0
        if self.passes >= self.patience:
            self.stopped_early = True
            return False
        return True
