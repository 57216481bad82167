"""The shared geometry: polyline length, clearance field, point–segment kernel (hand values)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tcfpp_core.exceptions import NoPath
from tcfpp_core.geometry.clearance import clearance_field, path_clearance
from tcfpp_core.geometry.distance import closest_on_segment, prefix_length
from tcfpp_core.geometry.polyline import path_length, resample_polyline
from tcfpp_core.homotopy.hsearch import Adjacency, h_augmented_shortest_path
from tcfpp_core.homotopy.signature import concat, concat_words, reduce_word
from tcfpp_core.problem import Rectangle, WorldMap

BOX = WorldMap(10.0, 10.0, (Rectangle((4.0, 4.0), (6.0, 6.0)),))
"""A 10 m room with one 2 m box in the middle."""


def test_path_length_is_the_sum_of_segment_lengths() -> None:
    assert path_length([(0.0, 0.0), (3.0, 4.0), (3.0, 10.0)]) == 11.0
    assert path_length([(1.0, 1.0)]) == 0.0
    assert path_length([]) == 0.0


def test_resampling_keeps_the_vertices_and_the_spacing() -> None:
    pts = resample_polyline([(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (1.0, 0.25)], 0.3)
    # 1 m cut into 4 parts of 0.25 m, the repeated vertex dropped, 0.25 m left whole
    want = [[0.0, 0.0], [0.25, 0.0], [0.5, 0.0], [0.75, 0.0], [1.0, 0.0], [1.0, 0.25]]
    assert pts.tolist() == want


def test_prefix_length_measures_the_first_n_nodes() -> None:
    nodes = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 10.0], [100.0, 10.0]])
    assert prefix_length(nodes, 3) == pytest.approx(11.0, abs=1e-12)
    assert prefix_length(nodes, 1) == 0.0


def test_closest_point_on_a_segment() -> None:
    assert closest_on_segment(1.0, 1.0, 0.0, 0.0, 2.0, 0.0) == (0.5, 1.0)
    assert closest_on_segment(5.0, 0.0, 0.0, 0.0, 2.0, 0.0) == (1.0, 9.0)  # past the end
    assert closest_on_segment(0.0, 3.0, 1.0, 1.0, 1.0, 1.0) == (0.0, 5.0)  # degenerate


def test_clearance_of_points_counts_walls_and_obstacles() -> None:
    field = clearance_field(BOX)
    got = field.points([(1.0, 5.0), (5.0, 8.0), (2.0, 2.0), (5.0, 5.0), (-0.5, 5.0)])
    # wall 1; box and wall both 2; wall 2 (box corner 2.83); inside the box; outside the map
    assert got.tolist() == pytest.approx([1.0, 2.0, 2.0, 0.0, 0.0], abs=1e-12)


def test_clearance_of_segments_and_paths() -> None:
    field = clearance_field(BOX)
    assert field.segment((1.0, 3.0), (9.0, 3.0)) == pytest.approx(1.0, abs=1e-12)  # under the box
    assert field.segment((2.0, 2.0), (2.0, 2.0)) == pytest.approx(2.0, abs=1e-12)
    path = [(2.0, 2.0), (2.0, 8.0), (8.5, 8.0)]
    assert path_clearance(BOX, path) == pytest.approx(1.5, abs=1e-12)  # 8.5 m: 1.5 m to x = 10
    assert field.path(path[:1]) == pytest.approx(2.0, abs=1e-12)
    assert math.isinf(field.path([]))


def test_the_field_is_cached_per_map() -> None:
    again = WorldMap(10.0, 10.0, (Rectangle((4.0, 4.0), (6.0, 6.0)),))
    assert clearance_field(again) is clearance_field(BOX)


_words = st.lists(st.integers(-3, 3).filter(bool), max_size=6).map(reduce_word)


@given(_words, _words)
def test_concat_words_is_concat(a: tuple[int, ...], b: tuple[int, ...]) -> None:
    assert concat_words(a, b) == concat(a, b) == reduce_word(a + b)


def _two_routes() -> tuple[list[tuple[float, float]], Adjacency]:
    """Start 0 and goal 3 joined over a short bottom vertex 2 and a long top vertex 1; the
    top route crosses ray 1 (moving +x), the bottom one crosses nothing."""
    coords = [(0.0, 0.0), (1.0, 2.0), (1.0, -1.0), (2.0, 0.0)]
    top, bottom = math.sqrt(5.0), math.sqrt(2.0)
    adj: Adjacency = [[] for _ in coords]
    for u, v, w, word in (
        (0, 1, top, ()),
        (1, 3, top, (1,)),
        (0, 2, bottom, ()),
        (2, 3, bottom, ()),
    ):
        adj[u].append((v, w, word))
        adj[v].append((u, w, tuple(-x for x in reversed(word))))
    return coords, adj


def test_h_augmented_search_returns_the_walk_of_the_class() -> None:
    coords, adj = _two_routes()
    assert h_augmented_shortest_path(coords, adj, 0, 3, ()) == [0, 2, 3]
    assert h_augmented_shortest_path(coords, adj, 0, 3, (1,)) == [0, 1, 3]
    # winding once more round the obstacle: top, back along the bottom, top again
    assert h_augmented_shortest_path(coords, adj, 0, 3, (1, 1)) == [0, 1, 3, 2, 0, 1, 3]
    with pytest.raises(NoPath):  # no edge crosses ray 2
        h_augmented_shortest_path(coords, adj, 0, 3, (2,))
