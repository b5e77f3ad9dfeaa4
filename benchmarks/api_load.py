"""Load on a running job: N clients polling its status and streaming its events.

Starts ``msk serve`` (embedded mode) on a temporary data directory and runs one job
whose iterations alternate between quiet and loaded windows (``--window`` iterations
each, ``--rounds`` of both; the first iteration, which builds the model, is left out).
All ``--clients`` clients hold an event stream open throughout; in loaded windows each
also polls ``GET /jobs/{id}`` every ``--poll`` seconds. Alternating inside one job
compares like with like on a noisy machine. Prints (JSON) the mean iteration time of
each kind of window, the slowdown, the requests made, errors and latencies.

    python benchmarks/api_load.py --clients 50 --poll 1

The clients run in this process (asyncio + httpx) on the same machine as the server,
so on a 2-core machine their own CPU use counts in the slowdown.
"""

from __future__ import annotations

import argparse
import asyncio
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
from tests.api.server import Server


def spec(iterations: int) -> dict[str, Any]:
    return {"name": "load", "nodes": 4, "node_spacing_s": 0.08, "time_limit_s": 0.45,
            "optimizer": {"max_iterations": iterations, "gtol": 1e-12, "ftol": 1e-12,
                          "xtol": 1e-12}}


def loaded_iteration(i: int, window: int) -> bool:
    """Whether iteration ``i`` (>= 2) runs under polling load."""
    return i >= 2 and ((i - 2) // window) % 2 == 1


class Load:
    def __init__(self) -> None:
        self.on = asyncio.Event()
        self.done = asyncio.Event()
        self.requests = 0
        self.events = 0
        self.errors: list[str] = []
        self.latency: list[float] = []


async def client(url: str, job_id: str, poll_s: float, load: Load, offset: float) -> None:
    async with httpx.AsyncClient(base_url=url, timeout=60.0) as c:
        async def stream() -> None:
            try:
                async with c.stream("GET", f"/jobs/{job_id}/events",
                                    timeout=httpx.Timeout(None)) as r:
                    if r.status_code != 200:
                        load.errors.append(f"events {r.status_code}")
                        return
                    async for line in r.aiter_lines():
                        if line.startswith("event: "):
                            load.events += 1
            except httpx.HTTPError as exc:
                load.errors.append(f"events {type(exc).__name__}: {exc}")

        task = asyncio.create_task(stream())
        await asyncio.sleep(offset)
        while not load.done.is_set():
            if not load.on.is_set():
                await asyncio.sleep(0.05)
                continue
            t0 = time.perf_counter()
            try:
                r = await c.get(f"/jobs/{job_id}")
                load.latency.append(time.perf_counter() - t0)
                if r.status_code != 200:
                    load.errors.append(f"status {r.status_code}")
            except httpx.HTTPError as exc:
                load.errors.append(f"poll {type(exc).__name__}: {exc}")
            load.requests += 1
            await asyncio.sleep(max(0.0, poll_s - (time.perf_counter() - t0)))
        await task


async def controller(url: str, job_id: str, window: int, load: Load) -> None:
    """Switch the polling on for the loaded windows, following the job's own events."""
    async with httpx.AsyncClient(base_url=url, timeout=None) as c, \
            c.stream("GET", f"/jobs/{job_id}/events") as r:
        event = ""
        async for line in r.aiter_lines():
            if line.startswith("event: "):
                event = line[7:]
            elif line.startswith("data: ") and event == "iteration":
                nxt = json.loads(line[6:])["iteration"] + 1
                if loaded_iteration(nxt, window):
                    load.on.set()
                else:
                    load.on.clear()
            elif line.startswith("data: ") and event == "end":
                break
    load.on.clear()
    load.done.set()


async def run_load(url: str, job_id: str, args: argparse.Namespace) -> Load:
    load = Load()
    await asyncio.gather(controller(url, job_id, args.window, load),
                         *(client(url, job_id, args.poll, load, args.poll * k / args.clients)
                           for k in range(args.clients)))
    return load


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--clients", type=int, default=50)
    p.add_argument("--poll", type=float, default=1.0, help="seconds between status polls")
    p.add_argument("--window", type=int, default=2, help="iterations per window")
    p.add_argument("--rounds", type=int, default=3, help="quiet + loaded window pairs")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 2)
    args = p.parse_args()
    iterations = 1 + 2 * args.window * args.rounds
    with tempfile.TemporaryDirectory(prefix="msk-load-") as tmp:
        server = Server(Path(tmp) / "data", threads=args.threads,
                        env={"MSK_EVENTS_POLL_S": "0.1"}).start()
        try:
            with server.client() as c:
                job_id = c.post("/jobs", json=spec(iterations)).json()["id"]
                t0 = time.perf_counter()
                load = asyncio.run(run_load(server.url, job_id, args))
                wall = time.perf_counter() - t0
                items = c.get(f"/jobs/{job_id}/iterations").json()["items"]
                status = c.get(f"/jobs/{job_id}").json()["status"]
        finally:
            server.stop()
    quiet = [r["iteration_s"] for r in items
             if r["iteration"] >= 2 and not loaded_iteration(r["iteration"], args.window)]
    loaded = [r["iteration_s"] for r in items if loaded_iteration(r["iteration"], args.window)]
    lat = sorted(load.latency) or [float("nan")]
    out = {
        "clients": args.clients, "poll_s": args.poll, "job_status": status,
        "iterations_quiet": len(quiet), "iterations_loaded": len(loaded),
        "iteration_s_quiet": round(statistics.mean(quiet), 3),
        "iteration_s_loaded": round(statistics.mean(loaded), 3),
        "slowdown_percent": round(100.0 * (statistics.mean(loaded) / statistics.mean(quiet)
                                           - 1.0), 1),
        "status_requests": load.requests, "events_received": load.events,
        "requests_per_s_while_loaded": round(load.requests / max(sum(loaded), 1e-9), 1),
        "wall_s": round(wall, 1),
        "errors": len(load.errors), "first_errors": load.errors[:5],
        "latency_ms_p50": round(1000 * lat[len(lat) // 2], 1),
        "latency_ms_p95": round(1000 * lat[int(0.95 * (len(lat) - 1))], 1),
        "latency_ms_max": round(1000 * lat[-1], 1),
    }
    print(json.dumps(out, indent=1))
    return 0 if not load.errors else 1


if __name__ == "__main__":
    raise SystemExit(main())
