"""CPU time per request of the API's most polled routes, in process (ASGI, no network).

Builds the app on a temporary SQLite store with ``--jobs`` jobs (the first with 19
iterations) and no runner, then times ``GET /jobs/{id}`` and ``GET /jobs?limit=50`` with
``time.process_time`` (this process's CPU, so other load on the machine counts less than
in wall time). Prints JSON: milliseconds of CPU per request, the counts, the cores.
Compare two versions by running each in turn on the same machine, alternating:

    PYTHONPATH=... python benchmarks/api_request_cost.py --repeat 3
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

import httpx

from msk_api.app import create_app
from msk_api.settings import ApiSettings
from msk_services.spec import ProblemSpec
from msk_services.sqlstore import SqlJobStore, sqlite_url


async def measure(root: Path, jobs: int, detail_n: int, list_n: int) -> dict[str, float]:
    store = SqlJobStore(sqlite_url(root / "cost.db"))
    ids = [store.submit(ProblemSpec(name=f"j{i}", nodes=4)) for i in range(jobs)]
    for k in range(1, 20):
        store.record_iteration(ids[0], {"iteration": k, "objective": -0.01 * k,
                                        "jump_height_m": 0.1, "iteration_s": 1.0})
    app = create_app(ApiSettings(data_dir=root), store)
    out: dict[str, float] = {}
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=app),
                                 base_url="http://127.0.0.1") as c:
        for _ in range(50):  # warm the caches and the code paths
            await c.get(f"/jobs/{ids[0]}")
        for name, path, n in (("detail", f"/jobs/{ids[0]}", detail_n),
                              ("list50", "/jobs?limit=50", list_n)):
            t0 = time.process_time()
            for _ in range(n):
                r = await c.get(path)
                if r.status_code != 200:
                    raise RuntimeError(f"{path}: {r.status_code} {r.text[:200]}")
            out[name] = 1000.0 * (time.process_time() - t0) / n
    store.close()
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--jobs", type=int, default=50)
    p.add_argument("--detail", type=int, default=3000, help="GET /jobs/{id} requests")
    p.add_argument("--list", type=int, default=200, help="GET /jobs?limit=50 requests")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    runs = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="msk-cost-") as tmp:
            runs.append(asyncio.run(measure(Path(tmp), args.jobs, args.detail, args.list)))
    print(json.dumps({
        "detail_cpu_ms": round(statistics.median(r["detail"] for r in runs), 3),
        "list50_cpu_ms": round(statistics.median(r["list50"] for r in runs), 3),
        "runs": [{k: round(v, 3) for k, v in r.items()} for r in runs],
        "requests": {"detail": args.detail, "list50": args.list}, "jobs": args.jobs,
        "cores": len(os.sched_getaffinity(0)), "load_average_1m": os.getloadavg()[0]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
