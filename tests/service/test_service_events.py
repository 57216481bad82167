"""Live progress: the Server-Sent Events of a job, and Celery's task events for monitors.

A real Redis and a real worker process run the jobs; the events are read as a client
reads them (``text/event-stream`` parsed line by line).
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any

import pytest
from service_helpers import TINY_PROBLEM, tiny_training, wait_for

pytestmark = pytest.mark.service


def _raw_events(client: Any, job_id: str, **kw: Any) -> list[dict[str, str]]:
    """The events of one stream, to its end, as a client parses them: ``event``, ``id``
    and ``data`` (its lines joined), comments dropped."""
    out: list[dict[str, str]] = []
    with client.stream("GET", f"/v1/training-jobs/{job_id}/events", **kw) as r:
        assert r.status_code == 200, r.read()
        assert r.headers["content-type"].startswith("text/event-stream")
        fields: dict[str, str] = {}
        data: list[str] = []
        for line in r.iter_lines():
            if line == "":
                if data:
                    out.append({"event": "message", **fields, "data": "\n".join(data)})
                fields, data = {}, []
            elif line.startswith(("event:", "id:")):
                name, _, value = line.partition(":")
                fields[name] = value.strip()
            elif line.startswith("data:"):
                data.append(line[5:].strip())
    return out


def _events(client: Any, job_id: str, **kw: Any) -> list[tuple[str, dict[str, Any]]]:
    """The events of one stream, to its end, as ``(event, data)``."""
    return [(e["event"], json.loads(e["data"])) for e in _raw_events(client, job_id, **kw)]


def _submit(client: Any, steps: int, **kw: Any) -> dict[str, Any]:
    body = {"problem": TINY_PROBLEM, "training": tiny_training(steps)}
    r = client.post("/v1/training-jobs", json=body, **kw)
    assert r.status_code == 202, r.text
    job: dict[str, Any] = r.json()
    return job


def test_events_carry_states_and_progress_and_end_with_the_result(client: Any, worker: Any) -> None:
    job = _submit(client, 3000)
    events = _events(client, job["id"])
    names = [n for n, _ in events]
    assert names[0] == "state" and names[-1] == "result", names
    assert names.count("result") == 1

    states = [d["status"] for n, d in events if n == "state"]
    assert states[-1] == "succeeded"
    assert states == [s for s in ("queued", "running", "succeeded") if s in states]

    final = events[-1][1]
    stored = client.get(f"/v1/training-jobs/{job['id']}").json()
    # The last report is the job's final progress (an early stop may end before 3000).
    steps = [d["timesteps"] for n, d in events if n == "progress"]
    assert steps == sorted(steps) and steps[-1] == stored["progress"]["timesteps"]
    assert any(0 < s < steps[-1] for s in steps), f"no progress while training: {steps}"
    assert all(d["total_timesteps"] == 3000 for n, d in events if n == "progress")
    assert final["status"] == stored["status"] == "succeeded"
    assert final["result"] == stored["result"]
    assert final["links"]["self"] == f"/v1/training-jobs/{job['id']}"

    # A finished job's stream opens with its state and ends with its result at once.
    again = _events(client, job["id"])
    assert [n for n, _ in again] == ["state", "progress", "result"]
    assert again[-1][1]["result"] == stored["result"]


def test_every_event_is_one_the_openapi_document_describes(client: Any, worker: Any) -> None:
    # A client generated from /openapi.json reads the stream by it: each event must be
    # one of the documented variants, and its data valid against the variant's schema.
    import jsonschema_rs

    doc = client.get("/openapi.json").json()
    responses = doc["paths"]["/v1/training-jobs/{job_id}/events"]["get"]["responses"]
    media = responses["200"]["content"]["text/event-stream"]
    schema = media["schema"]
    variants = {v["properties"]["event"]["const"]: v for v in schema["oneOf"]}
    assert set(variants) == {"state", "progress", "result", "gone"}

    def validator(s: dict[str, Any]) -> Any:  # its $refs resolve in the document's components
        return jsonschema_rs.Draft202012Validator({**s, "components": doc["components"]})

    event_schema = validator(schema)
    event_schema.validate(media["example"])  # the document's own example is such an event
    data_schemas = {
        n: validator(v["properties"]["data"]["contentSchema"]) for n, v in variants.items()
    }
    job = _submit(client, 3000)
    events = _raw_events(client, job["id"])
    assert [e["event"] for e in events][-1] == "result"
    for e in events:
        event_schema.validate(e)
        data_schemas[e["event"]].validate(json.loads(e["data"]))
    # and the schemas do hold the stream to something: a state without its attempts fails
    state = next(json.loads(e["data"]) for e in events if e["event"] == "state")
    del state["attempts"]
    assert not data_schemas["state"].is_valid(state)


def test_events_of_a_cancelled_job_end_with_the_cancelled_job(client: Any, worker: Any) -> None:
    job = _submit(client, 200_000)
    wait_for(client, job["id"], lambda j: j["progress"]["timesteps"] > 0)
    got: list[tuple[str, dict[str, Any]]] = []
    reader = threading.Thread(target=lambda: got.extend(_events(client, job["id"])))
    reader.start()
    time.sleep(1.0)
    assert client.delete(f"/v1/training-jobs/{job['id']}").status_code == 200
    reader.join(60)
    assert not reader.is_alive(), "the stream did not end after the job was cancelled"
    last = got[-1][1]
    assert got[-1][0] == "result" and last["status"] == "cancelled", last["progress"]
    assert [d["status"] for n, d in got if n == "state"][-1] == "cancelled"


def test_events_of_an_unknown_job_are_a_404_problem(client: Any) -> None:
    r = client.get("/v1/training-jobs/job_" + "0" * 32 + "/events")
    assert r.status_code == 404
    assert r.headers["content-type"].startswith("application/problem+json")
    assert r.json()["errors"][0]["field"] == "id"


def test_events_of_another_tenants_job_are_not_found(make_client: Any) -> None:
    c = make_client(api_keys="key-a,key-b")
    a = {"Authorization": "Bearer key-a"}
    job = _submit(c, 1000, headers=a)
    try:
        r = c.get(
            f"/v1/training-jobs/{job['id']}/events", headers={"Authorization": "Bearer key-b"}
        )
        assert r.status_code == 404
        assert c.get(f"/v1/training-jobs/{job['id']}/events").status_code == 401
    finally:
        c.delete(f"/v1/training-jobs/{job['id']}", headers=a)


def test_celery_task_events_reach_a_monitor(
    service_env: dict[str, str], client: Any, worker: Any
) -> None:
    """What Flower sees: task-sent from the API's publisher, then the worker's events."""
    from services.settings import ServiceSettings
    from worker.celery_app import make_celery

    settings = ServiceSettings(
        **{k.removeprefix("TCFPP_").lower(): v for k, v in service_env.items()}
    )
    app = make_celery(settings)
    seen: list[tuple[str, str]] = []
    ready = threading.Event()

    def on_event(event: dict[str, Any]) -> None:
        seen.append((event["type"], str(event.get("uuid", ""))))

    with app.connection() as conn:
        receiver = app.events.Receiver(conn, handlers={"*": on_event})

        def capture() -> None:
            ready.set()
            receiver.capture(limit=None, timeout=None, wakeup=True)

        t = threading.Thread(target=capture, daemon=True)
        t.start()
        ready.wait(5)
        time.sleep(1.0)  # the receiver's queue is bound once capture() has started
        job = _submit(client, 600)
        deadline = time.monotonic() + 120
        wanted = {"task-sent", "task-received", "task-started", "task-succeeded"}
        while time.monotonic() < deadline and not wanted <= {n for n, _ in seen}:
            time.sleep(0.3)
        receiver.should_stop = True
        t.join(10)
    names = {n for n, _ in seen}
    assert wanted <= names, f"task events seen: {sorted(names)} (job {job['id']})"
