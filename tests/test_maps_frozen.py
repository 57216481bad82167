"""The benchmark sets are frozen: their problems' content may not change.

The twenty problems of Table 2 were changed several times after results had been seen;
from now on they are fixed, and so is the held-out set (``tools/mapgen/heldout.py``),
which nothing is tuned on, and so are the fresh set, a second held-out set drawn after
the fast preset's 40,000-step settings were fixed, and the second fresh set, drawn after
its departure shortcut was fixed. Each problem file's content hash (SHA-256
of its JSON with sorted keys and no spaces, first 16 hex digits: :func:`content_hash`) is
listed here; a generator change that moves a problem fails this test, and such a change
needs new names.
"""

from __future__ import annotations

import hashlib
import json

import pytest

from tcfpp_core.maps import load_map_dict, load_problem
from tools.experiment.cases import COLLECTIONS

FROZEN = {
    "dots-1": "56f04ea77dfb15c0",
    "dots-2": "ae45c07ca3703d92",
    "dots-3": "d6d0ea8620b4c550",
    "dots-4": "f47f155f10dfabeb",
    "dots-5": "24aa6261143fb255",
    "two-bars-1": "7a043e1e0e34d66c",
    "two-bars-2": "89247e3a74c4dd8a",
    "two-bars-3": "7d28b57ed236f03d",
    "two-bars-4": "54484e875fc77ddc",
    "two-bars-5": "28ece75d0aef7e04",
    "dots-1-s2": "f6d59cbdc5503e21",
    "dots-2-s2": "88102503aab63f87",
    "dots-3-s2": "9c517ba34a6dfbbd",
    "dots-4-s2": "8de34c714af50d06",
    "dots-5-s2": "34bcc421721fc1db",
    "complex-1-s2": "9ad3387f60eb2a43",
    "complex-2-s2": "f078bc29030fa8b9",
    "complex-3-s2": "26665610fc5a99d2",
    "complex-4-s2": "c809f8bdceb5d1f7",
    "complex-5-s2": "9425093270ee0040",
}

HELDOUT = {
    "complex-10-s2": "df711933affed958",
    "complex-10": "4280898718aff75f",
    "complex-6-s2": "e186a7af6b29917f",
    "complex-6": "33371bff7635c1c8",
    "complex-7-s2": "808d5ad95dddf156",
    "complex-7": "232b60aeb435480f",
    "complex-8-s2": "7df7c49124d1e397",
    "complex-8": "77958d965ddaec8d",
    "complex-9-s2": "1a35f8851cf2ed0f",
    "complex-9": "0119b132b3c6df04",
    "dots-10-s2": "bf02aeb54ddb0216",
    "dots-10": "b2b82a6866062f80",
    "dots-6-s2": "a7de243c53062043",
    "dots-6": "2a92cfb9d424c188",
    "dots-7-s2": "39e68f8b4bfa2152",
    "dots-7": "f61d1be5d058c6a0",
    "dots-8-s2": "94df0137ee8d4293",
    "dots-8": "4eee35babd197a8b",
    "dots-9-s2": "13e30e74e9b17ff0",
    "dots-9": "1ed315705723cbc5",
    "two-bars-10": "abea4676900bcfa5",
    "two-bars-6": "0d4e0837e2c174ae",
    "two-bars-7": "ce5882feb87f553a",
    "two-bars-8": "b7d6b2a51da3235c",
    "two-bars-9": "898220678ef42ae2",
}

FRESH = {
    "complex-16": "a184e063d6a2fc2c",
    "complex-16-s2": "042ab12e6f48dcfa",
    "complex-17": "e5a9e2072047e9f8",
    "complex-17-s2": "de7583c23b6ae184",
    "complex-18": "ac3dfe9f76eb0118",
    "complex-18-s2": "69be235a96fa7041",
    "complex-19": "0fe9e0c79bd9067d",
    "complex-19-s2": "951a4d02636be101",
    "complex-20": "5477b92e2264bcdc",
    "complex-20-s2": "2cb90bff33089375",
    "dots-16": "3e5663ce787fb58d",
    "dots-16-s2": "0f53f9bec135bc83",
    "dots-17": "c75973631c291504",
    "dots-17-s2": "f259edb92ed24032",
    "dots-18": "92f058a6b3f2d53f",
    "dots-18-s2": "8141781360eb478d",
    "dots-19": "a7dc92fda3d80328",
    "dots-19-s2": "3891ec6f93bbde8c",
    "dots-20": "e49895b478999d4a",
    "dots-20-s2": "e9e0db47b69414e4",
    "two-bars-16": "1fa3885f8261fd95",
    "two-bars-17": "dba9f21e161c5ed8",
    "two-bars-18": "9bffdb0ecd635bf6",
    "two-bars-19": "20a80c38f0a1e617",
    "two-bars-20": "9936c4f1bea94f50",
}
"""The fresh set (``python -m tools.mapgen.heldout --parts fresh``), hashed when written."""

