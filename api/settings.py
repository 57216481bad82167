"""API settings (``TCFPP_*`` environment variables)."""

from __future__ import annotations

import hashlib
import ipaddress
import json
import os
from typing import Annotated

from pydantic import Field, SecretStr, field_validator
from pydantic_settings import NoDecode

from services.compute import LaneConfig
from services.limits import PlanningLimits
from services.settings import ServiceSettings

_FORBIDDEN_KEY_CHARS = "[]\"'"

__all__ = ["ApiSettings"]


class ApiSettings(ServiceSettings):
    """Settings of the HTTP API (``tcfpp serve``)."""

    api_keys: Annotated[list[SecretStr], NoDecode] = Field(
        default_factory=list,
        description="API keys, comma-separated or a JSON list of strings; each key is a "
        "tenant. Keys may not contain brackets or quotes. Empty: no authentication, one "
        "anonymous tenant.",
    )
    public_addr: str | None = Field(
        default=None,
        description="The host address the API is published on when that is not `host` "
        "(compose sets it from TCFPP_PUBLISH_ADDR). A non-loopback address, or host, "
        "needs TCFPP_API_KEYS: the API refuses to start without them.",
    )
    max_total_vertices: int = Field(
        default=PlanningLimits.max_total_vertices,
        ge=3,
        description="Most polygon vertices, summed over a map's obstacles (a rectangle "
        "counts 4); more get 422 limit-exceeded.",
    )
    max_cable_nodes: int = Field(
        default=PlanningLimits.max_cable_nodes,
        ge=2,
        description="Most points of a deployed cable; more get 422 limit-exceeded.",
    )
    max_cable_links: int = Field(
        default=PlanningLimits.max_cable_links,
        ge=10,
        description="Most links of a simulated cable (cable.length over cable.link_length, "
        "else over the simulator's 0.2 m); more get 422 limit-exceeded.",
    )
    max_grid_cells: int = Field(
        default=PlanningLimits.max_grid_cells,
        ge=1,
        description="Most cells of a map at 0.1 m ((width/0.1)*(height/0.1)); a larger map "
        "gets 422 limit-exceeded.",
    )
    max_search_bytes: int = Field(
        default=PlanningLimits.max_search_bytes,
        ge=1 << 20,
        description="Memory budget of each search enumeration [B]; past it, 422 too-complex.",
    )
    plan_deadline_s: float = Field(
        default=PlanningLimits.deadline_s,
        gt=0,
        description="Wall-clock budget of a reference path, checked inside the search [s]; "
        "past it, 422 too-complex.",
    )
    task_timeout_s: float = Field(
        default=30.0,
        gt=0,
        description="A planning or evaluation task still running after this is killed [s] "
        "(422 too-complex, limit task_timeout_s).",
    )
    light_workers: int = Field(
        default=0,
        ge=0,
        description="Processes of the light planning lane per API process (0: one per CPU).",
    )
    heavy_workers: int = Field(
        default=1, ge=1, description="Processes of the heavy lane per API process."
    )
    light_queue: int = Field(
        default=64, ge=0, description="Light tasks accepted beyond the running ones; then 503."
    )
    heavy_queue: int = Field(
        default=8, ge=0, description="Heavy tasks accepted beyond the running ones; then 503."
    )
    heavy_nice: int = Field(
        default=19,
        ge=0,
        le=19,
        description="Scheduling niceness of the heavy lane's processes (light ones go first).",
    )
    max_heavy_per_tenant: int = Field(
        default=4,
        ge=1,
        description="Heavy tasks (running or queued) one tenant may hold; more get 429.",
    )
    warm_lanes: bool = Field(
        default=True,
        description="Start the planning lanes' processes at start-up (else on first use).",
    )
    rate_limit_per_s: float = Field(
        default=1000.0,
        gt=0,
        description="Planning and evaluation requests per second per tenant and API "
        "process (token bucket); more get 429.",
    )
    rate_burst: int = Field(
        default=2000, ge=1, description="Token-bucket depth of the per-tenant rate limit."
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
    cors_allowed_origins: Annotated[list[str], NoDecode] = Field(
        default_factory=list,
        description="Comma-separated origins (https://console.example.org) whose browser "
        "pages may call the API (CORS). Empty: CORS off, only same-origin pages.",
    )
    host: str = Field(default="127.0.0.1", description="Address the API listens on.")
    port: int = Field(default=8000, ge=0, le=65535, description="Port the API listens on.")
    api_workers: int = Field(default=1, ge=1, description="uvicorn worker processes.")
    embedded_redis_maxmemory_mb: int = Field(
        default=1024,
        ge=16,
        description="Embedded mode: memory limit of the private Redis (noeviction: a full "
        "Redis refuses writes with 503 and drops nothing) [MiB].",
    )
    data_dir: str | None = Field(
        default=None,
        description="Embedded mode: directory of the private Redis's append-only file "
        "(default ~/.local/share/tcfpp).",
    )

    @field_validator("api_keys", "cors_allowed_origins", mode="before")
    @classmethod
    def _split(cls, value: object) -> object:
        if isinstance(value, str):
            text = value.strip()
            if text.startswith("["):
                try:
                    value = json.loads(text)
                except ValueError:
                    raise ValueError(
                        "TCFPP_API_KEYS starts with '[' but is not a JSON list of strings"
                    ) from None
                if not isinstance(value, list) or not all(isinstance(k, str) for k in value):
                    raise ValueError("TCFPP_API_KEYS as JSON must be a list of strings")
            else:
                value = text.split(",")
            keys = [k.strip() for k in value if k.strip()]
            for i, k in enumerate(keys):
                if any(c in k for c in _FORBIDDEN_KEY_CHARS):
                    raise ValueError(
                        f"TCFPP_API_KEYS: key {i + 1} contains a bracket or a quote; give "
                        'the keys comma-separated (a,b) or as a JSON list (["a","b"])'
                    )
            return keys
        return value

    def planning_limits(self) -> PlanningLimits:
        """The limits of one planning request (:class:`~services.limits.PlanningLimits`)."""
        return PlanningLimits(
            max_total_vertices=self.max_total_vertices,
            max_cable_nodes=self.max_cable_nodes,
            max_cable_links=self.max_cable_links,
            max_grid_cells=self.max_grid_cells,
            max_search_bytes=self.max_search_bytes,
            deadline_s=self.plan_deadline_s,
        )

    def lanes(self) -> tuple[LaneConfig, LaneConfig]:
        """The light and the heavy lane of each API process."""
        light = self.light_workers or max(1, os.cpu_count() or 1)
        return (
            LaneConfig(light, self.light_queue),
            LaneConfig(self.heavy_workers, self.heavy_queue, nice=self.heavy_nice),
        )

    def exposure_problem(self) -> str | None:
        """Why the API must not start as configured (published without keys), or ``None``."""
        if self.api_keys:
            return None
        addr = self.public_addr or self.host
        try:
            loopback = ipaddress.ip_address(addr).is_loopback
        except ValueError:
            loopback = addr == "localhost"
        if loopback:
            return None
        return (
            f"the API would be reachable on {addr} without authentication; set "
            "TCFPP_API_KEYS, or publish on 127.0.0.1"
        )

    def key_digests(self) -> list[str]:
        """SHA-256 digests of the configured keys (the keys themselves are not kept around)."""
        return [hashlib.sha256(k.get_secret_value().encode()).hexdigest() for k in self.api_keys]
