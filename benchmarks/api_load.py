"""Load on a running job: N clients polling its status and streaming its events.

Starts ``msk serve`` (embedded mode) on a temporary data directory, runs one job
without load and then the same job again while ``--clients`` clients each hold
an event stream open and poll ``GET /jobs/{id}`` every ``--poll`` seconds.
Prints (JSON) the iteration times of both runs (iterations after the first, which
builds the model), the slowdown, the requests made, errors and latencies.

    python benchmarks/api_load.py --clients 50 --poll 1 --iterations 6
    python benchmarks/api_load.py --clients 50 --nice 19   # clients at low priority,
                                                           # as if they were elsewhere

The clients run in this process (asyncio + httpx) on the same machine as the
server, so on a 2-core machine their own CPU use counts in the slowdown.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import httpx

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.api.server import Server, follow


def spec(iterations: int) -> dict[str, Any]:
    return {"name": "load", "nodes": 4, "node_spacing_s": 0.08, "time_limit_s": 0.45,
            "optimizer": {"max_iterations": iterations}}


def iteration_times(client: httpx.Client, job_id: str) -> list[float]:
    items = client.get(f"/jobs/{job_id}/iterations").json()["items"]
    return [float(r["iteration_s"]) for r in items]


async def one_client(url: str, job_id: str, poll_s: float, stats: dict[str, Any],
                     stop: asyncio.Event) -> None:
    async with httpx.AsyncClient(base_url=url, timeout=60.0) as c:
        async def stream() -> None:
            try:
                async with c.stream("GET", f"/jobs/{job_id}/events",
                                    timeout=httpx.Timeout(None)) as r:
                    if r.status_code != 200:
                        stats["errors"].append(f"events {r.status_code}")
                        return
                    async for line in r.aiter_lines():
                        if line.startswith("event: "):
                            stats["events"] += 1
                            if line == "event: end":
                                return
            except httpx.HTTPError as exc:
                stats["errors"].append(f"events {type(exc).__name__}: {exc}")

        task = asyncio.create_task(stream())
        while not stop.is_set():
            t0 = time.perf_counter()
            try:
                r = await c.get(f"/jobs/{job_id}")
                stats["latency"].append(time.perf_counter() - t0)
                if r.status_code != 200:
                    stats["errors"].append(f"status {r.status_code}")
                elif r.json()["status"] not in ("queued", "running"):
                    break
            except httpx.HTTPError as exc:
                stats["errors"].append(f"poll {type(exc).__name__}: {exc}")
            stats["requests"] += 1
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(stop.wait(), poll_s)
        await task


async def load(url: str, job_id: str, clients: int, poll_s: float) -> dict[str, Any]:
    stats: dict[str, Any] = {"requests": 0, "events": 0, "errors": [], "latency": []}
    stop = asyncio.Event()
    await asyncio.gather(*(one_client(url, job_id, poll_s, stats, stop)
                           for _ in range(clients)))
    return stats


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--clients", type=int, default=50)
    p.add_argument("--poll", type=float, default=1.0, help="seconds between status polls")
    p.add_argument("--iterations", type=int, default=6)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 2)
    p.add_argument("--nice", type=int, default=0, help="niceness of the client process")
    args = p.parse_args()
    with tempfile.TemporaryDirectory(prefix="msk-load-") as tmp:
        server = Server(Path(tmp) / "data", threads=args.threads).start()
        try:
            with server.client() as c:
                quiet = c.post("/jobs", json=spec(args.iterations)).json()["id"]
                follow(c, quiet)
                loaded = c.post("/jobs", json=spec(args.iterations)).json()["id"]
                if args.nice:
                    os.nice(args.nice)
                t0 = time.perf_counter()
                stats = asyncio.run(load(server.url, loaded, args.clients, args.poll))
                wall = time.perf_counter() - t0
                a, b = iteration_times(c, quiet)[1:], iteration_times(c, loaded)[1:]
        finally:
            server.stop()
    lat = sorted(stats["latency"]) or [float("nan")]
    out = {
        "clients": args.clients, "poll_s": args.poll, "client_nice": args.nice,
        "iterations_compared": len(b),
        "iteration_s_quiet": round(statistics.mean(a), 3),
        "iteration_s_loaded": round(statistics.mean(b), 3),
        "slowdown_percent": round(100.0 * (statistics.mean(b) / statistics.mean(a) - 1.0), 1),
        "status_requests": stats["requests"], "events_received": stats["events"],
        "requests_per_s": round(stats["requests"] / wall, 1),
        "errors": len(stats["errors"]), "first_errors": stats["errors"][:5],
        "latency_ms_p50": round(1000 * lat[len(lat) // 2], 1),
        "latency_ms_p95": round(1000 * lat[int(0.95 * (len(lat) - 1))], 1),
        "latency_ms_max": round(1000 * lat[-1], 1),
    }
    print(json.dumps(out, indent=1))
    return 0 if not stats["errors"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
