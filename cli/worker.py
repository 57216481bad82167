"""``tcfpp worker``: run a Celery training worker against ``TCFPP_REDIS_URL``."""

from __future__ import annotations

import argparse
import os


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``tcfpp worker``."""
    parser.add_argument(
        "--concurrency", type=int, default=None, help="training processes (TCFPP_CONCURRENCY)"
    )
    parser.add_argument("--loglevel", default="info", help="celery log level (default info)")


def run(args: argparse.Namespace) -> int:
    """Start the worker; returns when it shuts down (SIGTERM: warm shutdown)."""
    if not os.environ.get("TCFPP_REDIS_URL"):
        from tcfpp_core.exceptions import InvalidOption

        raise InvalidOption(
            "set TCFPP_REDIS_URL to the Redis the API uses (redis://host:6379/0)",
            "TCFPP_REDIS_URL",
        )
    # One BLAS/OpenMP thread per process, fixed before numpy or torch is imported.
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if args.concurrency is not None:
        os.environ["TCFPP_CONCURRENCY"] = str(args.concurrency)
    from worker.tasks import app, settings

    app.worker_main(
        [
            "worker",
            "--pool=prefork",
            f"--concurrency={settings.concurrency}",
            f"--queues={settings.queue}",
            f"--hostname=tcfpp-{os.getpid()}@%h",
            "--without-gossip",
            "--without-mingle",
            f"--loglevel={args.loglevel}",
        ]
    )
    return 0
