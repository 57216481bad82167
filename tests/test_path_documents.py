"""One path file format: what the API returns with a path, ``tcfpp simulate`` and
``tcfpp render`` read as it is (``tcfpp_core.sim.paths.path_from_document``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient

from api.app import create_app
from api.settings import ApiSettings
from cli.main import main
from tcfpp_core.exceptions import InvalidPath
from tcfpp_core.maps import load_map_dict, load_problem
from tcfpp_core.sim.paths import path_from_document

LINE = [[1.5, 7.5], [2.8, 6.4], [12.2, 6.4], [13.5, 7.5]]
PTS = tuple((float(x), float(y)) for x, y in LINE)


@pytest.mark.parametrize(
    ("doc", "label"),
    [
        ({"path": LINE}, "path"),
        (
            {"feasible": True, "method": "default", "reference_path": LINE},
            "reference path (default)",
        ),
        (
            {"plan_source": "final", "planned_path": LINE, "reference_path": [[0, 0], [1, 1]]},
            "planned path (final)",
        ),
        ({"id": "job_x", "status": "succeeded", "result": {"planned_path": LINE}}, "planned path"),
        ({"label": "TCFPP", "path": LINE}, "TCFPP"),
    ],
)
def test_every_answer_with_a_path_is_a_path_document(doc: dict[str, Any], label: str) -> None:
    wmap = load_problem("dots-1").map
    assert path_from_document(doc, wmap) == (label, PTS)


@pytest.mark.parametrize(
    ("doc", "field"),
    [
        ({"feasible": False, "reference_path": None}, "reference_path"),
        ({"id": "job_x", "status": "running", "result": None}, "result"),
        ({"result": {"planned_path": [[1, 5], [99, 5]]}}, "result.planned_path[1]"),
        ({"waypoints": LINE}, "path"),
        ([[1, 5], [2, 5]], "path"),
    ],
)
def test_bad_path_documents_name_the_field(doc: object, field: str) -> None:
    with pytest.raises(InvalidPath) as err:
        path_from_document(doc, load_problem("dots-1").map)
    assert err.value.field == field


def test_the_apis_answers_feed_simulate_and_render(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    client = TestClient(
        create_app(ApiSettings(redis_url="redis://127.0.0.1:6379/0", key_prefix="t-docs:"))
    )
    problem = load_map_dict("dots-1")
    prob = tmp_path / "problem.json"
    prob.write_text(json.dumps(problem))
    ref = tmp_path / "ref.json"
    answer = client.post("/v1/reference-paths", json=problem)
    assert answer.status_code == 200, answer.text
    ref.write_text(answer.text)
    # the answer as it is names itself (it carries its path as points and as poses)
    assert path_from_document(answer.json(), load_problem("dots-1").map)[0] == (
        "reference path (default)"
    )
    response = client.post(
        "/v1/evaluations",
        json={
            "problem": problem,
            "path": json.loads(ref.read_text())["reference_path"],
            "record_trace": True,
        },
    )
    assert response.status_code == 200, response.text
    evaluation = response.json()
    assert main(["simulate", str(prob), "--path", str(ref)]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics == evaluation["metrics"]
    ev = tmp_path / "evaluation.json"
    ev.write_text(json.dumps(evaluation))
    out = tmp_path / "fig.png"
    assert (
        main(["render", str(prob), "--path", str(ref), "--trace", str(ev), "--out", str(out)]) == 0
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
