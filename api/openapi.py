"""The OpenAPI document: error responses, examples from the bundled maps, and what this
server accepts.

FastAPI builds the document from the routes and the pydantic models; this module adds
what it cannot know:

* every error is ``application/problem+json`` (:class:`~api.responses.ProblemDetails`),
  declared per status with :func:`problem_responses`, in place of FastAPI's own 422;
* request and response examples are bundled maps (``dots-1``, ``dots-1-s2``) and the
  answers this server computes for them, when the document is first asked for;
* ``method=yen`` is advertised only where the server accepts it (``TCFPP_ALLOW_YEN``);
* an event stream's events are typed (:func:`event_stream_content`): OpenAPI 3.1 has no
  keyword for the items of a stream (3.2's ``itemSchema``), so the ``text/event-stream``
  schema describes *one event*, as the OpenAPI media-type registry models a Server-Sent
  Event (an object of its fields, the reading schemathesis and 3.2 tools share), with
  one variant per event name and its ``data`` the JSON of a component schema.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute
from pydantic import BaseModel

from api.errors import PROBLEM_JSON
from api.responses import ProblemDetails

__all__ = [
    "ERROR_STATUSES",
    "event_stream_content",
    "install_openapi",
    "operation_id",
    "problem_responses",
]

ERROR_STATUSES: dict[int, str] = {
    400: "Malformed JSON body.",
    401: "No API key, or an unknown one (only when keys are configured).",
    404: "No such resource (or another tenant's).",
    409: "A concurrent change won; retry (see Retry-After).",
    413: "The request body is larger than the limit (TCFPP_MAX_BODY_BYTES).",
    415: "The body is not application/json.",
    422: "Invalid input: each offending field is named in errors[].",
    429: "Too many requests or unfinished jobs; retry after Retry-After seconds.",
    503: "The job store, the queue or the planners are unavailable; retry later.",
}
"""The error statuses the API answers with, and what each means."""

_EXAMPLE_MAPS = ("dots-1", "dots-1-s2")

_PROBLEM_REF = "#/components/schemas/ProblemDetails"

_SLUGS = {
    400: ("malformed-json", "Malformed JSON", "body"),
    401: ("unauthorized", "Unauthorized", None),
    404: ("not-found", "Not found", "id"),
    409: ("conflict", "Conflict", None),
    413: ("body-too-large", "Body too large", "body"),
    415: ("unsupported-media-type", "Unsupported media type", "Content-Type"),
    422: ("invalid-input", "Invalid input", "cable.length"),
    429: ("too-many-jobs", "Too many unfinished jobs", None),
    503: ("unavailable", "Service unavailable", None),
}
"""An example problem type, title and offending field per status."""


def _problem_example(status: int, path: str) -> dict[str, Any]:
    slug, title, field = _SLUGS.get(status, ("error", "Error", None))
    detail = ERROR_STATUSES.get(status, "error")
    out: dict[str, Any] = {
        "type": f"urn:tcfpp:problem:{slug}",
        "title": title,
        "status": status,
        "detail": detail,
        "instance": path,
    }
    if field is not None:
        out["errors"] = [{"field": field, "message": detail}]
    return out


def problem_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """The ``responses`` of a route or router for these error statuses (all if none)."""
    return {
        s: {"model": ProblemDetails, "description": ERROR_STATUSES[s]}
        for s in (statuses or tuple(ERROR_STATUSES))
    }


_STREAMED: dict[str, type[BaseModel]] = {}
"""The models an event stream's data refers to (:func:`event_stream_content`), by
component name; the document gets those no route's body or answer brought in."""


def event_stream_content(
    events: Mapping[str, type[BaseModel]],
    *,
    description: str,
    example: tuple[str, dict[str, Any]],
) -> dict[str, Any]:
    """The ``text/event-stream`` content of a route's answer whose events are ``events``
    (event name -> the model of its JSON ``data``): one event is an object with ``event``
    (the name), ``id`` and ``data`` (a string of JSON: ``contentMediaType`` and
    ``contentSchema``, the model's component). ``example``: an event's name and data,
    shown as the schema reads it (the first event of its stream)."""
    variants = []
    for name, model in events.items():
        _STREAMED[model.__name__] = model
        variants.append(
            {
                "type": "object",
                "title": f"{name} event",
                "required": ["event", "data"],
                "properties": {
                    "event": {"const": name},
                    "id": {"type": "string", "description": "the event's number in its stream"},
                    "data": {
                        "type": "string",
                        "contentMediaType": "application/json",
                        "contentSchema": {"$ref": f"#/components/schemas/{model.__name__}"},
                    },
                },
            }
        )
    schema = {"description": description, "oneOf": variants}
    name, data = example
    shown = {"event": name, "id": "0", "data": json.dumps(data, separators=(", ", ": "))}
    return {"text/event-stream": {"schema": schema, "example": shown}}


