"""HTTP load on ``POST /v1/reference-paths`` (``dots-1`` by default): throughput, p50, p99.

Starts the default ``tcfpp serve`` (API only, on the Redis of ``TCFPP_REDIS_URL``,
default ``redis://127.0.0.1:6379/0``; ``--workers`` uvicorn processes if given) unless
``--url`` is given, then drives it from *separate processes* (an asyncio + httpx load
generator, so the client does not share the server's interpreter) in these phases:

1. closed loop: ``--concurrency`` clients (default 20), each sending its next request as
   soon as the previous answer arrives; this measures the throughput the server sustains.
   By Little's law each client's latency there is about concurrency / throughput.
2. open loop: the same clients sending at a fixed total rate (``--rate``, default 50 req/s),
   the latency a client sees at that load;
3. closed loop with ``wrk`` (Debian's ``wrk``; skipped when it is not installed): the same
   20 connections from a load generator written in C, which takes far less of the two
   cores from the server than the Python client does.

With ``--isolation`` the phases are instead: the open-loop light load alone, then the same
load while ``--heavy-clients`` clients (default 4) each send one heavy request after
another (200 squares on a 64 x 34 m map, a new map each time, so no cache helps; a
rejected one waits its ``Retry-After``, at most 1 s); it prints the light requests' p50
and p99 in both and their ratio, and what the heavy requests got.

Usage::

    .venv/bin/python benchmarks/http_load.py [--workers 2] [--duration 20] [--rate 50]
    .venv/bin/python benchmarks/http_load.py --isolation [--rate 100] [--duration 20]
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


def _bodies(name: str) -> list[bytes]:
    from tcfpp_core.maps import list_maps, load_map_dict

    names = [m.name for m in list_maps()] if name == "all" else [name]
    return [json.dumps(load_map_dict(n)).encode() for n in names]


async def _heavy(url: str, clients: int, duration: float) -> dict[str, Any]:
    import httpx

    sys.path.insert(0, str(ROOT))
    from tools.attacks import many_squares

    statuses: dict[str, int] = {}
    lat: list[float] = []
    t_end = time.perf_counter() + duration
    async with httpx.AsyncClient(base_url=url, timeout=120.0) as client:

        async def one(i: int) -> None:
            seed = 1000 + i
            while time.perf_counter() < t_end:
                body = json.dumps(many_squares(200, seed=seed)).encode()
                seed += clients
                t0 = time.perf_counter()
                try:
                    r = await client.post(
                        "/v1/reference-paths",
                        content=body,
                        headers={"content-type": "application/json"},
                    )
                except httpx.HTTPError as exc:
                    statuses[type(exc).__name__] = statuses.get(type(exc).__name__, 0) + 1
                    continue
                statuses[str(r.status_code)] = statuses.get(str(r.status_code), 0) + 1
                if r.status_code in (429, 503):
                    await asyncio.sleep(min(1.0, float(r.headers.get("retry-after", 1))))
                else:
                    lat.append(time.perf_counter() - t0)

        await asyncio.gather(*(one(i) for i in range(clients)))
    return {"statuses": statuses, "p50_s": _pct(lat, 0.5), "answered": len(lat)}


def _heavy_process(args: tuple[Any, ...], out: Any) -> None:
    url, clients, duration = args
    out.put(asyncio.run(_heavy(url, clients, duration)))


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


def _start_server(workers: int | None) -> tuple[subprocess.Popen[bytes], str]:
    import httpx

    port = _free_port()
    env = dict(os.environ)
    # Reference paths never touch Redis; the app still needs a URL (it connects lazily).
    env.setdefault("TCFPP_REDIS_URL", "redis://127.0.0.1:6379/0")
    extra = ["--workers", str(workers)] if workers else []
    proc = subprocess.Popen(
        [sys.executable, "-m", "cli.main", "serve", "--host", "127.0.0.1",
         "--port", str(port), *extra],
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


def _line(name: str, r: dict[str, Any]) -> str:
    return (
        f"{name:>32}: {r['requests']:6d} requests in {r['wall_s']:5.1f} s = "
        f"{r['throughput_rps']:6.1f} req/s; p50 {r['p50_ms']:6.1f} ms, "
        f"p90 {r['p90_ms']:6.1f} ms, p99 {r['p99_ms']:6.1f} ms; errors {r['errors'] or 0}"
    )


def _isolation(url: str, bodies: list[bytes], args: argparse.Namespace) -> dict[str, Any]:
    alone = _run_phase(url, bodies, args.concurrency, args.duration, args.rate)
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    heavy = ctx.Process(
        target=_heavy_process, args=((url, args.heavy_clients, args.duration + 4.0), q)
    )
    heavy.start()
    time.sleep(4.0)  # the heavy lane is busy before the light load starts
    loaded = _run_phase(url, bodies, args.concurrency, args.duration, args.rate)
    heavy_res: dict[str, Any] = q.get(timeout=args.duration + 300)
    heavy.join(30)
    print(_line(f"light alone at {args.rate:g} req/s", alone))
    print(_line("light + heavy stream", loaded))
    print(
        f"{'heavy stream':>32}: {args.heavy_clients} clients, answers by status "
        f"{heavy_res['statuses']}, p50 of the answered {heavy_res['p50_s']:.1f} s"
    )
    r50 = loaded["p50_ms"] / alone["p50_ms"]
    r99 = loaded["p99_ms"] / alone["p99_ms"]
    print(f"{'ratio (with heavy / alone)':>32}: p50 {r50:.2f}x, p99 {r99:.2f}x")
    return {"alone": alone, "with_heavy": loaded, "heavy": heavy_res, "p50_ratio": r50,
            "p99_ratio": r99}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", help="an API already running (default: start one)")
    ap.add_argument(
        "--workers", type=int, default=None, help="uvicorn workers (default: tcfpp serve's)"
    )
    ap.add_argument("--map", default="dots-1", help="bundled map to send, or 'all' (cycled)")
    ap.add_argument("--concurrency", type=int, default=20)
    ap.add_argument("--duration", type=float, default=20.0, help="seconds per phase")
    ap.add_argument("--warmup", type=float, default=3.0, help="seconds of warm-up")
    ap.add_argument("--rate", type=float, default=50.0, help="open-loop total rate [req/s]")
    ap.add_argument("--isolation", action="store_true", help="light alone vs + heavy stream")
    ap.add_argument("--heavy-clients", type=int, default=4)
    args = ap.parse_args()

    bodies = _bodies(args.map)
    proc = None
    url = args.url
    if url is None:
        proc, url = _start_server(args.workers)
    print(f"POST /v1/reference-paths, map {args.map}, {args.concurrency} concurrent clients, "
          f"uvicorn workers {args.workers or 'default'}, {os.cpu_count()} CPUs")  # fmt: skip
    try:
        _run_phase(url, bodies, args.concurrency, args.warmup, None)
        if args.isolation:
            print(json.dumps(_isolation(url, bodies, args), indent=2))
            return 0
        closed = _run_phase(url, bodies, args.concurrency, args.duration, None)
        opened = _run_phase(url, bodies, args.concurrency, args.duration, args.rate)
        wrk = (
            _run_wrk(url, bodies, args.concurrency, args.duration) if shutil.which("wrk") else None
        )
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait(20)
    phases = [("closed loop", closed), (f"open loop at {args.rate:g} req/s", opened)]
    if wrk is not None:
        phases.append(("closed loop, wrk", wrk))
    else:
        print("wrk is not installed (apt-get install wrk): its phase was skipped")
    for name, r in phases:
        print(_line(name, r))
    print(json.dumps({"closed_loop": closed, "open_loop": opened, "wrk": wrk}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
