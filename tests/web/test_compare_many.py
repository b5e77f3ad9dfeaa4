"""Comparing N finished jobs: on the Results tab (`?vs=ID2,ID3`) and through compare.js,
the module a study page calls."""

from __future__ import annotations

import re
from typing import Any

from tests.web.conftest import Console, Server, has_colour, shot

SLOW_RISE = {"model": {"tau_rise_s": 0.06},  # and an inactive constraint, to be shown
             "constraints": [{"quantity": "peak_vgrf_n", "upper": 10000.0}]}
MID_RISE = {"model": {"tau_rise_s": 0.04}}
DARK, ORANGE, BLUE = (29, 35, 48), (224, 123, 0), (47, 111, 179)


def three_jobs(server: Server) -> list[str]:
    return [server.finished("form"), server.finished("slow-rise", **SLOW_RISE),
            server.finished("mid-rise", **MID_RISE)]


def test_compare_three_jobs_on_the_results_tab(server: Server, page: Any) -> None:
    me, slow, mid = three_jobs(server)
    page.goto(f"{server.url}/#/jobs/{me}/results?vs={slow}")
    page.locator("#compare-chips .chip").first.wait_for(timeout=60_000)
    page.locator('[data-plot="grf-vertical"] canvas').first.wait_for()
    page.locator("#compare-select").select_option(mid)  # add a third
    page.wait_for_url(re.compile(rf"vs={slow},{mid}"))
    page.locator(f"#measures-table tr[data-job='{mid}']").wait_for()
    assert page.locator("#compare-legend [data-run]").count() == 3
    plot = page.locator('[data-plot="grf-vertical"]')
    plot.locator("canvas").first.wait_for()
    assert plot.locator(".u-legend .u-series").count() == 4  # time and three jobs
    png = plot.locator("canvas").first.screenshot()
    for colour in (DARK, ORANGE, BLUE):
        assert has_colour(png, colour, tol=30), colour
    # the table of key measures holds each job's own numbers
    for job_id in (me, slow, mid):
        summary = server.api("GET", f"/jobs/{job_id}/result")["summary"]
        row = page.locator(f"#measures-table tr[data-job='{job_id}']").inner_text()
        assert f"{summary['jump_height_m']:.3f}" in row, (job_id, row)
        assert f"{summary['liftoff_time_s']:.3f}" in row, (job_id, row)
    headers = page.locator("#comparison-table th", has_text="Compared")
    assert headers.count() == 2
    shot(page, "13-compare-three", full_page=True)
    # remove the first compared job: the other stays
    page.locator(f"#compare-chips .chip[data-job='{slow}'] button").click()
    page.wait_for_url(re.compile(rf"vs={mid}$"))
    # the Results tab renders again: wait for the new legend and table, not the old ones
    page.wait_for_function(
        """(slow) => document.querySelectorAll('#compare-legend [data-run]').length === 2
              && !document.querySelector(`#measures-table tr[data-job='${slow}']`)
              && document.querySelectorAll('#measures-table tbody tr').length === 2""",
        arg=slow)
    assert page.locator("#compare-legend [data-run]").count() == 2
    assert page.locator(f"#measures-table tr[data-job='{slow}']").count() == 0


# In the page: compare.js on its own, as the study page uses it, into a fresh container.
STANDALONE = """async (ids) => {
  const { loadRuns } = await import('/static/runs.js');
  const { renderComparison } = await import('/static/compare.js');
  const box = document.createElement('div');
  document.querySelector('#view').replaceChildren(box);
  const { runs, errors } = await loadRuns([...ids, 'nosuchjob']);
  const handle = await renderComparison(box, runs, { columns: [
    { label: 'rise (s)', value: (r) => r.job.spec.model.tau_rise_s }] });
  const seen = {
    errors: errors.map((e) => e.id),
    rows: [...box.querySelectorAll('#measures-table tbody tr')].map((r) => r.innerText),
    legend: box.querySelectorAll('#compare-legend [data-run]').length,
    fig9: box.querySelectorAll('#fig9 .plot').length,
    series: box.querySelectorAll('[data-plot="com-height"] .u-legend .u-series').length,
    plots: handle.plots.length,
  };
  handle.destroy();
  seen.left = box.children.length;
  return seen;
}"""


def test_compare_module_renders_n_jobs_into_any_container(server: Server, page: Any,
                                                          console: Console) -> None:
    console.allowed.append("(at /jobs/nosuchjob")  # the browser logs the 404s itself
    ids = three_jobs(server)
    page.goto(f"{server.url}/#/")
    page.locator("#jobs-table").wait_for()
    seen = page.evaluate(STANDALONE, ids)
    assert seen["errors"] == ["nosuchjob"]
    assert seen["legend"] == 3 and seen["fig9"] == 27 and seen["series"] == 4
    assert [r.split("\t")[1].strip() for r in seen["rows"]] == ["0.022", "0.06", "0.04"]
    assert seen["plots"] > 27 + 5
    assert seen["left"] == 0  # destroy() removed what it drew
