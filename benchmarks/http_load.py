"""HTTP load on ``POST /v1/reference-paths`` over the bundled maps: throughput, p50, p99.

Starts the API (uvicorn, ``--workers`` processes) unless ``--url`` is given, then drives it
from a *separate process* (an asyncio + httpx load generator, so the client does not share
the server's interpreter) in two phases:

1. closed loop: ``--concurrency`` clients (default 20), each sending its next request as
   soon as the previous answer arrives; this measures the throughput the server sustains.
   By Little's law each client's latency there is about concurrency / throughput.
2. open loop: the same clients sending at a fixed total rate (``--rate``, default 50 req/s),
   the latency a client sees at that load;
3. closed loop with ``wrk`` (Debian's ``wrk``; skipped when it is not installed): the same
   20 connections from a load generator written in C, which takes far less of the two
   cores from the server than the Python client does.

Usage::

    .venv/bin/python benchmarks/http_load.py [--workers 2] [--duration 20] [--rate 50]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import multiprocessing as mp
import os
import shutil
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _bodies() -> list[bytes]:
    from tcfpp_core.maps import list_maps, load_map_dict

    return [json.dumps(load_map_dict(m.name)).encode() for m in list_maps()]


def _pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))] if xs else float("nan")


async def _drive(
    url: str, bodies: list[bytes], concurrency: int, duration: float, rate: float | None
) -> dict[str, Any]:
    import httpx

    lat: list[float] = []
    errors: dict[str, int] = {}
    limits = httpx.Limits(max_connections=concurrency, max_keepalive_connections=concurrency)
    headers = {"content-type": "application/json"}
    t_end = time.perf_counter() + duration
    interval = concurrency / rate if rate else 0.0

    async with httpx.AsyncClient(base_url=url, limits=limits, timeout=30.0) as client:

        async def one(i: int) -> None:
            k = i
            next_t = time.perf_counter() + (interval * i / concurrency if rate else 0.0)
            while True:
                if rate:
                    delay = next_t - time.perf_counter()
                    if delay > 0:
                        await asyncio.sleep(delay)
                    next_t += interval
                if time.perf_counter() >= t_end:
                    return
                body = bodies[k % len(bodies)]
                k += concurrency
                t0 = time.perf_counter()
                try:
                    r = await client.post("/v1/reference-paths", content=body, headers=headers)
                    if r.status_code != 200:
                        errors[str(r.status_code)] = errors.get(str(r.status_code), 0) + 1
                except httpx.HTTPError as exc:
                    errors[type(exc).__name__] = errors.get(type(exc).__name__, 0) + 1
                    continue
                lat.append(time.perf_counter() - t0)

        t0 = time.perf_counter()
        await asyncio.gather(*(one(i) for i in range(concurrency)))
        wall = time.perf_counter() - t0
    return {
        "requests": len(lat),
        "errors": errors,
        "wall_s": wall,
        "throughput_rps": len(lat) / wall,
        "p50_ms": 1e3 * _pct(lat, 0.50),
        "p90_ms": 1e3 * _pct(lat, 0.90),
        "p99_ms": 1e3 * _pct(lat, 0.99),
        "mean_ms": 1e3 * statistics.fmean(lat) if lat else float("nan"),
    }


def _load_process(args: tuple[Any, ...], out: Any) -> None:
    url, bodies, concurrency, duration, rate = args
    out.put(asyncio.run(_drive(url, bodies, concurrency, duration, rate)))


def _run_phase(
    url: str, bodies: list[bytes], concurrency: int, duration: float, rate: float | None
) -> dict[str, Any]:
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=_load_process, args=((url, bodies, concurrency, duration, rate), q))
    p.start()
    res: dict[str, Any] = q.get(timeout=duration + 120)
    p.join(30)
    return res


_WRK_SCRIPT = """
local bodies = {%s}
local i = 0
request = function()
  i = i %% #bodies + 1
  return wrk.format("POST", "/v1/reference-paths",
                    {["Content-Type"] = "application/json"}, bodies[i])
end
done = function(summary, latency, requests)
  io.write(string.format(
    'WRK {"requests": %%d, "duration_us": %%d, "p50_us": %%d, "p90_us": %%d, "p99_us": %%d, '
    .. '"status_errors": %%d, "socket_errors": %%d}\\n',
    summary.requests, summary.duration, latency:percentile(50), latency:percentile(90),
    latency:percentile(99), summary.errors.status,
    summary.errors.connect + summary.errors.read + summary.errors.write
      + summary.errors.timeout))
