"""Small points of the dashboard: integer iteration ticks, a reference line of the colour
its caption names, a Workers panel that tells the truth after the end, readable Figure 9
ticks, and the statuses read from the API."""

from __future__ import annotations

import itertools
import re
from typing import Any

from tests.web.conftest import Console, Server, has_colour, new_page, shot

GREEN = (46, 125, 79)  # COLORS.green, the standing centre-of-mass height line


def ticks(page: Any, plot: str, axis: str) -> list[str]:
    """The tick labels drawn on `axis` ("x" or "y") of plot `plot` (data-x-ticks)."""
    el = page.locator(f'[data-plot="{plot}"]')
    page.wait_for_function("([p, a]) => document.querySelector(`[data-plot='${p}']`)"
                           "?.dataset[`${a}Ticks`] !== undefined", arg=[plot, axis])
    return str(el.get_attribute(f"data-{axis}-ticks")).split()


def test_iteration_axes_have_integer_ticks(server: Server, page: Any) -> None:
    job_id = server.finished("form")
    page.goto(f"{server.url}/#/jobs/{job_id}/progress")
    page.locator("#iterations-table tr[data-iteration]").first.wait_for()
    page.wait_for_function("Number(document.querySelector('#live-plots').dataset.points) >= 2")
    for plot in ("objective", "jump-height", "step", "time"):
        labels = ticks(page, plot, "x")
        assert labels, plot
        assert all(re.fullmatch(r"-?\d+", t) for t in labels), (plot, labels)


def test_standing_height_line_is_the_colour_its_caption_says(server: Server, page: Any) -> None:
    job_id = server.finished("form")
    page.goto(f"{server.url}/#/jobs/{job_id}/results")
    caption = page.locator("#standing-caption")
    caption.wait_for(timeout=60_000)
    assert "Green dashed line" in caption.inner_text()
    swatch = caption.locator(".swatch")
    assert swatch.evaluate("el => getComputedStyle(el).borderTopColor") == "rgb(46, 125, 79)"
    assert swatch.evaluate("el => getComputedStyle(el).borderTopStyle") == "dashed"
    png = page.locator('[data-plot="com-height"] canvas').first.screenshot()
    assert has_colour(png, GREEN, tol=25, at_least=40), "no green line in the plot"


def test_workers_panel_shows_the_finished_jobs_totals(server: Server, page: Any) -> None:
    job_id = server.finished("form")
    its = server.api("GET", f"/jobs/{job_id}/iterations")["items"]
    sims = sum(int(it["sims"]) for it in its)
    page.goto(f"{server.url}/#/jobs/{job_id}/progress")
    # the totals line follows the iterations as the event stream delivers them
    want = f"{sims} simulations in {len(its)} iterations"
    page.locator("#workers #job-totals", has_text=want).wait_for(timeout=10_000)
    page.locator("#workers .worker").first.wait_for()
    text = page.locator("#workers").inner_text()
    assert "0 done" not in text, text
    shot(page.locator("#workers"), "12-workers-after-the-end")


def assert_fig9_ticks(page: Any) -> None:
    page.locator('[data-plot="fig9-VAS"] canvas').first.wait_for(timeout=60_000)
    names = page.locator("#fig9 .plot").evaluate_all("els => els.map((e) => e.dataset.plot)")
    assert len(names) == 27
    for name in names:
        assert ticks(page, name, "y") == ["0", "0.5", "1"], name
        xs = [float(t) for t in ticks(page, name, "x")]
        assert len(xs) >= 4, (name, xs)
        steps = {round(b - a, 9) for a, b in itertools.pairwise(xs)}
        assert len(steps) == 1, (name, xs)  # evenly spaced


def test_figure9_panels_have_readable_ticks(server: Server, page: Any, browser: Any,
                                            console: Console) -> None:
    job_id = server.finished("form")
    page.goto(f"{server.url}/#/jobs/{job_id}/results")
    assert_fig9_ticks(page)
    phone = new_page(browser, console, 390, 844)  # two narrow panels per row
    try:
        phone.goto(f"{server.url}/#/jobs/{job_id}/results")
        assert_fig9_ticks(phone)
    finally:
        phone.context.close()


def test_statuses_come_from_the_api(server: Server, page: Any) -> None:
    """The dashboard uses the statuses GET /statuses names (msk_services.status)."""
    expected = server.api("GET", "/statuses")
    page.goto(f"{server.url}/#/")
    page.locator("#jobs-table").wait_for()
    assert page.evaluate("document.documentElement.dataset.statuses") == "api"
    options = page.locator("#status-filter option").evaluate_all(
        "els => els.map((e) => e.value).filter(Boolean)")
    assert options == expected["statuses"]
    assert {"queued", "running", "converged", "iteration_limit", "invalid"} <= set(options)


def test_resume_follows_the_resumable_statuses_the_api_names(server: Server,
                                                             page: Any) -> None:
    """With a definition in which iteration_limit cannot resume, a job at its iteration
    limit shows no Resume; the same job shows it under the usual definition.

    The server's answer to GET /statuses is replaced in the browser (Playwright's route)
    so that the test does not depend on the API's own list."""
    job_id = server.finished("form")
    assert server.api("GET", f"/jobs/{job_id}")["status"] == "iteration_limit"
    page.goto(f"{server.url}/#/jobs/{job_id}/progress")
    page.locator("#resume-job").wait_for()
    definition = {"statuses": ["queued", "running", "converged", "stalled", "iteration_limit",
                               "cancelled", "failed", "invalid"],
                  "terminal": ["converged", "stalled", "iteration_limit", "cancelled", "failed",
                               "invalid"],
                  "resumable": ["cancelled", "failed"]}
    page.route("**/statuses", lambda route: route.fulfill(json=definition))
    page.goto(f"{server.url}/?fresh#/jobs/{job_id}/progress")
    page.locator("#delete-job").wait_for()
    assert page.evaluate("document.documentElement.dataset.statuses") == "api"
    assert page.locator("#resume-job").count() == 0
