"""The harder Scenario 2 group (collection ``hard``): long legs whose guide, tracked with
the paper's unit links, drags the deployed cable against obstacles on the way."""

from __future__ import annotations

import pytest

from tcfpp_core.geometry.polyline import path_length
from tcfpp_core.maps import load_problem
from tcfpp_core.sim.evaluate import evaluate_path
from tcfpp_core.sim.params import DEFAULT_SIM
from tools.experiment.cases import COLLECTION_LINK, COLLECTIONS, RunSpec, build_specs
from tools.experiment.run import pipeline_params, spec_problem
from tools.mapgen.heldout import _QUIET_STEPS, HARD_LEG_RANGE, HARD_LINK, hard_leg_ok
from tools.mapgen.scenario2 import _guide, _reference

HARD = COLLECTIONS["hard"]["s2-hard"]


def test_the_hard_collection_is_five_new_scenario2_legs() -> None:
    assert tuple(f"complex-{i}-s2" for i in range(11, 16)) == HARD
    others = {n for c in ("frozen", "heldout") for g in COLLECTIONS[c].values() for n in g}
    assert not set(HARD) & others
    for name in HARD:
        assert load_problem(name).scenario == 2


@pytest.mark.parametrize("name", HARD)
def test_a_hard_leg_meets_the_rule_with_unit_links(name: str) -> None:
    leg = load_problem(name)
    route, guide = _reference(leg), _guide(leg)
    assert route is not None and guide is not None
    lo, hi = HARD_LEG_RANGE
    assert lo <= path_length(route) <= hi
    assert leg.cable.link_length == HARD_LINK  # the file carries the group's links
    ev = evaluate_path(leg, guide, DEFAULT_SIM, True)  # so the default tracking uses them
    assert ev.trace is not None and ev.trace["link_length"] == HARD_LINK
    assert ev.metrics.reached_goal and ev.metrics.n_co_steps > 0
    assert ev.trace is not None
    assert not any(s["cable_obstacle"] for s in ev.trace["steps"][: _QUIET_STEPS + 1])
    assert hard_leg_ok(leg, route, ev)


def test_every_run_on_the_hard_collection_uses_unit_links() -> None:
    assert COLLECTION_LINK == {"hard": 1.0}  # the paper's unit links (Eq. 6–7)
    assert HARD_LINK == 1.0
    (spec,) = build_specs(["hard/s2-hard"], [0], maps=[HARD[0]], learners=["tcfpp-fast"])
    params = pipeline_params(spec)
    assert params.train_sim.link_length == params.track_sim.link_length == HARD_LINK
    # a link-X variant still sets its own links; the other collections keep the default
    assert RunSpec("hard/s2-hard", HARD[0], 0, variant="link-0.5").link_length == 0.5
    for group, name in (("s2-dots", "dots-1-s2"), ("heldout/s2-dots", "dots-6-s2")):
        spec = RunSpec(group, name, 0, learner="tcfpp-fast")
        assert spec.link_length is None
        assert pipeline_params(spec).track_sim.link_length == DEFAULT_SIM.link_length


def test_a_run_simulates_its_own_links_whatever_the_file_says() -> None:
    # the problem's links win over the simulation parameters', so a run's problem carries
    # the run's links: a hard leg's own 1 m, a link-X variant's X on any collection
    assert spec_problem(RunSpec("hard/s2-hard", HARD[0], 0)).cable.link_length == HARD_LINK
    varied = RunSpec("hard/s2-hard", HARD[0], 0, variant="link-0.5")
    assert spec_problem(varied).cable.link_length == 0.5
    assert spec_problem(RunSpec("s2-dots", "dots-1-s2", 0)).cable.link_length is None
    assert (
        spec_problem(RunSpec("s2-dots", "dots-1-s2", 0, variant="link-1.0")).cable.link_length
        == 1.0
    )
