"""The wire format of a job's Server-Sent Events (``GET /v1/training-jobs/{id}/events``).

The events themselves come from :mod:`services.job_events`; this module turns them into
SSE messages and documents their shape in OpenAPI (an SSE stream has no JSON body, so the
schema describes one message: its ``event`` name, ``id`` and JSON ``data``).
"""

from __future__ import annotations

import json
from typing import Literal

from pydantic import BaseModel, Field
from sse_starlette import EventSourceResponse, ServerSentEvent

from api.links import with_job_links
from services.job_events import JobEvent

__all__ = ["EventStreamResponse", "JobEventMessage", "to_message"]


class EventStreamResponse(EventSourceResponse):
    """``EventSourceResponse`` with its media type on the class, where OpenAPI looks."""

    media_type = "text/event-stream"


class JobEventMessage(BaseModel):
    """One message of the stream (``event:``, ``id:`` and ``data:`` lines)."""

    event: Literal["state", "progress", "result", "gone"] = Field(
        description="state: the status changed; progress: new training progress; "
        "result: the job ended (the last message); gone: the record expired (the last)"
    )
    id: str = Field(description="the message's number in this stream, from 0")
    data: str = Field(
        description="JSON: {id, status, attempts, cancel_requested} (state), the job's "
        "progress (progress), the whole job as GET /v1/training-jobs/{id} returns it "
        "(result), or {id, detail} (gone)"
    )


def to_message(ev: JobEvent, seq: int) -> ServerSentEvent:
    """The SSE message of event ``ev``, numbered ``seq``; a result carries the job's links."""
    data = with_job_links(ev.data) if ev.event == "result" else ev.data
    return ServerSentEvent(data=json.dumps(data, allow_nan=False), event=ev.event, id=str(seq))
