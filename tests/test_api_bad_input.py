"""Every bad input gets a 4xx ``application/problem+json`` naming the field, never a 500.

These requests are all refused before any job is stored, so the app needs no Redis here
(its clients connect lazily); the service tests in ``tests/service`` cover the rest.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api.app import create_app
from api.settings import ApiSettings

PROBLEM = {
    "map": {
        "width": 6.0,
        "height": 4.0,
        "obstacles": [{"type": "rectangle", "min": [2.8, 0.0], "max": [3.2, 1.2]}],
    },
    "robot": {"radius": 0.3},
    "start": {"x": 1.0, "y": 2.0, "theta": 0.0},
    "goal": {"x": 5.0, "y": 2.0},
    "cable": {"base": [0.2, 2.0], "length": 12.0},
}


@pytest.fixture(scope="module")
def client() -> TestClient:
    settings = ApiSettings(
        redis_url="redis://127.0.0.1:6379/0",
        key_prefix="tcfpp-test-bad-input:",
        max_body_bytes=64_000,
        max_obstacles=50,
        max_timesteps=100_000,
    )
    return TestClient(create_app(settings), raise_server_exceptions=False)


def _with(path: str, value: Any) -> dict[str, Any]:
    """PROBLEM with the dotted ``path`` set to ``value`` (``...`` deletes it)."""
    p = copy.deepcopy(PROBLEM)
    obj: Any = p
    parts = path.replace("]", "").replace("[", ".").split(".")
    for part in parts[:-1]:
        obj = obj[int(part)] if part.isdigit() else obj[part]
    last = parts[-1]
    if value is ...:
        del obj[last]
    elif last.isdigit():
        obj[int(last)] = value
    else:
        obj[last] = value
    return p


def _check(r: Any, status: int, field: str | None) -> None:
    assert r.status_code == status, r.text
    assert r.headers["content-type"].startswith("application/problem+json")
    body = r.json()
    assert body["status"] == status
    assert body["type"].startswith("urn:tcfpp:problem:")
    assert body["title"] and body["detail"] and body["instance"]
    if field is not None:
        fields = [e["field"] for e in body["errors"]]
        assert field in fields, fields


# (description, problem, field named in the answer) — all answered 422.
BAD_PROBLEMS = [
    ("start inside an obstacle", _with("start", {"x": 3.0, "y": 0.5}), "start"),
    ("start outside the map", _with("start.x", -1.0), "start"),
    ("goal outside the map", _with("goal.y", 40.0), "goal"),
    ("goal inside an obstacle", _with("goal", {"x": 3.0, "y": 0.6}), "goal"),
    ("non-positive width", _with("map.width", 0.0), "map.width"),
    ("negative cable length", _with("cable.length", -2.0), "cable.length"),
    ("cable links too long", _with("cable.link_length", 6.0), "cable.link_length"),
    ("cable links not a number", _with("cable.link_length", "1 m"), "cable.link_length"),
    ("non-positive radius", _with("robot.radius", 0.0), "robot.radius"),
    (
        "rectangle min >= max",
        _with("map.obstacles.0", {"type": "rectangle", "min": [3, 1], "max": [2, 2]}),
        "map.obstacles[0].max",
    ),
    (
        "self-crossing polygon",
        _with(
            "map.obstacles.0",
            {"type": "polygon", "vertices": [[2, 1], [3, 2], [3, 1], [2, 2]]},
        ),
        "map.obstacles[0].vertices",
    ),
    (
        "unknown obstacle type",
        _with("map.obstacles.0", {"type": "circle", "min": [1, 1], "max": [2, 2]}),
        "map.obstacles[0]",
    ),
    ("cable not at the base", _with("cable.nodes", [[0.5, 1.0], [1.0, 2.0]]), "cable.nodes[0]"),
    ("cable not at the robot", _with("cable.nodes", [[0.2, 2.0], [4.0, 3.0]]), "cable.nodes[1]"),
    (
        "cable through an obstacle",
        {
            **PROBLEM,
            "start": {"x": 5.0, "y": 0.5},
            "goal": {"x": 1.0, "y": 3.0},
            "cable": {"base": [0.2, 0.5], "length": 12.0},
        },
        "cable.base",
    ),
    ("missing start", _with("start", ...), "start"),
    ("missing map", _with("map", ...), "map"),
    ("unknown field", {**PROBLEM, "speed": 3}, "speed"),
    ("a string for a number", _with("start.x", "one"), "start.x"),
    ("a point with three numbers", _with("cable.base", [1, 2, 3]), "cable.base"),
    ("too many obstacles", _with("map.obstacles", [
        {"type": "rectangle", "min": [0.1 * i, 3.5], "max": [0.1 * i + 0.05, 3.6]}
        for i in range(51)
    ]), "map.obstacles"),
]  # fmt: skip


@pytest.mark.parametrize(
    ("what", "problem", "field"), BAD_PROBLEMS, ids=[b[0] for b in BAD_PROBLEMS]
)
def test_bad_problem_on_every_endpoint(
    client: TestClient, what: str, problem: dict, field: str
) -> None:
    _check(client.post("/v1/reference-paths", json=problem), 422, field)
    body = {"problem": problem, "path": [[1, 2], [5, 2]]}
    r = client.post("/v1/evaluations", json=body)
    _check(r, 422, None)
    assert any(e["field"].startswith("problem") for e in r.json()["errors"])
    r = client.post("/v1/training-jobs", json={"problem": problem, "training": {}})
    _check(r, 422, None)
    assert any(e["field"].startswith("problem") for e in r.json()["errors"])


def test_non_finite_numbers_are_refused(client: TestClient) -> None:
    text = json.dumps(PROBLEM).replace('"length": 12.0', '"length": NaN')
    r = client.post(
        "/v1/reference-paths", content=text, headers={"content-type": "application/json"}
    )
    _check(r, 422, "cable.length")
    text = json.dumps(PROBLEM).replace('"x": 1.0', '"x": Infinity')
    r = client.post(
        "/v1/reference-paths", content=text, headers={"content-type": "application/json"}
    )
    _check(r, 422, "start.x")


BAD_TRAINING = [
    ({"total_timesteps": 0}, "training.total_timesteps"),
    ({"total_timesteps": 100_001}, "training.total_timesteps"),
    ({"learning_rate": 0}, "training.learning_rate"),
    ({"learning_rate": -1e-3}, "training.learning_rate"),
    ({"gamma": 1.5}, "training.gamma"),
    ({"batch_size": 64, "buffer_size": 32}, "training.batch_size"),
    ({"net_arch": [0]}, "training.net_arch[0]"),
    ({"net_arch": [5000]}, "training.net_arch[0]"),
    ({"seed": -1}, "training.seed"),
    ({"exploration_final_eps": 2}, "training.exploration_final_eps"),
    ({"momentum": 0.9}, "training.momentum"),
    ({"torch_threads": 8}, "training.torch_threads"),
    ({"total_timesteps": "many"}, "training.total_timesteps"),
    ({"buffer_size": 10**9}, "training.buffer_size"),
    ({"preset": "quick"}, "training.preset"),
    ({"preset": "paper", "fourier_octaves": 99}, "training.fourier_octaves"),
]


@pytest.mark.parametrize(("training", "field"), BAD_TRAINING, ids=[f for _, f in BAD_TRAINING])
def test_bad_training_options(client: TestClient, training: dict, field: str) -> None:
    body = {
        "problem": PROBLEM,
        "training": {"total_timesteps": 1000, "learning_starts": 100, **training},
    }
    _check(client.post("/v1/training-jobs", json=body), 422, field)


def test_infeasible_goal_is_refused_at_submission(client: TestClient) -> None:
    short = _with("cable.length", 2.0)  # the goal is 4.8 m from the base
    body = {"problem": short, "training": {"total_timesteps": 1000, "learning_starts": 100}}
    r = client.post("/v1/training-jobs", json=body)
    _check(r, 422, "problem.goal")
    assert r.json()["type"].endswith("infeasible-goal")
    ok = client.post("/v1/reference-paths", json=short)
    assert ok.status_code == 200 and ok.json()["feasible"] is False


BAD_PATHS = [
    ([[1, 2]], "path"),
    ([[1, 2], [1, 2, 3]], "path[1]"),
    ([[1, 2], ["a", 2]], "path[1][0]"),
    ([[1, 2], [50, 2]], None),
]


@pytest.mark.parametrize(("path", "field"), BAD_PATHS)
def test_bad_evaluation_paths(client: TestClient, path: list, field: str | None) -> None:
    r = client.post("/v1/evaluations", json={"problem": PROBLEM, "path": path})
    _check(r, 422, field)


def test_malformed_json_wrong_type_and_oversized_bodies(client: TestClient) -> None:
    for url in ("/v1/reference-paths", "/v1/evaluations", "/v1/training-jobs"):
        r = client.post(url, content=b'{"map": ', headers={"content-type": "application/json"})
        _check(r, 400, "body")
        r = client.post(url, content=b"map=1", headers={"content-type": "text/plain"})
        _check(r, 415, "Content-Type")
        r = client.post(url, content=b"[1, 2]", headers={"content-type": "application/json"})
        _check(r, 422, None)
        big = b'{"pad": "' + b"x" * 70_000 + b'"}'
        r = client.post(url, content=big, headers={"content-type": "application/json"})
        _check(r, 413, "body")

    def chunks() -> Any:  # no Content-Length: refused as it streams in
        for _ in range(100):
            yield b" " * 1000

    r = client.post(
        "/v1/reference-paths", content=chunks(), headers={"content-type": "application/json"}
    )
    _check(r, 413, "body")


def test_unknown_routes_methods_maps_and_options(client: TestClient) -> None:
    _check(client.get("/v1/nothing"), 404, None)
    _check(client.put("/v1/reference-paths", json=PROBLEM), 405, None)
    _check(client.get("/v1/maps/no-such-map"), 404, "name")
    r = client.post("/v1/reference-paths", params={"method": "astar"}, json=PROBLEM)
    _check(r, 422, "method")
    r = client.post("/v1/reference-paths", params={"method": "yen"}, json=PROBLEM)
    _check(r, 422, "method")  # disabled on this server
    r = client.post("/v1/reference-paths", params={"k": 0}, json=PROBLEM)
    _check(r, 422, "k")
