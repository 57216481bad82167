"""The h-signature convention (``docs/homotopy.md`` §1) and its algebra (paper §2.1)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tcfpp_core.homotopy.signature import concat, h_signature, invert, reduce_word
from tcfpp_core.problem import Polygon, WorldMap

# ---------------------------------------------------------------------------------------
# Worked examples of the paper
# ---------------------------------------------------------------------------------------


def test_paper_section_2_1_concatenation() -> None:
    # h(γ1) ◇ h(γ2) = [o2, -o2, -o1] = [-o1]
    assert concat((2,), (-2, -1)) == (-1,)
    assert reduce_word([2, -2, -1]) == (-1,)


def test_paper_figure_2b_signatures() -> None:
    # o1 on the left, o2 on the right; γ1 passes left to right above o2 only, γ2 goes
    # back right to left above both.
    anchors = [(3.0, 5.0), (7.0, 5.0)]
    gamma1 = [(5.0, 2.0), (5.0, 8.0), (9.0, 8.0)]
    gamma2 = [(9.0, 8.0), (9.0, 9.0), (1.0, 9.0)]
    assert h_signature(gamma1, anchors) == (2,)
    assert h_signature(gamma2, anchors) == (-2, -1)
    assert h_signature(gamma1 + gamma2[1:], anchors) == (-1,)


def test_figure_3_walk_through_algebra() -> None:
    # The notes' correction of the last step: [o1] ◇ [-o1] = [].
    assert concat((1,), ()) == (1,)
    assert concat((1,), (2,)) == (1, 2)
    assert concat((1,), (-1,)) == ()


# ---------------------------------------------------------------------------------------
# Every rule of the convention
# ---------------------------------------------------------------------------------------


def test_ids_are_one_based_and_sign_follows_direction() -> None:
    anchors = [(2.0, 1.0), (5.0, 1.0), (8.0, 1.0)]
    assert h_signature([(0.0, 5.0), (10.0, 5.0)], anchors) == (1, 2, 3)
    assert h_signature([(10.0, 5.0), (0.0, 5.0)], anchors) == (-3, -2, -1)


def test_ray_goes_up_only() -> None:
    anchors = [(5.0, 5.0)]
    assert h_signature([(0.0, 4.9), (10.0, 4.9)], anchors) == ()
    assert h_signature([(0.0, 5.1), (10.0, 5.1)], anchors) == (1,)
    # A sloped segment crossing x=5 below the anchor although its ends are above it.
    assert h_signature([(0.0, 9.0), (10.0, 0.0)], anchors) == ()


def test_crossings_in_one_segment_ordered_along_it() -> None:
    # Rays at x=6 (id 1) and x=4 (id 2): moving +x meets ray 2 first.
    anchors = [(6.0, 0.0), (4.0, 0.0)]
    assert h_signature([(0.0, 5.0), (10.0, 5.0)], anchors) == (2, 1)
    assert h_signature([(10.0, 5.0), (0.0, 5.0)], anchors) == (-1, -2)


def test_equal_x_rays_ordered_as_if_ray_k_shifted_right_by_k_nano() -> None:
    # Obstacles 3 and 1 stacked in one column (equal ray x): ray 1 is the left one.
    anchors = [(5.0, 2.0), (9.0, 2.0), (5.0, 6.0)]
    assert h_signature([(0.0, 8.0), (7.0, 8.0)], anchors) == (1, 3)
    assert h_signature([(7.0, 8.0), (0.0, 8.0)], anchors) == (-3, -1)
    # Only ray 1 is crossed between the anchors' heights.
    assert h_signature([(0.0, 4.0), (7.0, 4.0)], anchors) == (1,)


def test_point_on_the_ray_counts_as_right_of_it() -> None:
    anchors = [(5.0, 0.0)]
    # Ending on the ray from the left crosses it; starting on it and going right does not.
    assert h_signature([(0.0, 5.0), (5.0, 5.0)], anchors) == (1,)
    assert h_signature([(5.0, 5.0), (9.0, 5.0)], anchors) == ()
    # Leaving it to the left crosses it moving -x.
    assert h_signature([(5.0, 5.0), (1.0, 5.0)], anchors) == (-1,)
    # Running along it crosses nothing.
    assert h_signature([(5.0, 1.0), (5.0, 9.0)], anchors) == ()
    # Touching it from the left and going back: cross and cross back.
    assert h_signature([(0.0, 5.0), (5.0, 5.0), (0.0, 6.0)], anchors) == ()


def test_free_group_reduction() -> None:
    anchors = [(5.0, 0.0)]
    back_and_forth = [(0.0, 5.0), (9.0, 5.0), (1.0, 6.0), (9.0, 7.0)]
    assert h_signature(back_and_forth, anchors) == (1,)
    assert reduce_word([1, 2, -2, -1, 3]) == (3,)
    assert reduce_word([1, 1, -1]) == (1,)
    assert reduce_word([1, -2]) == (1, -2)
    with pytest.raises(ValueError):
        reduce_word([0])


def test_invert_and_degenerate_paths() -> None:
    assert invert((1, -2, 3)) == (-3, 2, -1)
    assert invert(()) == ()
    assert h_signature([], [(1.0, 1.0)]) == ()
    assert h_signature([(1.0, 1.0)], [(1.0, 0.0)]) == ()
    assert h_signature([(0.0, 5.0), (9.0, 5.0)], []) == ()


def test_polygon_anchor_is_interior_point() -> None:
    # A C shape whose centroid lies in its notch: the anchor falls back to an interior
    # point, so a path through the notch does not cross the obstacle's ray "inside" it.
    c_shape = Polygon(((0, 0), (4, 0), (4, 1), (1, 1), (1, 3), (4, 3), (4, 4), (0, 4)))
    wmap = WorldMap(10.0, 10.0, (c_shape,))
    ax, ay = wmap.anchors[0]
    assert c_shape.shape.contains(shapely.Point(ax, ay))
    triangle = Polygon(((1, 1), (4, 1), (1, 4)))
    assert WorldMap(10, 10, (triangle,)).anchors[0] == pytest.approx((2.0, 2.0))


# ---------------------------------------------------------------------------------------
# An independent, exact implementation of the convention (rational arithmetic)
# ---------------------------------------------------------------------------------------


def _slow_signature(path: list[tuple[int, int]], anchors: list[tuple[int, int]]) -> tuple:
    word: list[int] = []
    for (x0, y0), (x1, y1) in itertools.pairwise(path):
        hits = []
        for k, (ax, ay) in enumerate(anchors, start=1):
            left0, left1 = x0 < ax, x1 < ax
            if left0 == left1:
                continue
            t = Fraction(ax - x0, x1 - x0)
            y = y0 + t * (y1 - y0)
            if y >= ay:
                # Position along the segment, then the k*1e-9 shift, taken exactly.
                shift = Fraction(k, 10**9) / (x1 - x0)
                hits.append((t + shift, k if left0 else -k))
        word.extend(letter for _, letter in sorted(hits))
    return reduce_word(word)


coords = st.tuples(st.integers(0, 8), st.integers(0, 8))
paths = st.lists(coords, min_size=2, max_size=7)
anchor_lists = st.lists(coords, min_size=1, max_size=5)


@settings(max_examples=300, deadline=None)
@given(paths, anchor_lists)
def test_matches_exact_reference_implementation(path, anchors) -> None:
    fpath = [(float(x), float(y)) for x, y in path]
    fanch = [(float(x), float(y)) for x, y in anchors]
    assert h_signature(fpath, fanch) == _slow_signature(path, anchors)


# ---------------------------------------------------------------------------------------
# Property tests
# ---------------------------------------------------------------------------------------

float_pts = st.tuples(
    st.floats(0, 10, allow_nan=False, allow_infinity=False),
    st.floats(0, 10, allow_nan=False, allow_infinity=False),
)


@settings(max_examples=200, deadline=None)
@given(st.lists(float_pts, min_size=2, max_size=8), st.lists(float_pts, min_size=1, max_size=6))
def test_reversal_gives_the_inverse(path, anchors) -> None:
    assert h_signature(path[::-1], anchors) == invert(h_signature(path, anchors))


@settings(max_examples=200, deadline=None)
@given(
    st.lists(float_pts, min_size=2, max_size=6),
    st.lists(float_pts, min_size=1, max_size=6),
    st.lists(float_pts, min_size=1, max_size=5),
)
def test_signature_of_a_concatenation_is_the_concatenation(a, b_tail, anchors) -> None:
    b = [a[-1], *b_tail]
    assert h_signature(a + b[1:], anchors) == concat(
        h_signature(a, anchors), h_signature(b, anchors)
    )


words = st.lists(st.integers(-4, 4).filter(lambda v: v != 0), max_size=8).map(reduce_word)


@settings(max_examples=300, deadline=None)
@given(words, words, words)
def test_concatenation_is_associative_with_identity_and_inverses(a, b, c) -> None:
    assert concat(concat(a, b), c) == concat(a, concat(b, c))
    assert concat(a, ()) == a == concat((), a)
    assert concat(a, invert(a)) == ()
    assert invert(concat(a, b)) == concat(invert(b), invert(a))


def _orient(p, q, r) -> int:
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])


def _in_closed_triangle(p, a, b, c) -> bool:
    d1, d2, d3 = _orient(a, b, p), _orient(b, c, p), _orient(c, a, p)
    neg = d1 < 0 or d2 < 0 or d3 < 0
    pos = d1 > 0 or d2 > 0 or d3 > 0
    return not (neg and pos)


@settings(max_examples=300, deadline=None)
@given(paths, anchor_lists, st.integers(0, 5), coords)
def test_detour_enclosing_no_obstacle_changes_nothing(path, anchors, i, q) -> None:
    i = i % (len(path) - 1)
    a, b = path[i], path[i + 1]
    # The detour a -> q -> b and the segment a -> b bound the triangle (a, q, b).
    assume(not any(_in_closed_triangle(p, a, q, b) for p in anchors))
    detour = [*path[: i + 1], q, *path[i + 1 :]]
    fp = [(float(x), float(y)) for x, y in path]
    fd = [(float(x), float(y)) for x, y in detour]
    fa = [(float(x), float(y)) for x, y in anchors]
    assert h_signature(fd, fa) == h_signature(fp, fa)


def test_detour_around_an_anchor_changes_the_class() -> None:
    anchors = [(5.0, 5.0)]
    straight = [(0.0, 0.0), (10.0, 0.0)]
    around = [(0.0, 0.0), (5.0, 9.0), (10.0, 0.0)]
    assert h_signature(straight, anchors) == ()
    assert h_signature(around, anchors) == (1,)
