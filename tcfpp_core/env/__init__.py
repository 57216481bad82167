"""The TCFPP Gymnasium environment; importing this package registers ``tcfpp/TetheredRobot-v0``.

``gymnasium.make("tcfpp/TetheredRobot-v0", problem=..., reference_path=...)`` takes the
keyword arguments of :class:`~tcfpp_core.env.tethered.TetheredRobotEnv`.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from tcfpp_core.env.reward import REWARD_TERMS, RewardParams, reward_params_from_dict
from tcfpp_core.env.tethered import ENV_ID, TetheredRobotEnv

__all__ = [
    "ENV_ID",
    "REWARD_TERMS",
    "RewardParams",
    "TetheredRobotEnv",
    "reward_params_from_dict",
]

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="tcfpp_core.env.tethered:TetheredRobotEnv")
