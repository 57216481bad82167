"""Fourier features of the observation for the Q-network (the fast preset; not in the paper).

The observation is the discretised pose ``(x [m], y [m], θ [rad])`` (§6.1). A small MLP on
raw metres has trouble drawing the sharp, path-shaped boundaries between "turn" and
"straight"; a fixed Fourier embedding of the position (Tancik et al. 2020, "Fourier
features let networks learn high frequency functions in low dimensional domains") and
``(cos θ, sin θ)`` for the heading make them easy. The frequencies are fixed octaves, not
random, so that a policy is reproducible from its zip alone:

    φ(s) = [x̃, ỹ, cos θ, sin θ] ++ [cos(2^k π x̃), sin(2^k π x̃), cos(2^k π ỹ), sin(2^k π ỹ)]_k

for ``k = 0 … octaves − 1``, with ``x̃ = x / width``, ``ỹ = y / height`` from the
observation space's bounds.

This module imports torch and stable-baselines3 at module level; it is imported only when
a policy is built or loaded.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

__all__ = ["FourierFeatures", "fourier_dim"]


def fourier_dim(octaves: int) -> int:
    """Length of φ(s) for ``octaves`` octaves."""
    return 4 + 4 * octaves


class FourierFeatures(BaseFeaturesExtractor):  # type: ignore[misc]
    """φ(s) of the module doc, for a ``Box`` observation ``(x, y, θ)``.

    Args:
        observation_space: the environment's observation space (gives width and height).
        octaves: number of frequency octaves ``k`` [1].
    """

    scale: torch.Tensor
    freqs: torch.Tensor

    def __init__(self, observation_space: spaces.Box, octaves: int = 4) -> None:
        super().__init__(observation_space, fourier_dim(octaves))
        high = torch.as_tensor(observation_space.high[:2], dtype=torch.float32)
        self.register_buffer("scale", 1.0 / torch.clamp(high, min=1e-6))
        freqs = math.pi * 2.0 ** torch.arange(octaves, dtype=torch.float32)
        self.register_buffer("freqs", freqs)

    def forward(self, observations: torch.Tensor) -> Any:
        xy = observations[:, :2] * self.scale
        th = observations[:, 2:3]
        ang = (xy.unsqueeze(-1) * self.freqs).flatten(1)
        return torch.cat([xy, torch.cos(th), torch.sin(th), torch.cos(ang), torch.sin(ang)], 1)