FRESH2 = {
    "complex-21": "7443a63740e4b2b1",
    "complex-21-s2": "cc65d73dde8a8b07",
    "complex-22": "882c008e152b64af",
    "complex-22-s2": "b93e6a9a792d3823",
    "complex-23": "74bc07c33067a82f",
    "complex-23-s2": "3ca5d85f615af381",
    "complex-24": "4665797e1564f956",
    "complex-24-s2": "03ae99c3d380226a",
    "complex-25": "8849db380700eae7",
    "complex-25-s2": "2da8f344c1b7961a",
    "dots-21": "9e4788db37b32b29",
    "dots-21-s2": "88d353792f79f199",
    "dots-22": "57afdb44bee6e4a4",
    "dots-22-s2": "6cc81841bcabe94a",
    "dots-23": "740aefabf31a7d91",
    "dots-23-s2": "1d41ee8b45401de0",
    "dots-24": "527db7d281b243e2",
    "dots-24-s2": "be9b6c5b27a5afc4",
    "dots-25": "ae8f96dd7f154e2f",
    "dots-25-s2": "600eee8a6dff6773",
    "two-bars-21": "97dddfe3652c9d60",
    "two-bars-22": "87fefd49f9c0a121",
    "two-bars-23": "5de0ff56536f9d38",
    "two-bars-24": "fdbe1b7f6a3ea6db",
    "two-bars-25": "d458e9295b0caaa8",
}
"""The second fresh set (``python -m tools.mapgen.heldout --parts fresh2``), hashed when
written."""

HARD = {
    "complex-11": "4e4cbcdb73cdbf7d",
    "complex-11-s2": "591d57e3eb8ecd98",
    "complex-12": "bba01cd50d0f4fc8",
    "complex-12-s2": "e629106fa5f5fc61",
    "complex-13": "c226eea29aa85778",
    "complex-13-s2": "2096e3d67313fe5c",
    "complex-14": "ebb89197fc65130a",
    "complex-14-s2": "19bf2bb5a3a4c646",
    "complex-15": "4260601b8628fc01",
    "complex-15-s2": "edb76dcf045c8216",
}
"""The harder Scenario 2 group's legs and the Scenario 1 maps they start from, frozen
when they were generated, before any run on them. The legs' files later gained the link
length every run on them had always used (``cable.link_length``: 1 m); their hash is of
the problem without it, so it shows that nothing else moved."""


def content_hash(name: str, *, without_link: bool = False) -> str:
    """The first 16 hex digits of the SHA-256 of the bundled file's JSON, keys sorted
    (with ``without_link``, of the file with ``cable.link_length`` left out)."""
    data = load_map_dict(name)
    if without_link:
        data["cable"].pop("link_length", None)
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@pytest.mark.parametrize("name", sorted(FROZEN))
def test_a_frozen_problem_keeps_its_content(name: str) -> None:
    assert content_hash(name) == FROZEN[name]


def test_the_frozen_collection_is_exactly_the_twenty_problems() -> None:
    names = [n for group in COLLECTIONS["frozen"].values() for n in group]
    assert len(names) == 20 and set(names) == set(FROZEN)


@pytest.mark.parametrize("name", sorted(HELDOUT))
def test_a_heldout_problem_keeps_its_content(name: str) -> None:
    assert content_hash(name) == HELDOUT[name]


@pytest.mark.parametrize("name", sorted(HARD))
def test_a_hard_problem_keeps_its_content(name: str) -> None:
    assert content_hash(name, without_link=True) == HARD[name]
    # the legs carry the paper's unit links; the maps they start from run with the default
    link = load_map_dict(name)["cable"].get("link_length")
    assert link == (1.0 if name.endswith("-s2") else None)


@pytest.mark.parametrize("name", sorted(FRESH))
def test_a_fresh_problem_keeps_its_content(name: str) -> None:
    assert content_hash(name) == FRESH[name]


@pytest.mark.parametrize("name", sorted(FRESH2))
def test_a_second_fresh_problem_keeps_its_content(name: str) -> None:
    assert content_hash(name) == FRESH2[name]


@pytest.mark.parametrize("collection", ["fresh", "fresh2"])
def test_a_fresh_collection_is_twenty_problems_new_to_every_other_set(collection: str) -> None:
    hashed = {"fresh": FRESH, "fresh2": FRESH2}
    groups = COLLECTIONS[collection]
    assert list(groups) == list(COLLECTIONS["frozen"])  # the same four groups
    names = [n for group in groups.values() for n in group]
    seen = {n for c in COLLECTIONS if c != collection for g in COLLECTIONS[c].values() for n in g}
    others = set(HELDOUT) | set(HARD) | {n for c, h in hashed.items() if c != collection for n in h}
    assert len(names) == 20 and not set(names) & (seen | others)
    assert set(names) <= set(hashed[collection])
    for name in names:
        assert load_problem(name).scenario == (2 if name.endswith("-s2") else 1)


def test_the_hard_problems_match_their_generator() -> None:
    from tools.mapgen.heldout import _hard_all

    for data in _hard_all():
        assert load_map_dict(data["name"]) == json.loads(json.dumps(data))


def test_the_heldout_collection_is_twenty_new_problems_of_the_same_groups() -> None:
    held = COLLECTIONS["heldout"]
    assert list(held) == list(COLLECTIONS["frozen"])  # the same four groups
    names = [n for group in held.values() for n in group]
    assert len(names) == 20 and not set(names) & set(FROZEN)
    assert set(names) <= set(HELDOUT)
    for name in names:
        p = load_problem(name)
        assert p.scenario == (2 if name.endswith("-s2") else 1)


def test_the_heldout_scenario1_maps_match_their_generator() -> None:
    from tools.mapgen.heldout import _scenario1

    for data in _scenario1():
        assert load_map_dict(data["name"]) == json.loads(json.dumps(data))
