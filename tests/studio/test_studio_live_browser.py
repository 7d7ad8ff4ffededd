"""Live avatars in real browsers: one Chromium page streams recorded tracker points to the
studio's ``/drive`` websocket from JavaScript (as a WebXR page would: the page's own origin and
the token cookie of its page load), a second Chromium page sees the adult move, and keeps the
screenshot ``docs/img/studio-live.png``."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_browser import (
    ARTIFACTS,
    figure_is_drawn,
    newest_session,
    open_page,
    project_to_pixels,
)
from helpers.waiting import wait_for

from manikin.studio.live import load_tracker_csv  # noqa: E402
from manikin.studio.scene import display_points  # noqa: E402

pytest.importorskip("viser")
WALK = Path(__file__).parents[1] / "data" / "trackers" / "cmu_12_01_walk_trackers.csv"
DOCS_IMG = Path(__file__).parents[2] / "docs" / "img"
SHOWN = 120  # the row kept for the screenshot: mid-stride, arms swinging

#: stream ``messages`` to ``/drive`` at 60 Hz from a Web Worker of the studio's page (the page's
#: own thread is busy drawing with software WebGL; a worker's timers keep their rate), resolve
#: with the error replies
STREAM_JS = """(messages) => new Promise((resolve, reject) => {
  const code = `onmessage = (e) => {
    const messages = e.data.messages, errors = [];
    const ws = new WebSocket("ws://" + e.data.host + "/drive");
    ws.onmessage = (m) => errors.push(JSON.parse(m.data).error);
    ws.onerror = () => postMessage({failed: true});
    ws.onopen = () => {
      let k = 0;
      const timer = setInterval(() => {
        ws.send(JSON.stringify(messages[k]));
        k += 1;
        if (k === messages.length) {
          clearInterval(timer);
          setTimeout(() => postMessage({errors}), 300);
        }
      }, 1000 / 60);
    };
  };`;
  const worker = new Worker(URL.createObjectURL(new Blob([code])));
  worker.onmessage = (e) => e.data.failed ? reject(new Error("/drive failed"))
                                          : resolve(e.data.errors);
  worker.postMessage({messages, host: location.host});
})"""


def messages(rec, rows):
    out = []
    for i in rows:
        tr = {n: {"p": v["p"].tolist(), "q": v["q"].tolist()} for n, v in
              rec.trackers(i).items()}
        out.append({"figure": "adult", "trackers": tr, "t": float(rec.times[i])})
    return out


def crop(png, client, fig):
    from PIL import Image

    img = np.asarray(Image.open(png).convert("L"), dtype=float)
    jp, ep, _ = display_points(fig)
    px = np.array([project_to_pixels(client, p) for p in np.concatenate([jp, ep])])
    x0, y0 = np.maximum(np.floor(px.min(axis=0)).astype(int) - 10, 0)
    x1, y1 = np.ceil(px.max(axis=0)).astype(int) + 10
    return img[y0:y1, x0:x1]


def test_a_second_browser_sees_the_avatar_driven_from_the_first(browser, studio):
    rec = load_tracker_csv(WALK)
    studio.drive("adult", rec.trackers(0), time=-1.0)  # the solver's first call loads its code
    wait_for(lambda: studio.live.solved == 1, timeout=120, what="a first solve")
    studio.state.reset_pose("adult")
    t0 = time.time()
    ctx_a, page_a = open_page(browser, studio.url)
    a = newest_session(studio)
    ctx_b, page_b = open_page(browser, studio.url, cheap=False)
    b = newest_session(studio, known={a.client.client_id})
    try:
        print(f"pages open {time.time() - t0:.1f} s", file=sys.stderr)
        b.select("adult", 0)
        b.frame_selected()  # B looks at the adult, nothing selected (no rings in the picture)
        b.select(None, None)
        wait_for(lambda: b.client.camera.image_width > 0, what="B's camera")
        close = page_b.get_by_role("button", name="Close")  # the software-WebGL notice
        if close.count():
            close.first.click()
        time.sleep(3.0)
        before, again = ARTIFACTS / "live_before.png", ARTIFACTS / "live_before_again.png"
        page_b.screenshot(path=str(before))
        time.sleep(1.0)
        page_b.screenshot(path=str(again))  # what B's picture changes by when nothing moves
        rest = studio.state.figure("adult")
        # A streams two seconds of the walk at 60 Hz from JavaScript, then the kept row
        print(f"streaming {time.time() - t0:.1f} s", file=sys.stderr)
        errors = page_a.evaluate(STREAM_JS, messages(rec, [*range(0, SHOWN, 1), SHOWN]))
        assert errors == []
        print(f"streamed {time.time() - t0:.1f} s", file=sys.stderr)
        wait_for(lambda: (s := studio.live.status("adult")) is not None
                 and s.time == pytest.approx(rec.times[SHOWN]), timeout=120,
                 what="the last streamed message solved")
        # every message arrived; those that came while a solve ran were dropped, not queued
        assert studio.live.received == SHOWN + 2 and studio.live.solved >= 3
        assert studio.live.solved + studio.live.coalesced == SHOWN + 2
        fig = studio.state.figure("adult")
        wp = fig.world_pose.positions
        head = wp[fig.skeleton.index("skullbase")]
        assert np.linalg.norm(head - rec.positions["head"][SHOWN]) < 0.01
        print(f"solved {time.time() - t0:.1f} s", file=sys.stderr)
        time.sleep(4.0)  # software WebGL: let B draw the last pose
        after = DOCS_IMG / "studio-live.png"
        page_b.screenshot(path=str(after))
        # B's picture of the adult changed, far beyond what it changes by on its own
        moved = np.abs(crop(before, b.client, rest) - crop(after, b.client, rest)).mean()
        still = np.abs(crop(before, b.client, rest) - crop(again, b.client, rest)).mean()
        assert moved > 2.0 and moved > 4 * still, (moved, still)
        assert figure_is_drawn(str(after), b.client, fig)
        (ARTIFACTS / "live_stream.json").write_text(json.dumps(
            {"moved": moved, "still": still, "solved": studio.live.solved,
             "coalesced": studio.live.coalesced}))
    finally:
        ctx_a.close()
        ctx_b.close()
