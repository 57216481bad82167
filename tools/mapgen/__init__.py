"""Generators of the bundled problem files under ``tcfpp_core/maps/data/``.

``python -m tools.mapgen.scenario1`` writes the Scenario 1 maps and
``python -m tools.mapgen.scenario2`` the Scenario 2 problems (run from the repository root;
``--check`` compares instead of writing). See ``docs/maps.md``.
"""
