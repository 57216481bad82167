"""The harder Scenario 2 group's defining constants, apart from its generator.

:mod:`tools.mapgen.heldout` draws the group by these rules and :mod:`tools.experiment.cases`
runs it with these links. They live in a module of their own, with no imports, so that the
experiment's report and statistics, which only need the link length, do not load the
generator, shapely and the simulator to read one number.
"""

from __future__ import annotations

__all__ = ["HARD_LEG_RANGE", "HARD_LINK"]

HARD_LEG_RANGE = (11.0, 19.0)
"""Length of the harder group's reference path [m] (the paper's Scenario 2 legs)."""

HARD_LINK = 1.0
"""Cable link length ℓ [m] of the harder group, in its rule and in every run on it: the
unit links of the paper's Eq. 6–7 (the other groups use the simulator's 0.2 m)."""
