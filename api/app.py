"""The FastAPI application factory (``uvicorn --factory api.app:create_app``)."""

from __future__ import annotations

import logging
from collections.abc import AsyncIterator, Iterator
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware
from prometheus_client import CollectorRegistry, Counter, Histogram
from prometheus_client.core import GaugeMetricFamily
from prometheus_client.registry import Collector

from api.deps import get_tenant
from api.errors import install_error_handlers
from api.middleware import BodyLimitMiddleware, MetricsMiddleware
from api.openapi import install_openapi, operation_id, problem_responses
from api.routes import (
    console,
    docs,
    evaluations,
    health,
    maps,
    missions,
    policies,
    reference_paths,
    training_jobs,
)
from api.settings import ApiSettings
from services.compute import ComputePool, RateLimiter
from services.context import ServiceContext
from services.dispatch import Dispatcher
from worker.celery_app import CeleryDispatcher, make_celery

__all__ = ["create_app"]

_log = logging.getLogger(__name__)

_EXPOSED_HEADERS = (
    "Location",
    "Retry-After",
    "Idempotent-Replayed",
    "X-Content-SHA256",
    "ETag",
    "Content-Disposition",
)
"""Response headers a cross-origin page may read (CORS)."""

_LATENCY_BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.075, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0)


class _JobsCollector(Collector):
    """Jobs by state and queue depth, read from Redis at scrape time."""

    def __init__(self, ctx: ServiceContext, dispatcher: Dispatcher) -> None:
        self.ctx = ctx
        self.dispatcher = dispatcher

    def collect(self) -> Iterator[GaugeMetricFamily]:
        jobs = GaugeMetricFamily(
            "tcfpp_jobs",
            "Training jobs by state (queued/running now; finished states cumulative)",
            labels=["state"],
        )
        depth = GaugeMetricFamily("tcfpp_queue_depth", "Messages waiting in the training queue")
        try:
            for state, n in self.ctx.jobs.count_by_state().items():
                jobs.add_metric([state], n)
            depth.add_metric([], self.dispatcher.queue_depth())
        except Exception:
            _log.warning("metrics: redis unavailable", exc_info=True)
        yield jobs
        yield depth


class _ComputeCollector(Collector):
    """Planning tasks running or queued per lane, read at scrape time."""

    def __init__(self, compute: ComputePool) -> None:
        self.compute = compute

    def collect(self) -> Iterator[GaugeMetricFamily]:
        g = GaugeMetricFamily(
            "tcfpp_compute_in_flight", "Planning tasks running or queued, by lane", labels=["lane"]
        )
        for lane in ("light", "heavy"):
            g.add_metric([lane], self.compute.in_flight(lane))
        yield g


def create_app(settings: ApiSettings | None = None) -> FastAPI:
    """Build the API for ``settings`` (default: from the ``TCFPP_*`` environment)."""
    settings = settings or ApiSettings()
    exposure = settings.exposure_problem()
    if exposure is not None:
        raise RuntimeError(exposure)
    ctx = ServiceContext.from_settings(settings)
    # The one place the API names the Celery implementation; everything else sees the
    # Dispatcher protocol (app.state.dispatcher, the Dispatch dependency).
    dispatcher: Dispatcher = CeleryDispatcher(make_celery(settings), ctx.redis)
    light, heavy = settings.lanes()
    compute = ComputePool(
        light=light,
        heavy=heavy,
        task_timeout_s=settings.task_timeout_s,
        max_heavy_per_tenant=settings.max_heavy_per_tenant,
    )

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        yield
        compute.close()

    app = FastAPI(
        lifespan=lifespan,
        title="TCFPP planning service",
        version="1.0.0",
        description="Tangle- and contact-free path planning for tethered mobile robots: "
        "reference paths, path evaluation, DQN training jobs, trained policies and missions.",
        docs_url=None,
        redoc_url=None,
        generate_unique_id_function=operation_id,
    )
    app.state.settings = settings
    app.state.ctx = ctx
    app.state.dispatcher = dispatcher
    app.state.key_digests = settings.key_digests()
    app.state.compute = compute
    app.state.rate_limiter = RateLimiter(settings.rate_limit_per_s, settings.rate_burst)
    registry = CollectorRegistry()
    requests = Counter(
        "tcfpp_http_requests",
        "HTTP requests by method, route template and status",
        ["method", "route", "status"],
        registry=registry,
    )
    latency = Histogram(
        "tcfpp_http_request_duration_seconds",
        "HTTP request latency by method and route template",
        ["method", "route"],
        buckets=_LATENCY_BUCKETS,
        registry=registry,
    )
    registry.register(_JobsCollector(ctx, dispatcher))
    registry.register(_ComputeCollector(compute))
    app.state.registry = registry

    install_error_handlers(app)
    auth = [Depends(get_tenant)]
    for module in (maps, reference_paths, evaluations, training_jobs, policies, missions):
        app.include_router(module.router, dependencies=auth, responses=problem_responses())
    app.include_router(health.router)
    app.include_router(console.router)
    app.mount("/console", console.static_files(), name="console")
    docs.install_docs(app)
    install_openapi(app, allow_yen=settings.allow_yen)
    # Outermost first: metrics see every answer, including a 413 from the body limit.
    app.add_middleware(
        BodyLimitMiddleware,
        max_bytes=settings.max_body_bytes,
        per_path={"/v1/maps": settings.max_map_bytes},
    )
    app.add_middleware(MetricsMiddleware, requests=requests, latency=latency)
    if settings.cors_allowed_origins:
        # outermost: a preflight is answered before auth, limits or metrics see it
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_allowed_origins,
            allow_methods=["GET", "POST", "DELETE"],
            allow_headers=["Authorization", "Content-Type", "Accept", "Idempotency-Key"],
            expose_headers=list(_EXPOSED_HEADERS),
            max_age=600,
        )
    return app
