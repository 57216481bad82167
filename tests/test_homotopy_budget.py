"""The search budget: memory and deadline inside the enumeration, byte-bounded caches,
and a disc far below the geometric tolerance planning like a point."""

from __future__ import annotations

import time

import pytest

from tcfpp_core.exceptions import TooComplex
from tcfpp_core.homotopy import visibility
from tcfpp_core.homotopy.hsearch import STATE_BYTES, ClassEnumerator
from tcfpp_core.homotopy.reference import HomotopyParams, compute_reference_path
from tcfpp_core.maps import load_problem
from tcfpp_core.problem import Rectangle, WorldMap

# Three squares in a row: many classes, so an unbounded enumeration goes on and on.
ROW = WorldMap(
    12.0,
    6.0,
    tuple(Rectangle((2.0 + 3 * i, 2.5), (3.0 + 3 * i, 3.5)) for i in range(3)),
)


def test_memory_budget_stops_the_enumeration_with_the_limit_named() -> None:
    graph = visibility.visibility_graph(ROW, 0.2)
    it = ClassEnumerator(graph, (0.5, 3.0), (11.5, 3.0), max_bytes=50 * STATE_BYTES)
    with pytest.raises(TooComplex) as err:
        for _ in range(10_000):
            next(it)
    assert err.value.limit == "max_search_bytes"
    # the states are freed at once, and the estimate passed the budget only just
    assert not it._heap
    assert 50 * STATE_BYTES < it.state_bytes < 50 * STATE_BYTES + 40 * (STATE_BYTES + 8 * 64)


def test_an_unbounded_enumeration_of_the_same_map_yields_classes_past_that_budget() -> None:
    graph = visibility.visibility_graph(ROW, 0.2)
    it = ClassEnumerator(graph, (0.5, 3.0), (11.5, 3.0))
    found = [next(it) for _ in range(20)]
    assert len({c.h_signature for c in found}) == 20
    assert it.state_bytes > 50 * STATE_BYTES  # so the budget above was really hit


def test_a_passed_deadline_stops_the_enumeration() -> None:
    graph = visibility.visibility_graph(ROW, 0.2)
    it = ClassEnumerator(graph, (0.5, 3.0), (11.5, 3.0), deadline=time.monotonic() - 1.0)
    with pytest.raises(TooComplex) as err:
        next(it)
    assert err.value.limit == "deadline_s"


def test_reference_path_passes_its_budgets_to_the_search() -> None:
    problem = load_problem("dots-1")
    ok = compute_reference_path(problem, HomotopyParams(deadline_s=60.0, max_search_bytes=1 << 30))
    assert ok.feasible
    with pytest.raises(TooComplex) as err:
        compute_reference_path(problem, HomotopyParams(max_search_bytes=1))
    assert err.value.limit == "max_search_bytes"


def test_the_deadline_stops_the_visibility_graph_build_and_nothing_is_cached() -> None:
    # 200 squares at the planning limits: the graph alone takes seconds to build, so a
    # deadline shorter than that must stop the build itself, not only the search after it
    from tcfpp_core.problem import problem_from_dict
    from tools.attacks import many_squares

    problem = problem_from_dict(many_squares(200))
    visibility.clear_graph_cache()
    with pytest.raises(TooComplex) as err:
        compute_reference_path(problem, HomotopyParams(deadline_s=0.2))
    assert err.value.limit == "deadline_s"
    assert "building the visibility graph" in err.value.message
    assert visibility.graph_cache_nbytes() == 0
    # a graph already built is returned whatever the deadline
    graph = visibility.visibility_graph(ROW, 0.2)
    assert visibility.visibility_graph(ROW, 0.2, deadline=time.monotonic() - 1.0) is graph


def test_too_complex_survives_pickling_with_its_limit() -> None:
    import pickle

    err = pickle.loads(pickle.dumps(TooComplex("slow", "map", limit="deadline_s")))
    assert (type(err), err.message, err.field, err.limit) == (
        TooComplex,
        "slow",
        "map",
        "deadline_s",
    )


def test_graph_cache_is_bounded_in_bytes(monkeypatch: pytest.MonkeyPatch) -> None:
    import cachetools

    small = cachetools.LRUCache(maxsize=400_000, getsizeof=visibility.graph_nbytes)
    monkeypatch.setattr(visibility, "_graph_cache", small)
    sizes = []
    for i in range(12):
        wmap = WorldMap(
            20.0,
            20.0,
            tuple(Rectangle((1.0 + 1.5 * k, 1.0 + i), (1.8 + 1.5 * k, 1.5 + i)) for k in range(10)),
        )
        g = visibility.visibility_graph(wmap, 0.1)
        sizes.append(visibility.graph_nbytes(g))
        assert visibility.graph_cache_nbytes() <= 400_000
    assert sum(sizes) > 3 * 400_000  # the maps would not have fit: some were dropped
    assert len(small) < 12


def test_a_graph_larger_than_the_whole_cache_is_built_but_not_kept(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import cachetools

    tiny = cachetools.LRUCache(maxsize=100, getsizeof=visibility.graph_nbytes)
    monkeypatch.setattr(visibility, "_graph_cache", tiny)
    g = visibility.visibility_graph(ROW, 0.3)
    assert g.n_vertices > 0
    assert len(tiny) == 0


@pytest.mark.parametrize("name", ["dots-1", "two-bars-1"])
def test_a_radius_of_1e12_plans_like_1e9_and_like_a_point(name: str) -> None:
    import dataclasses

    base = load_problem(name)
    answers = []
    for r in (1e-12, 1e-9, 1e-7):
        problem = dataclasses.replace(base, robot=dataclasses.replace(base.robot, radius=r))
        answers.append(compute_reference_path(problem).to_dict())
    assert answers[0]["feasible"] is True
    assert answers[0]["proof"] is None
    for a in answers[1:]:  # the same answer, up to the radii's own nanometres
        for key in ("feasible", "proof", "h_signature", "complete"):
            assert a[key] == answers[0][key], key
        assert a["length"] == pytest.approx(answers[0]["length"], abs=1e-6)
        # (the polylines may differ by a near-duplicate vertex, not by their course)
        assert a["reference_path"][0] == answers[0]["reference_path"][0]
        assert a["reference_path"][-1] == answers[0]["reference_path"][-1]
