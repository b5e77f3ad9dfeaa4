"""50 concurrent clients on one running job, each streaming its events and polling its
status: every request answers 200, every stream sees every iteration and the end.
(How much the load slows the job is measured, not asserted: benchmarks/api_load.py.)"""

from __future__ import annotations

import asyncio
from pathlib import Path

import httpx

from tests.api.server import Server, tiny_spec

CLIENTS = 50


async def one_client(url: str, job_id: str) -> tuple[list[int], list[int], str]:
    """(iteration ids seen, status codes of the polls, the last event)."""
    seen: list[int] = []
    codes: list[int] = []
    last = ""
    async with httpx.AsyncClient(base_url=url, timeout=60.0) as c:
        async def poll() -> None:
            while last != "end":
                codes.append((await c.get(f"/jobs/{job_id}")).status_code)
                await asyncio.sleep(0.5)

        poller = asyncio.create_task(poll())
        async with c.stream("GET", f"/jobs/{job_id}/events",
                            timeout=httpx.Timeout(180.0)) as r:
            assert r.status_code == 200
            async for line in r.aiter_lines():
                if line.startswith("event: "):
                    last = line[7:]
                elif line.startswith("id: "):
                    seen.append(int(line[4:]))
        await poller
    return seen, codes, last


def test_fifty_clients_follow_a_running_job_without_an_error(tmp_path: Path) -> None:
    server = Server(tmp_path / "data").start()
    try:
        with server.client() as c:
            job_id = c.post("/jobs", json=tiny_spec(3)).json()["id"]

        async def all_clients() -> list[tuple[list[int], list[int], str]]:
            return await asyncio.gather(*(one_client(server.url, job_id)
                                          for _ in range(CLIENTS)))

        results = asyncio.run(all_clients())
        with server.client() as c:
            assert c.get(f"/jobs/{job_id}").json()["status"] == "iteration_limit"
    finally:
        server.stop()
    for seen, codes, last in results:
        assert seen == [1, 2, 3] and last == "end"
        assert codes and set(codes) == {200}
    assert sum(len(codes) for _, codes, _ in results) >= CLIENTS
