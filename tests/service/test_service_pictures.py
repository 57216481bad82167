"""Pictures of stored resources: drawn in the heavy planning lane, never in the API process.

A real Redis and a real Celery worker (the policy is trained by it). A drawing, and a
rollout's replay before it, is CPU work of up to seconds; in a planning lane it has the
lanes' kill timeout, so past it the answer is 422 ``too-complex`` naming
``task_timeout_s``, which only a lane's task can give.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from service_helpers import TINY_PROBLEM, tiny_training, wait_for

from tests.mission_helpers import mission_body

pytestmark = pytest.mark.service

DATA = Path(__file__).resolve().parents[1] / "data" / "maps"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_every_picture_is_drawn_in_a_planning_lane(make_client: Any, worker: Any) -> None:
    client = make_client()
    files = {
        "yaml": ("tb3_sandbox.yaml", (DATA / "tb3_sandbox.yaml").read_bytes()),
        "image": ("tb3_sandbox.pgm", (DATA / "tb3_sandbox.pgm").read_bytes()),
    }
    r = client.post("/v1/maps", files=files, params={"name": "sandbox"})
    assert r.status_code in (200, 201), r.text
    map_id = r.json()["id"]
    r = client.post("/v1/missions", json=mission_body())
    assert r.status_code == 201, r.text
    mission = r.json()
    r = client.post(
        "/v1/training-jobs", json={"problem": TINY_PROBLEM, "training": tiny_training(1000)}
    )
    assert r.status_code == 202, r.text
    job = wait_for(client, r.json()["id"], lambda j: j["status"] in ("succeeded", "failed"))
    assert job["status"] == "succeeded", job["error"]
    policy_id = job["result"]["policy_id"]

    pictures = [
        ("GET", f"/v1/maps/{map_id}"),
        ("GET", "/v1/maps/dots-1"),
        ("GET", f"/v1/training-jobs/{job['id']}"),
        ("GET", f"/v1/missions/{mission['id']}"),
        ("POST", f"/v1/policies/{policy_id}/rollout"),
    ]
    for method, url in pictures:
        pic = client.request(method, url, params={"format": "png"})
        assert pic.status_code == 200, (url, pic.text)
        assert pic.headers["content-type"] == "image/png" and pic.content[:8] == PNG_MAGIC, url

    slow = make_client(task_timeout_s=0.01)  # no drawing ends within 10 ms
    for method, url in pictures:
        r = slow.request(method, url, params={"format": "png"})
        assert r.status_code == 422, (url, r.status_code, r.text[:200])
        assert r.json()["type"] == "urn:tcfpp:problem:too-complex", (url, r.text)
        assert r.json()["errors"][0]["limit"] == "task_timeout_s", (url, r.text)
        # the JSON form is read, not computed: it does not go through a lane
        assert slow.request(method, url).status_code == 200 or method == "POST", url
    # and nothing stored was touched by a stopped drawing
    assert client.get(f"/v1/missions/{mission['id']}").json()["version"] == mission["version"]
    assert client.get(f"/v1/policies/{policy_id}").status_code == 200