def _streamed_models(doc: dict[str, Any]) -> None:
    """Add the event streams' data models (and the models they name) that are not in the
    document's components yet."""
    schemas = doc.setdefault("components", {}).setdefault("schemas", {})
    for name, model in _STREAMED.items():
        if name in schemas:
            continue
        schema = model.model_json_schema(
            ref_template="#/components/schemas/{model}", mode="serialization"
        )
        for sub, body in schema.pop("$defs", {}).items():
            schemas.setdefault(sub, body)
        schemas[name] = schema


def operation_id(route: APIRoute) -> str:
    """A route's operation id: its own (named by hand), else its function's name."""
    return route.operation_id or route.name


def _examples() -> dict[str, Any]:
    """Bundled problems, and this server's answers for the first."""
    from services import planning

    problems = {name: planning.get_map(name) for name in _EXAMPLE_MAPS}
    first = problems[_EXAMPLE_MAPS[0]]
    answer = planning.reference_path(first, max_obstacles=10**6)
    return {
        "problems": problems,
        "reference_path": answer,
        "maps": planning.list_maps()[:3],
        "evaluation_body": {"problem": first, "path": answer["reference_path"]},
        "job_body": {
            "problem": first,
            "training": {"total_timesteps": 20000, "seed": 0},
        },
    }


def _problem_json(doc: dict[str, Any]) -> None:
    """Error answers are problem+json, with one example each."""
    for path, item in doc.get("paths", {}).items():
        for op in item.values():
            for status, response in op.get("responses", {}).items():
                if not status.isdigit() or int(status) < 400:
                    continue
                # a route may declare an error with a description only: it is a problem too
                content = response.setdefault(
                    "content", {PROBLEM_JSON: {"schema": {"$ref": _PROBLEM_REF}}}
                )
                if "application/json" in content:
                    body = content.pop("application/json")
                    content[PROBLEM_JSON] = body
                for media in content.values():
                    media.setdefault("example", _problem_example(int(status), path))
    # FastAPI's own validation-error models are not used by any response any more
    schemas = doc.get("components", {}).get("schemas", {})
    text = str(doc.get("paths"))
    for name in ("HTTPValidationError", "ValidationError"):
        if name in schemas and f"/{name}'" not in text:
            del schemas[name]


def _no_yen(doc: dict[str, Any]) -> None:
    """Drop ``yen`` from every enum that offers it (this server refuses it)."""

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            enum = node.get("enum")
            if isinstance(enum, list) and "yen" in enum:
                node["enum"] = [v for v in enum if v != "yen"]
                if node.get("default") == "yen":
                    node.pop("default")
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(doc)
    for item in doc.get("paths", {}).values():
        for op in item.values():
            op["parameters"] = [
                p
                for p in op.get("parameters", [])
                if not (p.get("in") == "query" and p.get("name") == "k")
            ]


def _add_examples(doc: dict[str, Any], ex: dict[str, Any]) -> None:
    def op(path: str, method: str) -> dict[str, Any]:
        found: dict[str, Any] = doc.get("paths", {}).get(path, {}).get(method, {})
        return found

    def request(path: str, method: str, examples: dict[str, Any]) -> None:
        body = op(path, method).get("requestBody", {}).get("content", {})
        if "application/json" in body:
            body["application/json"]["examples"] = {
                k: {"summary": k, "value": v} for k, v in examples.items()
            }

    def response(path: str, method: str, status: str, value: Any) -> None:
        content = op(path, method).get("responses", {}).get(status, {}).get("content", {})
        if "application/json" in content:
            content["application/json"]["example"] = value

    request("/v1/reference-paths", "post", ex["problems"])
    response("/v1/reference-paths", "post", "200", ex["reference_path"])
    request("/v1/evaluations", "post", {"dots-1 reference path": ex["evaluation_body"]})
    request("/v1/training-jobs", "post", {"dots-1": ex["job_body"]})
    response("/v1/maps", "get", "200", ex["maps"])
    response("/v1/maps/{name}", "get", "200", ex["problems"][_EXAMPLE_MAPS[0]])


def install_openapi(app: FastAPI, *, allow_yen: bool) -> None:
    """Replace ``app.openapi`` with the document described in the module docstring."""

    def build() -> dict[str, Any]:
        if app.openapi_schema is not None:
            return app.openapi_schema
        doc = get_openapi(
            title=app.title,
            version=app.version,
            description=app.description,
            routes=app.routes,
            tags=app.openapi_tags,
        )
        doc = copy.deepcopy(doc)
        _problem_json(doc)
        _streamed_models(doc)
        if not allow_yen:
            _no_yen(doc)
        _add_examples(doc, _examples())
        app.openapi_schema = doc
        return doc

    setattr(app, "openapi", build)  # noqa: B010 - FastAPI's documented way to customise it
