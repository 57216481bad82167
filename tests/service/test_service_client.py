"""A Python client generated from the running service's ``/openapi.json`` plans and trains.

At test time: ``tcfpp serve`` (API processes on the session's Redis, with an API key) and a
real worker; ``openapi-python-client`` generates a package from the document the server
serves; the test imports it and uses only its typed functions and models: list the maps,
fetch one, plan a reference path, get a typed problem for bad input and for a missing
key, submit a job, follow it to its typed result, describe and replay its policy. The
pictures of the job and the rollout are fetched too.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from service_helpers import TINY_PROBLEM, free_port, start_serve, stop_serve, tiny_training

from services.planning import reference_path
from tcfpp_core.maps import load_map_dict

pytestmark = pytest.mark.service

_KEY = "client-test-key"

_CONFIG = """\
package_name_override: tcfpp_client
project_name_override: tcfpp-client
post_hooks: []
content_type_overrides:
  application/zip: application/octet-stream
"""


@pytest.fixture(scope="module")
def base_url(
    service_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """``tcfpp serve`` on the session's Redis (so only the API runs; the worker is the
    session's), with an API key."""
    port = free_port()
    log = tmp_path_factory.mktemp("serve") / "serve.log"
    env = {**os.environ, **service_env, "TCFPP_API_KEYS": _KEY, "TCFPP_PORT": str(port)}
    proc = start_serve(env, port, log)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        stop_serve(proc)


@pytest.fixture(scope="module")
def generated(base_url: str, tmp_path_factory: pytest.TempPathFactory) -> Any:
    """The client package generated from the server's own ``/openapi.json``."""
    work = tmp_path_factory.mktemp("client")
    doc = work / "openapi.json"
    doc.write_bytes(httpx.get(base_url + "/openapi.json", timeout=60).content)
    (work / "config.yml").write_text(_CONFIG, encoding="utf-8")
    r = subprocess.run(
        [
            sys.executable, "-m", "openapi_python_client", "generate",
            "--path", str(doc), "--meta", "none", "--config", str(work / "config.yml"),
            "--output-path", str(work / "tcfpp_client"),
        ],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert "WARNING" not in r.stdout + r.stderr, r.stdout + r.stderr
    sys.path.insert(0, str(work))
    try:
        yield importlib.import_module("tcfpp_client")
    finally:
        sys.path.remove(str(work))
        for name in [m for m in sys.modules if m.split(".")[0] == "tcfpp_client"]:
            del sys.modules[name]


def _mod(name: str) -> Any:
    return importlib.import_module(f"tcfpp_client.{name}")


def test_the_generated_client_plans_and_reports_typed_errors(generated: Any, base_url: str) -> None:
    client = generated.AuthenticatedClient(base_url=base_url, token=_KEY, timeout=60.0)
    models = _mod("models")
    maps = _mod("api.maps.list_maps").sync(client=client)
    assert "dots-1" in [m.name for m in maps]
    assert all(isinstance(m, models.MapSummaryOut) for m in maps)
    bundled = _mod("api.maps.get_map").sync(name="dots-1", client=client)
    assert isinstance(bundled, models.ProblemOut)
    assert bundled.to_dict() == load_map_dict("dots-1")

    problem = models.ProblemIn.from_dict(bundled.to_dict())
    plan = _mod("api.reference_paths.plan_reference_path")
    answer = plan.sync(client=client, body=problem)
    assert isinstance(answer, models.ReferencePathOut)
    expected = reference_path(load_map_dict("dots-1"), max_obstacles=1000)
    assert answer.feasible is True
    assert answer.reference_path == expected["reference_path"]
    assert answer.h_signature == expected["h_signature"] == [1, 4, 2, 5, 3, 6]
    assert isinstance(answer.cable, models.CableAnswerOut)
    assert answer.cable.required_length == pytest.approx(expected["cable"]["required_length"])
    assert all(isinstance(c, models.CandidateOut) for c in answer.candidates)
    # every field of the answer is in the document (none left to additional_properties)
    assert answer.additional_properties == {} and answer.cable.additional_properties == {}

    bad = load_map_dict("dots-1")
    bad["cable"]["length"] = -1.0
    refused = plan.sync_detailed(client=client, body=models.ProblemIn.from_dict(bad))
    assert refused.status_code == 422
    assert isinstance(refused.parsed, models.ProblemDetails)
    assert refused.parsed.errors[0].field == "cable.length"

    anonymous = generated.Client(base_url=base_url, timeout=60.0)
    denied = plan.sync_detailed(client=anonymous, body=problem)
    assert denied.status_code == 401 and isinstance(denied.parsed, models.ProblemDetails)


def test_the_generated_client_submits_a_job_and_reads_its_typed_result(
    generated: Any, base_url: str, worker: Any
) -> None:
    client = generated.AuthenticatedClient(base_url=base_url, token=_KEY, timeout=60.0)
    models = _mod("models")
    body = models.TrainingJobIn.from_dict(
        {"problem": TINY_PROBLEM, "training": tiny_training(3000)}
    )
    job = _mod("api.training_jobs.submit_training_job").sync(client=client, body=body)
    assert isinstance(job, models.TrainingJobOut)
    assert job.status in ("queued", "running") and job.id.startswith("job_")
    assert isinstance(job.reference_path, models.ReferencePathOut)
    assert job.training.total_timesteps == 3000

    get = _mod("api.training_jobs.get_training_job")
    deadline = time.monotonic() + 240
    while True:
        job = get.sync(job_id=job.id, client=client)
        if job.status not in ("queued", "running"):
            break
        assert time.monotonic() < deadline, job.to_dict()
        time.sleep(0.5)
    assert job.status == "succeeded", job.to_dict()
    assert isinstance(job.result, models.JobResultOut)
    assert isinstance(job.progress, models.TrainingProgressOut)
    # the default preset may stop early once its greedy policy reaches the goal
    assert 0 < job.progress.timesteps <= 3000 and job.progress.stage == "done"
    for part in (job, job.result, job.result.metrics, job.progress, job.training):
        assert part.additional_properties == {}, (type(part).__name__, part.additional_properties)
    assert len(job.result.planned_path) >= 2 and job.result.planned_path[0] == [1.0, 2.0]

    policy = _mod("api.policies.get_policy").sync(policy_id=job.result.policy_id, client=client)
    assert isinstance(policy, models.PolicyOut)
    assert policy.sha256 == job.result.policy_sha256 and policy.job_id == job.id
    replay = _mod("api.policies.rollout_policy").sync(
        policy_id=policy.id, client=client, body=models.RolloutIn()
    )
    assert isinstance(replay, models.RolloutOut)
    assert replay.planned_path == job.result.planned_path  # the training run's own plan

    # and their pictures, over plain HTTP
    h = {"Authorization": f"Bearer {_KEY}"}
    for url, kwargs in (
        (f"/v1/training-jobs/{job.id}", {"headers": {**h, "Accept": "image/png"}}),
        (f"/v1/training-jobs/{job.id}?format=svg", {"headers": h}),
    ):
        r = httpx.get(base_url + url, timeout=60, **kwargs)
        assert r.status_code == 200 and r.headers["content-type"].startswith("image/"), url
    png = httpx.post(
        base_url + f"/v1/policies/{policy.id}/rollout?format=png", headers=h, timeout=120
    )
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
