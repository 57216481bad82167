"""API settings (``TCFPP_*`` environment variables)."""

from __future__ import annotations

import hashlib
from typing import Annotated

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import NoDecode

from services.settings import ServiceSettings

__all__ = ["ApiSettings"]


class ApiSettings(ServiceSettings):
    """Settings of the HTTP API (``tcfpp serve``)."""

    api_keys: Annotated[list[SecretStr], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated API keys; each key is a tenant. Empty: no "
        "authentication, one anonymous tenant.",
    )
    max_map_bytes: int = Field(
        default=64 * 1_048_576,
        ge=1024,
        description="Largest body of POST /v1/maps (a map image or grid) [bytes].",
    )
    max_body_bytes: int = Field(
        default=1_048_576, ge=1024, description="Largest request body accepted [bytes]."
    )
    max_active_jobs_per_tenant: int = Field(
        default=20,
        ge=1,
        description="Unfinished (queued or running) jobs a tenant may have; more get 429.",
    )
    allow_yen: bool = Field(
        default=False,
        description="Accept method=yen on /v1/reference-paths (the paper's slow method, "
        "tens of seconds per call).",
    )
    readiness_timeout_s: float = Field(
        default=1.0, gt=0, description="How long /readyz waits for a worker's ping [s]."
    )
    host: str = Field(default="127.0.0.1", description="Address the API listens on.")
    port: int = Field(default=8000, ge=0, le=65535, description="Port the API listens on.")
    api_workers: int = Field(default=1, ge=1, description="uvicorn worker processes.")
    data_dir: str | None = Field(
        default=None,
        description="Embedded mode: directory of the private Redis's append-only file "
        "(default ~/.local/share/tcfpp).",
    )

    @field_validator("api_keys", mode="before")
    @classmethod
    def _split(cls, value: object) -> object:
        if isinstance(value, str):
            return [k.strip() for k in value.split(",") if k.strip()]
        return value

    def key_digests(self) -> list[str]:
        """SHA-256 digests of the configured keys (the keys themselves are not kept around)."""
        return [hashlib.sha256(k.get_secret_value().encode()).hexdigest() for k in self.api_keys]
