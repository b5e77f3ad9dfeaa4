"""The 3D replay frames the whole jump: the head stays inside the canvas at every frame,
in the Side, Front and 3/4 views, measured in the rendered pixels.

The head is the HAT segment's sphere. For each frame the replay is drawn twice, with and
without the head (``#replay-stage``'s ``mskReplay`` probe), and the pixels that differ are
the head's. A head cut by the canvas's edge has pixels on the edge.
"""

from __future__ import annotations

import statistics
from typing import Any

from tests.web.conftest import Console, Server, new_page, shot

# In the page: every frame of the replay in `view`, drawn with and without the head; the
# pixels (of the WebGL canvas's kept drawing buffer) that differ by more than 12 in
# R + G + B, their count and bounding box.
HEAD_PIXELS = """async (view) => {
  const stage = document.querySelector('#replay-stage');
  const probe = stage.mskReplay;
  const canvas = stage.querySelector('canvas');
  document.querySelector(`#view-${view}`).click();
  const W = canvas.width, H = canvas.height;
  const copy = document.createElement('canvas');
  copy.width = W; copy.height = H;
  const ctx = copy.getContext('2d', { willReadFrequently: true });
  const grab = () => { ctx.clearRect(0, 0, W, H); ctx.drawImage(canvas, 0, 0);
    return ctx.getImageData(0, 0, W, H).data; };
  const frames = [];
  for (let i = 0; i < probe.frames; i += 1) {
    probe.setHeadVisible(true);
    probe.showFrame(i);
    const a = grab();
    probe.setHeadVisible(false);
    const b = grab();
    let n = 0, x0 = W, y0 = H, x1 = -1, y1 = -1;
    for (let p = 0; p < a.length; p += 4) {
      const d = Math.abs(a[p] - b[p]) + Math.abs(a[p + 1] - b[p + 1])
        + Math.abs(a[p + 2] - b[p + 2]);
      if (d > 12) {
        const k = p / 4, x = k % W, y = (k - x) / W;
        n += 1;
        x0 = Math.min(x0, x); x1 = Math.max(x1, x);
        y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      }
    }
    frames.push({ i, t: Number(stage.dataset.time), n, box: [x0, y0, x1, y1] });
  }
  probe.setHeadVisible(true);
  return { W, H, frames };
}"""


def head_frames(page: Any, view: str) -> dict[str, Any]:
    out: dict[str, Any] = page.evaluate(HEAD_PIXELS, view)
    return out


def assert_head_inside(measured: dict[str, Any], where: str) -> int:
    """The head is drawn, whole, off the canvas's edges at every frame; returns the
    smallest margin (px) to an edge."""
    W, H, frames = measured["W"], measured["H"], measured["frames"]
    assert len(frames) > 20, (where, len(frames))
    typical = statistics.median(f["n"] for f in frames)
    assert typical > 100, (where, "the head is hardly drawn", typical)
    margins = []
    for f in frames:
        x0, y0, x1, y1 = f["box"]
        # fewer pixels than usual: cut off (or hidden); on the edge: cut off
        assert f["n"] > 0.5 * typical, (where, "head partly missing", f, typical)
        margin = min(x0, y0, W - 1 - x1, H - 1 - y1)
        assert margin >= 1, (where, "head on the canvas's edge", f, (W, H))
        margins.append(margin)
    return min(margins)


def open_replay(page: Any, server: Server, job_id: str) -> None:
    page.goto(f"{server.url}/#/jobs/{job_id}/replay")
    page.locator("#replay-stage canvas").wait_for(timeout=60_000)
    page.wait_for_function("() => document.querySelector('#replay-stage').mskReplay")


def test_the_head_stays_in_the_canvas_at_every_frame_in_every_view(server: Server,
                                                                    page: Any) -> None:
    job_id = server.finished("form")
    open_replay(page, server, job_id)
    for view in ("side", "front", "iso"):
        measured = head_frames(page, view)
        margin = assert_head_inside(measured, view)
        print(f"\n{view}: {len(measured['frames'])} frames on {measured['W']}x{measured['H']} px,"
              f" head at least {margin} px inside the edges")
        page.locator("#replay-stage").evaluate(
            "el => el.mskReplay.showFrame(Math.round(0.6 * el.mskReplay.frames))")
        shot(page.locator("#replay-stage canvas"), f"11-replay-framed-{view}")


def test_the_head_stays_in_a_phones_canvas(server: Server, browser: Any,
                                           console: Console) -> None:
    """A tall, narrow canvas: the views fit the jump's width as well as its height."""
    job_id = server.finished("form")
    page = new_page(browser, console, 390, 844)
    try:
        open_replay(page, server, job_id)
        for view in ("side", "iso"):
            assert_head_inside(head_frames(page, view), f"phone {view}")
    finally:
        page.context.close()
    assert not console.unexpected(), console.unexpected()


def test_an_orbit_is_kept_when_the_canvas_resizes(server: Server, page: Any) -> None:
    """After the user's own orbit a resize keeps the user's view; a preset view is framed
    again for the new size."""
    job_id = server.finished("form")
    open_replay(page, server, job_id)
    canvas = page.locator("#replay-stage canvas")
    box = canvas.bounding_box()
    assert box is not None
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2 + 150, box["y"] + box["height"] / 2, steps=5)
    page.mouse.up()
    page.wait_for_timeout(200)
    orbited = canvas.screenshot()
    page.set_viewport_size({"width": 1300, "height": 768})
    page.wait_for_timeout(400)
    page.set_viewport_size({"width": 1366, "height": 768})
    page.wait_for_timeout(400)
    assert canvas.screenshot() == orbited
    page.locator("#view-side").click()
    assert_head_inside(head_frames(page, "side"), "side after an orbit")
