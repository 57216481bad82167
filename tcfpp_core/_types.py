"""Type aliases shared across the core (one place, as in stable-baselines3 ``type_aliases``)."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

Point: TypeAlias = tuple[float, float]
"""A point ``(x, y)`` in world coordinates [m]."""

Polyline: TypeAlias = tuple[Point, ...]
"""A path or cable as a sequence of points [m], first to last."""

HSignature: TypeAlias = tuple[int, ...]
"""A reduced h-signature: signed 1-based obstacle ids (``k`` crossing ray k moving +x)."""

FloatArray: TypeAlias = npt.NDArray[np.float64]
"""A float64 numpy array."""
