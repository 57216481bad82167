"""Homotopic baselines of the paper's §6.3: shortest paths of a given h-signature."""

from __future__ import annotations

from tcfpp_core.baselines.dijkstra import DijkstraParams, homotopic_dijkstra
from tcfpp_core.baselines.voronoi import VoronoiParams, homotopic_voronoi

__all__ = ["DijkstraParams", "VoronoiParams", "homotopic_dijkstra", "homotopic_voronoi"]