end
"""


def _run_wrk(url: str, bodies: list[bytes], concurrency: int, duration: float) -> dict[str, Any]:
    """Closed loop driven by ``wrk`` (one Lua script cycling the bodies)."""
    import tempfile

    items = ",".join(f"[==[{b.decode()}]==]" for b in bodies)
    with tempfile.NamedTemporaryFile("w", suffix=".lua", delete=False) as fh:
        fh.write(_WRK_SCRIPT % items)
        script = fh.name
    try:
        out = subprocess.run(
            ["wrk", "-t", "2", "-c", str(concurrency), "-d", f"{duration:g}s",
             "--timeout", "30s", "-s", script, url],
            capture_output=True, text=True, check=True, timeout=duration + 60,
        ).stdout  # fmt: skip
    finally:
        os.unlink(script)
    line = next(ln for ln in out.splitlines() if ln.startswith("WRK "))
    w = json.loads(line[4:])
    wall = w["duration_us"] / 1e6
    return {
        "requests": w["requests"],
        "errors": {"status": w["status_errors"], "socket": w["socket_errors"]}
        if w["status_errors"] or w["socket_errors"]
        else {},
        "wall_s": wall,
        "throughput_rps": w["requests"] / wall,
        "p50_ms": w["p50_us"] / 1e3,
        "p90_ms": w["p90_us"] / 1e3,
        "p99_ms": w["p99_us"] / 1e3,
    }


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_server(workers: int) -> tuple[subprocess.Popen[bytes], str]:
    import httpx

    port = _free_port()
    env = dict(os.environ)
    # Reference paths never touch Redis; the app still needs a URL (it connects lazily).
    env.setdefault("TCFPP_REDIS_URL", "redis://127.0.0.1:6379/0")
    proc = subprocess.Popen(
        [sys.executable, "-m", "uvicorn", "--factory", "api.app:create_app",
         "--host", "127.0.0.1", "--port", str(port), "--workers", str(workers),
         "--no-access-log", "--log-level", "warning"],
        cwd=ROOT, env=env,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if httpx.get(url + "/healthz", timeout=1).status_code == 200:
                return proc, url
        except httpx.HTTPError:
            time.sleep(0.2)
    proc.kill()
    raise SystemExit("the API did not start")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", help="an API already running (default: start one)")
    ap.add_argument("--workers", type=int, default=2, help="uvicorn workers (default 2)")
    ap.add_argument("--concurrency", type=int, default=20)
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per phase")
    ap.add_argument("--warmup", type=float, default=3.0, help="seconds of warm-up")
    ap.add_argument("--rate", type=float, default=50.0, help="open-loop total rate [req/s]")
    args = ap.parse_args()

    bodies = _bodies()
    proc = None
    url = args.url
    if url is None:
        proc, url = _start_server(args.workers)
    try:
        _run_phase(url, bodies, args.concurrency, args.warmup, None)
        closed = _run_phase(url, bodies, args.concurrency, args.duration, None)
        opened = _run_phase(url, bodies, args.concurrency, args.duration, args.rate)
        wrk = (
            _run_wrk(url, bodies, args.concurrency, args.duration) if shutil.which("wrk") else None
        )
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait(20)
    print(f"POST /v1/reference-paths, {len(bodies)} bundled maps, "
          f"{args.concurrency} concurrent clients, {args.workers} uvicorn workers, "
          f"{os.cpu_count()} CPUs")  # fmt: skip
    phases = [("closed loop", closed), (f"open loop at {args.rate:g} req/s", opened)]
    if wrk is not None:
        phases.append(("closed loop, wrk", wrk))
    else:
        print("wrk is not installed (apt-get install wrk): its phase was skipped")
    for name, r in phases:
        print(
            f"{name:>24}: {r['requests']:6d} requests in {r['wall_s']:5.1f} s = "
            f"{r['throughput_rps']:6.1f} req/s; p50 {r['p50_ms']:6.1f} ms, "
            f"p90 {r['p90_ms']:6.1f} ms, p99 {r['p99_ms']:6.1f} ms; errors {r['errors'] or 0}"
        )
    print(json.dumps({"closed_loop": closed, "open_loop": opened, "wrk": wrk}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
