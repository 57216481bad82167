"""Default parameters of the paper's Algorithm 1 (kept apart so that importing them does
not import networkx: ``tcfpp reference-path`` with the default method never needs it)."""

from __future__ import annotations

__all__ = ["DEFAULT_GRID_RESOLUTION", "DEFAULT_K"]

DEFAULT_K = 120
"""Paths per Yen run, paper §4.1."""

DEFAULT_GRID_RESOLUTION = 0.2
"""Grid cell size [m] (the 0.2 m state grid of the paper's environment)."""
