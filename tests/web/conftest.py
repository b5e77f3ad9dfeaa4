"""The dashboard tests: a real ``msk serve`` (embedded mode) and Debian's headless Chromium.

The server runs for the whole session on a free port with its data under a temporary
directory and no ``MSK_API_TOKEN``. Chromium is ``/usr/bin/chromium`` (``make browser``);
without it every test here fails, saying so. Screenshots go to ``test-artifacts/screenshots``.
"""

from __future__ import annotations

import io
import json
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import pytest

from tests.api.server import Server as ServeProcess

ROOT = Path(__file__).resolve().parents[2]
SHOTS = ROOT / "test-artifacts" / "screenshots"
CHROMIUM = Path("/usr/bin/chromium")
TERMINAL = {"converged", "iteration_limit", "cancelled", "failed", "invalid"}

# A job of about ten seconds of compute per iteration on a small machine: the paper's
# full problem (16 nodes, 300 iterations) is far too slow for a test.
QUICK: dict[str, Any] = {"nodes": 4, "node_spacing_s": 0.08, "optimizer": {"max_iterations": 2}}


@dataclass
class Server:
    url: str
    log: Path
    database_url: str = ""
    jobs: dict[str, str] = field(default_factory=dict)
    """Jobs the tests share, by role ("form": submitted from the form, "slow-rise": its
    comparison)."""

    def api(self, method: str, path: str, body: Any = None) -> Any:
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=30) as res:
            return json.loads(res.read() or b"null")

    def submit(self, name: str, **extra: Any) -> str:
        spec: dict[str, Any] = json.loads(json.dumps(QUICK))
        spec["name"] = name
        for key, value in extra.items():
            if isinstance(value, dict):
                spec.setdefault(key, {}).update(value)
            else:
                spec[key] = value
        job: dict[str, Any] = self.api("POST", "/jobs", spec)
        return str(job["id"])

    def wait_finished(self, job_id: str, timeout: float = 150.0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while True:
            job: dict[str, Any] = self.api("GET", f"/jobs/{job_id}")
            if job["status"] in TERMINAL:
                return job
            if time.monotonic() > deadline:
                raise AssertionError(f"job {job_id} still {job['status']} after {timeout} s; "
                                     f"server log: {self.log}")
            time.sleep(0.5)

    def finished(self, role: str, **extra: Any) -> str:
        """The shared job ``role``, finished (submitted here if no test submitted it)."""
        if role not in self.jobs:
            self.jobs[role] = self.submit(f"web-{role}", **extra)
        job = self.wait_finished(self.jobs[role])
        assert job["status"] in {"converged", "iteration_limit"}, job
        return self.jobs[role]


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Server]:
    process = ServeProcess(tmp_path_factory.mktemp("msk-web") / "data").start()
    try:
        yield Server(url=process.url, log=process.log, database_url=process.database_url)
    finally:
        process.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    if not CHROMIUM.exists():
        pytest.fail(f"{CHROMIUM} is missing: run `make browser` (Debian's chromium package); "
                    "the dashboard tests drive a real headless Chromium", pytrace=False)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(
            executable_path=str(CHROMIUM), headless=True,
            # WebGL on the CPU (SwiftShader) for the 3D replay in a headless, GPU-less box
            args=["--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                  "--ignore-gpu-blocklist"])
        try:
            yield b
        finally:
            b.close()


@dataclass
class Console:
    errors: list[str] = field(default_factory=list)
    allowed: list[str] = field(default_factory=list)

    def unexpected(self) -> list[str]:
        return [e for e in self.errors if not any(a in e for a in self.allowed)]


@pytest.fixture()
def console() -> Console:
    return Console()


def new_page(browser: Any, console: Console, width: int = 1366, height: int = 768) -> Any:
    """A fresh context and page (no cache) that records console errors and page errors."""
    ctx = browser.new_context(viewport={"width": width, "height": height})
    page = ctx.new_page()
    page.set_default_timeout(30_000)
    page.on("console", lambda m: console.errors.append(
        f"console.{m.type}: {m.text} (at {urllib.parse.urlsplit(m.location.get('url', '')).path})")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: console.errors.append(f"pageerror: {e}"))
    return page


@pytest.fixture()
def page(browser: Any, console: Console) -> Iterator[Any]:
    p = new_page(browser, console)
    yield p
    p.context.close()
    assert not console.unexpected(), "errors in the browser console:\n" + "\n".join(
        console.unexpected())


def shot(target: Any, name: str, *, full_page: bool = False) -> bytes:
    """Save a screenshot of a page (or element) as test-artifacts/screenshots/<name>.png."""
    SHOTS.mkdir(parents=True, exist_ok=True)
    kwargs: dict[str, Any] = {"path": str(SHOTS / f"{name}.png")}
    if full_page:
        kwargs["full_page"] = True
    data: bytes = target.screenshot(**kwargs)
    return data


def pixel_stats(png: bytes) -> tuple[int, int]:
    """(pixels that differ from the most common colour, distinct colours) of a PNG."""
    from PIL import Image

    im = Image.open(io.BytesIO(png)).convert("RGB")
    colours = im.getcolors(maxcolors=1 << 24) or []
    background = max(colours)[0] if colours else 0
    return im.width * im.height - background, len(colours)


def has_colour(png: bytes, rgb: tuple[int, int, int], tol: int = 40, at_least: int = 20) -> bool:
    """Whether at least ``at_least`` pixels lie within ``tol`` (per channel) of ``rgb``."""
    from PIL import Image

    im = Image.open(io.BytesIO(png)).convert("RGB")
    n = 0
    for count, colour in im.getcolors(maxcolors=1 << 24) or []:
        r, g, b = cast("tuple[int, int, int]", colour)
        if abs(r - rgb[0]) <= tol and abs(g - rgb[1]) <= tol and abs(b - rgb[2]) <= tol:
            n += count
    return n >= at_least
