"""The h-signature of a path and its free-group algebra (paper §2.1, Kim et al. 2014).

Convention (part of the API, see ``docs/homotopy.md``):

* obstacle ``k`` is the ``k``-th entry of the map's obstacle list, 1-based; its anchor is
  :attr:`tcfpp_core.problem.WorldMap.anchors` ``[k - 1]`` and its ray goes from the anchor
  straight up (+y) to the top edge of the map, or, in a map with a free-space boundary, to
  where it first meets that boundary (:class:`tcfpp_core.problem.Anchor`);
* a segment crossing ray ``k`` while moving +x appends ``k``, moving -x appends ``-k``;
* a point whose x equals a ray's x counts as right of it, so a segment crosses ray ``k``
  exactly when its endpoints lie on different sides (``x < x_k`` versus ``x >= x_k``) and
  the crossing point is at or above the anchor; a vertical segment never crosses a ray;
* crossings inside one segment are ordered by their position along the segment, which is
  the order of the rays' x; rays with equal x are ordered as if ray ``k`` were shifted
  right by ``k * 1e-9`` (applied symbolically: the tie is broken by ``k``, no coordinate
  is moved);
* the word is reduced by cancelling adjacent inverse letters (free-group reduction).

Because crossings are decided per segment from its endpoints' sides alone, the
signature is exactly additive, ``h(a + b) = concat(h(a), h(b))``, and reversal gives
exactly the inverse, in floating point too: the crossing height is computed with the
segment's endpoints in a canonical order.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from tcfpp_core._types import FloatArray, HSignature, Point
from tcfpp_core.exceptions import InvalidOption

__all__ = [
    "check_signature",
    "concat",
    "concat_words",
    "h_signature",
    "invert",
    "reduce_word",
    "segment_word",
    "segment_words",
]


def reduce_word(word: Iterable[int]) -> HSignature:
    """Free-group reduction: cancel adjacent inverse letters ``k, -k`` until none is left.

    >>> reduce_word([2, -2, -1])
    (-1,)
    """
    out: list[int] = []
    for letter in word:
        if letter == 0:
            raise ValueError("0 is not an obstacle id (ids are 1-based)")
        if out and out[-1] == -letter:
            out.pop()
        else:
            out.append(letter)
    return tuple(out)


def concat(a: Sequence[int], b: Sequence[int]) -> HSignature:
    """The paper's ``a ◇ b``: the reduced signature of a path ``a`` followed by a path ``b``.

    Both words are taken as reduced (any signature returned by this module is); only the
    junction can cancel.

    >>> concat((2,), (-2, -1))
    (-1,)
    """
    return concat_words(tuple(a), tuple(b))


def concat_words(a: HSignature, b: HSignature) -> HSignature:
    """:func:`concat` of two reduced words that are tuples already.

    No conversion and no copy when one side is empty: the H-augmented searches call it
    once per edge they relax.
    """
    if not b:
        return a
    la, lb = len(a), len(b)
    i = 0
    while i < la and i < lb and a[la - 1 - i] == -b[i]:
        i += 1
    if i == 0:
        return a + b
    return a[: la - i] + b[i:]


def check_signature(h_signature: object, n_obstacles: int) -> HSignature:
    """A signature given as input, checked against a map of ``n_obstacles`` obstacles.

    Raises:
        InvalidOption: not a list of non-zero integers (``h_signature``,
            ``h_signature[i]``), or a letter naming a missing obstacle (``h_signature[i]``).
    """
    if isinstance(h_signature, str | bytes) or not hasattr(h_signature, "__iter__"):
        raise InvalidOption("must be a list of signed obstacle ids", "h_signature")
    out = []
    for i, v in enumerate(h_signature):  # type: ignore[attr-defined]
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v == 0:
            raise InvalidOption("must be a non-zero integer", f"h_signature[{i}]")
        out.append(int(v))
    for i, v in enumerate(out):
        if abs(v) > n_obstacles:
            raise InvalidOption(
                f"obstacle {abs(v)} does not exist (the map has {n_obstacles})",
                f"h_signature[{i}]",
            )
    return tuple(out)


def invert(a: Sequence[int]) -> HSignature:
    """The signature of the reversed path: letters reversed and negated."""
    return tuple(-x for x in reversed(a))


def _anchor_arrays(anchors: Sequence[Point]) -> tuple[FloatArray, FloatArray, FloatArray | None]:
    """Anchor x, anchor y, and the rays' tops (``None`` when every ray runs to the top of
    the map: anchors that carry a ``top``, :class:`tcfpp_core.problem.Anchor`, end there)."""
    arr = np.asarray(anchors, dtype=np.float64).reshape(-1, 2)
    tops = [getattr(a, "top", math.inf) for a in anchors]
    top = None if all(t == math.inf for t in tops) else np.asarray(tops, dtype=np.float64)
    return arr[:, 0], arr[:, 1], top


def segment_words(p0: FloatArray, p1: FloatArray, anchors: Sequence[Point]) -> list[HSignature]:
    """The (unreduced, at most one letter per ray) word of each segment ``p0[i] -> p1[i]``.

    Vectorised over all segments and all rays at once.

    Args:
        p0: segment starts, shape ``(n, 2)`` [m].
        p1: segment ends, shape ``(n, 2)`` [m].
        anchors: ray anchors, obstacle order [m].

    Returns:
        one word per segment; a segment crosses each ray at most once, so the word is
        already reduced.
    """
    p0 = np.asarray(p0, dtype=np.float64).reshape(-1, 2)
    p1 = np.asarray(p1, dtype=np.float64).reshape(-1, 2)
    n = p0.shape[0]
    words: list[HSignature] = [() for _ in range(n)]
    if n == 0 or len(anchors) == 0:
        return words
    ax, ay, top = _anchor_arrays(anchors)
    right0 = p0[:, 0:1] >= ax[None, :]  # (n, K): "x equal counts as right"
    right1 = p1[:, 0:1] >= ax[None, :]
    seg_idx, ray_idx = np.nonzero(right0 != right1)
    if seg_idx.size == 0:
        return words
    # Crossing height, with endpoints ordered by x so that reversing the segment gives the
    # bit-identical value (the straddle guarantees distinct x).
    a = p0[seg_idx]
    b = p1[seg_idx]
    swap = a[:, 0] > b[:, 0]
    lo = np.where(swap[:, None], b, a)
    hi = np.where(swap[:, None], a, b)
    t = (ax[ray_idx] - lo[:, 0]) / (hi[:, 0] - lo[:, 0])
    y = lo[:, 1] + t * (hi[:, 1] - lo[:, 1])
    above = y >= ay[ray_idx]
    if top is not None:  # a ray truncated at the free-space boundary
        above &= y <= top[ray_idx]
    seg_idx, ray_idx = seg_idx[above], ray_idx[above]
    if seg_idx.size == 0:
        return words
    moving_right = ~right0[seg_idx, ray_idx]
    sign = np.where(moving_right, 1, -1)
    # Along a segment moving +x the crossings come in increasing ray x, ties by increasing
    # k (ray k shifted right by k*1e-9); moving -x, the reverse. Sort by (segment, key).
    kx = ax[ray_idx] * sign
    kk = (ray_idx + 1) * sign
    order = np.lexsort((kk, kx, seg_idx))
    letters = (sign * (ray_idx + 1))[order]
    segs = seg_idx[order]
    bounds = np.flatnonzero(np.diff(segs)) + 1
    starts = np.concatenate(([0], bounds))
    ends = np.concatenate((bounds, [segs.size]))
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        words[int(segs[s])] = tuple(int(v) for v in letters[s:e])
    return words


def segment_word(p: Point, q: Point, anchors: Sequence[Point]) -> HSignature:
    """The word of the single segment ``p -> q`` (:func:`segment_words` of one segment)."""
    return segment_words(np.asarray([p]), np.asarray([q]), anchors)[0]


def h_signature(path: Sequence[Point], anchors: Sequence[Point]) -> HSignature:
    """The reduced h-signature of a polyline ``path`` with respect to the rays of ``anchors``.

    Args:
        path: the path, first point to last [m]; fewer than two points give ``()``.
        anchors: ray anchors in obstacle order (``WorldMap.anchors``) [m].

    Returns:
        the reduced word of signed 1-based obstacle ids.
    """
    pts = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if pts.shape[0] < 2:
        return ()
    words = segment_words(pts[:-1], pts[1:], anchors)
    return reduce_word(letter for w in words for letter in w)
