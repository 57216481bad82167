"""DQN hyper-parameters of TCFPP training (paper Table 1, §6.1).

Every field is a keyword argument of stable-baselines3's :class:`~stable_baselines3.DQN`
(or of its policy), with the paper's value as the default. Fields the paper does not give
(``train_freq``, ``gradient_steps``, ``max_grad_norm``, ``tau``) keep stable-baselines3's own
defaults, since the paper says its runs used stable-baselines3 (§6).

Options come from JSON through :meth:`DQNParams.from_dict`, which rejects unknown names and
out-of-range values with :class:`~tcfpp_core.exceptions.InvalidOption` naming the field as
``training.<name>``. :class:`FastParams` holds the fast preset's settings beyond the DQN's
(demonstrations, pre-training, early stopping).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from tcfpp_core.exceptions import InvalidOption

__all__ = ["MAX_NET_WIDTH", "MAX_TOTAL_TIMESTEPS", "DQNParams", "FastParams"]

MAX_TOTAL_TIMESTEPS = 5_000_000
"""Largest training budget accepted [environment steps]: about 17x the paper's 300,000,
roughly two hours on one core of our 2-core machine."""

MAX_NET_WIDTH = 4096
"""Widest hidden layer accepted [units]."""

_MAX_LAYERS = 8


@dataclass(frozen=True)
class DQNParams:
    """Hyper-parameters of the Deep Q-Network (paper Table 1 unless said otherwise).

    The optimizer is Adam (Kingma & Ba 2014; Table 1), stable-baselines3's default for DQN,
    and the Q-network is an MLP with ReLU activations (§6.1); neither is a field.
    """

    learning_rate: float = 1e-3
    """Adam learning rate [1] (Table 1: 0.001)."""

    gamma: float = 0.9
    """Discount factor γ [1] (Table 1: 0.9)."""

    buffer_size: int = 10_000
    """Replay-buffer capacity [transitions] (Table 1: 10,000)."""

    batch_size: int = 32
    """Mini-batch size [transitions] (Table 1: 32)."""

    total_timesteps: int = 300_000
    """Training budget [environment steps] (Table 1 "Total episodes 300,000", which §6 calls
    "total timesteps, as defined in stable-baselines3"; see ``docs/paper-notes.md``). At most
    :data:`MAX_TOTAL_TIMESTEPS`."""

    target_update_interval: int = 30
    """Steps between target-network updates [environment steps] (Table 1: 30)."""

    learning_starts: int = 5_000
    """Steps of pure exploration before the first gradient step [environment steps]
    (Table 1: 5,000)."""

    exploration_fraction: float = 0.6
    """Fraction of ``total_timesteps`` over which ε decays linearly [1] (Table 1: 0.6)."""

    exploration_initial_eps: float = 0.9
    """Initial ε of ε-greedy exploration [1] (Table 1: 0.9)."""

    exploration_final_eps: float = 0.05
    """Final ε [1] (Table 1: 0.05)."""

    net_arch: tuple[int, ...] = (256, 256)
    """Hidden-layer widths of the Q-network [units] (§6.1: two layers of 256, ReLU)."""

    fourier_octaves: int = 0
    """Octaves of the Fourier features of the observation fed to the Q-network [1]
    (:mod:`tcfpp_core.learning.features`); 0 feeds the observation as it is, as the paper
    does. Not in the paper: the fast preset uses them."""

    train_freq: int = 4
    """Environment steps between gradient updates [environment steps]. Not in the paper:
    stable-baselines3's default."""

    gradient_steps: int = 1
    """Gradient steps per update [1]. Not in the paper: stable-baselines3's default."""

    max_grad_norm: float = 10.0
    """Gradient-norm clipping [1]. Not in the paper: stable-baselines3's default."""

    torch_threads: int = 1
    """Torch intra-op threads [threads], set explicitly with ``torch.set_num_threads``.
    One is fastest for this small network and keeps parallel runs from oversubscribing."""

    device: str = "cpu"
    """Torch device. Only ``"cpu"`` is supported: the paper's network is too small to gain
    from a GPU, and CPU runs are bit-for-bit reproducible."""

    def __post_init__(self) -> None:
        self._validate()

    def _validate(self) -> None:
        def bad(name: str, message: str) -> InvalidOption:
            return InvalidOption(message, f"training.{name}")

        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "net_arch":
                continue
            if f.name == "device":
                if value != "cpu":
                    raise bad(f.name, f"only 'cpu' is supported, got {value!r}")
                continue
            want_int = f.type in ("int", int)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise bad(f.name, f"must be a number, got {type(value).__name__}")
            if want_int and not float(value).is_integer():
                raise bad(f.name, f"must be an integer, got {value!r}")
            if not math.isfinite(float(value)):
                raise bad(f.name, "must be a finite number")
        if not 0 < self.total_timesteps <= MAX_TOTAL_TIMESTEPS:
            raise bad(
                "total_timesteps",
                f"must be between 1 and {MAX_TOTAL_TIMESTEPS}, got {self.total_timesteps}",
            )
        if self.learning_rate <= 0:
            raise bad("learning_rate", f"must be positive, got {self.learning_rate:g}")
        if not 0.0 <= self.gamma <= 1.0:
            raise bad("gamma", f"must be in [0, 1], got {self.gamma:g}")
        for name in ("buffer_size", "batch_size", "target_update_interval", "train_freq"):
            if getattr(self, name) < 1:
                raise bad(name, f"must be at least 1, got {getattr(self, name)}")
        if not 0 <= self.fourier_octaves <= 12:
            raise bad("fourier_octaves", "must be an integer in [0, 12]")
        for name in ("gradient_steps", "learning_starts"):
            if getattr(self, name) < 0:
                raise bad(name, f"must be non-negative, got {getattr(self, name)}")
        if self.batch_size > self.buffer_size:
            raise bad("batch_size", "must not exceed training.buffer_size")
        for name in ("exploration_fraction", "exploration_initial_eps", "exploration_final_eps"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise bad(name, f"must be in [0, 1], got {getattr(self, name):g}")
        if self.max_grad_norm <= 0:
            raise bad("max_grad_norm", "must be positive")
        if not 1 <= self.torch_threads <= 64:
            raise bad("torch_threads", "must be between 1 and 64")
        arch = self.net_arch
        if not isinstance(arch, tuple) or not 1 <= len(arch) <= _MAX_LAYERS:
            raise bad("net_arch", f"must be a list of 1 to {_MAX_LAYERS} layer widths")
        for i, w in enumerate(arch):
            if isinstance(w, bool) or not isinstance(w, int) or not 1 <= w <= MAX_NET_WIDTH:
                raise bad(f"net_arch[{i}]", f"must be an integer in [1, {MAX_NET_WIDTH}]")

    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        *,
        ignore: Iterable[str] = (),
        base: DQNParams | None = None,
    ) -> DQNParams:
        """Build from decoded JSON; missing names keep their defaults (or ``base``'s).

        Args:
            data: ``{"learning_rate": 0.001, "net_arch": [256, 256], ...}``.
            ignore: names to skip silently (e.g. ``{"seed"}``, which is an argument of
                :func:`~tcfpp_core.learning.pipeline.train_and_plan`, not a hyper-parameter).
            base: the values of the names not given (a preset's); ``None``: Table 1.

        Raises:
            InvalidOption: ``field="training.<name>"`` for an unknown name or a bad value.
        """
        if not isinstance(data, Mapping):
            raise InvalidOption("must be an object", "training")
        known = {f.name for f in fields(cls)}
        skip = set(ignore)
        kwargs: dict[str, Any] = {}
        for key, value in data.items():
            if key in skip:
                continue
            if key not in known:
                raise InvalidOption(
                    f"unknown hyper-parameter; known ones are {sorted(known)}",
                    f"training.{key}",
                )
            if key == "net_arch":
                if isinstance(value, str | bytes) or not isinstance(value, list | tuple):
                    raise InvalidOption("must be a list of layer widths", "training.net_arch")
                value = tuple(value)
            elif (
                key != "device"
                and isinstance(value, float)
                and value.is_integer()
                and cls._is_int_field(key)
            ):
                value = int(value)
            kwargs[key] = value
        if base is not None:
            return replace(base, **kwargs)
        return cls(**kwargs)

    @classmethod
    def _is_int_field(cls, name: str) -> bool:
        return any(f.name == name and f.type in ("int", int) for f in fields(cls))

    def to_dict(self) -> dict[str, Any]:
        """JSON form (``net_arch`` as a list); ``from_dict(to_dict())`` round-trips."""
        out = asdict(self)
        out["net_arch"] = list(self.net_arch)
        return out

    def q_network_parameters(self, obs_dim: int | None = None, n_actions: int = 3) -> int:
        """Trainable parameters (weights and biases) of one Q-network [1].

        Defaults: the three actions of ``tcfpp/TetheredRobot-v0`` and its observation
        ``(x, y, θ)``, or with ``fourier_octaves`` its Fourier features, of length
        ``4 + 4 * fourier_octaves`` (``features.fourier_dim``). The stored policy holds the
        network twice (online and target) and Adam's two moments of the online one, about
        16 bytes per parameter.
        """
        if obs_dim is None:
            obs_dim = 4 + 4 * self.fourier_octaves if self.fourier_octaves else 3
        widths = (obs_dim, *self.net_arch, n_actions)
        return sum(a * b + b for a, b in itertools.pairwise(widths))

    def gradient_updates(self) -> int:
        """Gradient steps of a whole run [1]: one update of ``gradient_steps`` every
        ``train_freq`` environment steps after ``learning_starts``."""
        after = max(0, self.total_timesteps - self.learning_starts)
        return -(-after // self.train_freq) * self.gradient_steps

    def sb3_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``stable_baselines3.DQN`` (everything but the budget)."""
        import torch  # local: keep torch off light import paths

        policy_kwargs: dict[str, Any] = {
            "net_arch": list(self.net_arch),
            "activation_fn": torch.nn.ReLU,
            "optimizer_class": torch.optim.Adam,
        }
        if self.fourier_octaves:
            from tcfpp_core.learning.features import FourierFeatures

            policy_kwargs["features_extractor_class"] = FourierFeatures
            policy_kwargs["features_extractor_kwargs"] = {"octaves": int(self.fourier_octaves)}
        return {
            "learning_rate": float(self.learning_rate),
            "gamma": float(self.gamma),
            "buffer_size": int(self.buffer_size),
            "batch_size": int(self.batch_size),
            "target_update_interval": int(self.target_update_interval),
            "learning_starts": int(self.learning_starts),
            "exploration_fraction": float(self.exploration_fraction),
            "exploration_initial_eps": float(self.exploration_initial_eps),
            "exploration_final_eps": float(self.exploration_final_eps),
            "train_freq": int(self.train_freq),
            "gradient_steps": int(self.gradient_steps),
            "max_grad_norm": float(self.max_grad_norm),
            "device": self.device,
            "policy_kwargs": policy_kwargs,
        }


@dataclass(frozen=True)
class FastParams:
    """Settings of the fast preset beyond the DQN's own (not in the paper; our choices).

    Attributes:
        demo_episodes: controller episodes collected; the first is noiseless [episodes].
        demo_noise: probability of a random executed action in the other episodes, whose
            states are labelled with the controller's action (DAgger relabelling) [1].
        pretrain_steps: gradient steps of pre-training on the demonstrations [1].
        pretrain_batch_size: mini-batch of pre-training [transitions].
        margin: the large-margin loss's ``l(a_E, a)`` for ``a ≠ a_E`` (Hester et al.
            2018 use 0.8) [reward units].
        margin_weight: weight λ of the margin loss next to the TD loss [1].
        target_sync: pre-training steps between target-network copies [1].
        pretrain_learning_rate: Adam's learning rate during pre-training [1] (DQN
            training then uses the DQN's own, usually smaller, so as not to undo it).
        dagger_rounds: after pre-training, at most this many rounds of DAgger: the greedy
            learner drives ``dagger_episodes`` episodes, the controller labels them, and
            pre-training goes on for ``pretrain_steps // 2`` steps on all transitions.
            The policy is checked after pre-training and after each round; ``patience``
            passes in a row end the rounds and skip DQN training [rounds].
        dagger_episodes: episodes per DAgger round [episodes].
        check_interval: environment steps between early-stopping checks [steps].
        patience: consecutive passing checks that stop training [checks]; the check right
            after pre-training counts.
        departure_max: the departure shortcut (:mod:`tcfpp_core.learning.departure`)
            tries joining the start straight to the plan's points at arc lengths
            ``departure_step, 2·departure_step, …`` up to this [m]; 0 turns it off.
        departure_step: spacing of those arc lengths [m].
    """

    demo_episodes: int = 8
    demo_noise: float = 0.2
    pretrain_steps: int = 4_000
    pretrain_batch_size: int = 64
    margin: float = 0.8
    margin_weight: float = 3.0
    target_sync: int = 100
    pretrain_learning_rate: float = 1e-3
    dagger_rounds: int = 4
    dagger_episodes: int = 2
    check_interval: int = 500
    patience: int = 2
    departure_max: float = 5.0
    departure_step: float = 0.5

    def __post_init__(self) -> None:
        ints = {
            "demo_episodes": (1, 200),
            "pretrain_steps": (0, 200_000),
            "pretrain_batch_size": (1, 4_096),
            "target_sync": (1, 100_000),
            "dagger_rounds": (0, 20),
            "dagger_episodes": (1, 50),
            "check_interval": (1, 1_000_000),
            "patience": (1, 100),
        }
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidOption("must be a finite number", f"fast.{f.name}")
            if f.name in ints:
                lo, hi = ints[f.name]
                if not isinstance(v, int) or not lo <= v <= hi:
                    raise InvalidOption(f"must be an integer in [{lo}, {hi}]", f"fast.{f.name}")
        if not 0.0 <= self.demo_noise <= 1.0:
            raise InvalidOption("must be in [0, 1]", "fast.demo_noise")
        if not 0 < self.pretrain_learning_rate <= 1:
            raise InvalidOption("must be in (0, 1]", "fast.pretrain_learning_rate")
        for name in ("margin", "margin_weight"):
            if getattr(self, name) < 0:
                raise InvalidOption("must be non-negative", f"fast.{name}")
        if not 0.0 <= self.departure_max <= 20.0:
            raise InvalidOption("must be in [0, 20] [m]", "fast.departure_max")
        if not 0.05 <= self.departure_step <= 20.0:
            raise InvalidOption("must be in [0.05, 20] [m]", "fast.departure_step")

    @property
    def departure_distances(self) -> tuple[float, ...]:
        """The arc lengths the departure shortcut tries [m] (none when it is off)."""
        n = math.floor(self.departure_max / self.departure_step + 1e-9)
        return tuple(round(k * self.departure_step, 9) for k in range(1, n + 1))

    def to_dict(self) -> dict[str, Any]:
        """JSON form."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
