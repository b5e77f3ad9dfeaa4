"""The study page in a real Chromium: a 2-variant study run by the session's server shows
its variants table, each measure against the varied parameter, and both variants
overlaid on the paper's figures with a legend, in their own colours."""

from __future__ import annotations

import time
from typing import Any

from tests.web.conftest import Server, has_colour, shot

TINY: dict[str, Any] = {"name": "tiny", "nodes": 2, "node_spacing_s": 0.15,
                        "time_limit_s": 0.45, "optimizer": {"max_iterations": 1}}


def _finished_study(server: Server) -> dict[str, Any]:
    made = server.api("POST", "/studies", {"name": "web-rise", "base": TINY,
                                           "grid": {"model.tau_rise_s": [0.022, 0.06]}})
    deadline = time.monotonic() + 300
    while True:
        study: dict[str, Any] = server.api("GET", f"/studies/{made['id']}")
        if study["status"] not in ("queued", "running"):
            return study
        assert time.monotonic() < deadline, f"study still {study['status']}; log {server.log}"
        time.sleep(0.5)


def test_the_study_page_compares_every_variant(server: Server, page: Any) -> None:
    study = _finished_study(server)
    assert study["status"] == "finished", study
    page.goto(f"{server.url}/#/studies")
    page.locator("#studies-table a", has_text="web-rise").first.click()
    page.wait_for_url(f"**/#/studies/{study['id']}")
    rows = page.locator("#variants-table tbody tr")
    rows.first.wait_for()
    assert rows.count() == 2
    assert "0.06" in rows.nth(1).inner_text()
    for i in range(2):  # each finished variant's jump in the step limit, a number in cm
        limit = float(rows.nth(i).locator('[data-col="step-limit"]').inner_text())
        assert 0.0 < limit < 100.0
    jump = page.locator('[data-plot="measure-jump-model.tau_rise_s"]')
    jump.locator("canvas").first.wait_for()
    page.locator('[data-plot="measure-liftoff-model.tau_rise_s"] canvas').first.wait_for()
    grf = page.locator('[data-plot="grf-vertical"]')
    grf.locator("canvas").first.wait_for()
    assert grf.locator(".u-legend .u-series").count() == 3  # time, then the two variants
    assert "model.tau_rise_s=0.06" in grf.inner_text()
    png = grf.locator("canvas").first.screenshot()
    assert has_colour(png, (29, 35, 48), tol=30)  # variant 0, dark
    assert has_colour(png, (224, 123, 0), tol=30)  # variant 1, orange
    for name in ("com-height", "fig9-HAMS"):
        page.locator(f'[data-plot="{name}"] canvas').first.wait_for()
    shot(page, "study-page", full_page=True)
    page.locator("#study-delete").wait_for()
