"""The studio's timeline in a real browser: the chart with the selected joint's curves (read
back from the uPlot chart in the page), which change with the interpolation method; a key
picked, moved and deleted from the panel and each edit undone; onion skins drawn; two loaded
captures playing on their own clocks, and play all / pause all."""

from __future__ import annotations

import colorsys
import io
import math
import re
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_browser import ARTIFACTS, framed_camera, newest_session, open_page
from helpers.studio_figures import family_state
from helpers.waiting import wait_for

from manikin.studio.app import Studio, load_file_figure  # noqa: E402
from manikin.studio.camera import PANEL_PX  # noqa: E402
from manikin.studio.timeline import GHOST_COLORS  # noqa: E402

pytest.importorskip("viser")
BVH = Path(__file__).parents[1] / "data" / "bvh"

READ_CHART = """uuid => {
  const u = window.__viserTestpoints && window.__viserTestpoints.uplots;
  const c = u && u[uuid] && u[uuid].chart;
  if (!c) return null;
  return {labels: c.series.map(s => s.label), data: c.data.map(a => Array.from(a))};
}"""


@pytest.fixture(scope="module")
def studio():
    st = family_state()
    load_file_figure(st, BVH / "cmu_12_01_walk.bvh", x=2.6, name="walk")
    load_file_figure(st, BVH / "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", x=3.8, name="meredith")
    s = Studio(st, port=0).start()
    yield s
    s.stop()


def press(page, label):
    """Click a button. On 2 cores shared with other jobs, software WebGL draws a frame every
    few seconds (worse while captures play), too slow for Playwright's wait for a stable
    position; the panel does not move meanwhile, so the click skips that wait (``force``). It
    is still a real mouse click on the button."""
    page.get_by_role("button", name=label, exact=True).click(force=True, timeout=120000)


def pick(page, label, option):
    page.get_by_role("combobox", name=label).click(force=True, timeout=120000)
    page.get_by_role("option", name=option, exact=True).click(force=True, timeout=120000)


def chart(page, session):
    return page.evaluate(READ_CHART, session.timeline.plot._impl.uuid)


def hue_pixels(png: bytes, rgb, tol_deg: float = 12.0) -> int:
    """Pixels of the 3D view (left of the panel) within ``tol_deg`` of ``rgb``'s hue and
    saturated enough not to be the grey ground."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.float64) / 255.0
    img = img[:, : img.shape[1] - PANEL_PX]
    mx, mn = img.max(axis=2), img.min(axis=2)
    sat = (mx - mn) / np.maximum(mx, 1e-9)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    d = np.maximum(mx - mn, 1e-9)
    h = np.where(mx == r, ((g - b) / d) % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4))
    hue = 60.0 * h
    want = 360.0 * colorsys.rgb_to_hsv(*(c / 255.0 for c in rgb))[0]
    dh = np.abs((hue - want + 180.0) % 360.0 - 180.0)
    return int(np.sum((dh < tol_deg) & (sat > 0.25)))


def test_timeline_chart_keys_onion_skins_and_playback(browser, studio):  # noqa: F811
    ctx, page = open_page(browser, studio.url, cheap=False)
    page.set_default_timeout(120000)  # a loaded machine: seconds per frame
    try:
        session = newest_session(studio)
        cid = session.client.client_id
        st = studio.state
        sk = st.figure("adult").skeleton
        shoulder = sk.index("l_shoulder")
        with st.acting(cid):  # three keys of a raised, bent arm (the panel sets keys too)
            for t, (fx, ab, el) in ((0.0, (0.0, 10.0, -10.0)), (1.0, (-40.0, 60.0, -100.0)),
                                    (2.0, (-10.0, 80.0, -30.0))):
                st.set_time("adult", t)
                st.set_joint_angles("adult", "l_shoulder", np.radians([fx, ab, 0.0]))
                st.set_dof("adult", "l_elbow", 0, math.radians(el))
                st.set_key("adult", t)
        session.select("adult", shoulder)
        framed_camera(session.client)
        session.frame_selected()
        page.get_by_role("tab", name="Animate").click(force=True, timeout=120000)
        wait_for(lambda: (c := chart(page, session)) and "Z (°)" in c["labels"],
                 timeout=60, what="the chart in the page")
        c = chart(page, session)
        assert c["labels"][-3:] == ["keys", "selected key", "now"]
        x = np.array(c["data"][0])
        curve = np.array(c["data"][c["labels"].index("Z (°)")])
        assert np.all(np.diff(x) >= 0) and x[-1] == pytest.approx(2.0)
        for t, want in ((0.0, 10.0), (1.0, 60.0), (2.0, 80.0)):  # through the keys
            assert np.interp(t, x, curve) == pytest.approx(want, abs=0.5)
        slerp_mid = np.interp(0.5, x, curve)
        assert 10.0 < slerp_mid < 60.0
        # another interpolation method: the curve between the keys changes in the page
        page.locator(".uplot-container").evaluate("e => e.scrollIntoView({block: 'start'})")
        pick(page, "Interpolation", "catmull_rom")
        def mid():
            c = chart(page, session)
            return np.interp(0.5, np.array(c["data"][0]), np.array(c["data"][2]))  # Z

        wait_for(lambda: abs(mid() - slerp_mid) > 1.0, what="the catmull_rom curve")

        # pick key 2, type a new time, move it; undo with the button
        pick(page, "Key", "key 2 at 1.00 s")
        wait_for(lambda: session.timeline.selected_key == 1.0 and
                 abs(st.figure("adult").time - 1.0) < 1e-9, what="key 2 picked")
        box = page.locator(f'[id="{session.timeline.key_time._impl.uuid}"]')
        box.fill("1.4")
        box.press("Enter")
        wait_for(lambda: session.timeline.key_time.value == pytest.approx(1.4), what="1.4 typed")
        press(page, "Move key")
        wait_for(lambda: [k.time for k in st.figure("adult").keys] == [0.0, 1.4, 2.0],
                 what="the key moved")
        wait_for(lambda: "selected key" in chart(page, session)["labels"] and 1.4 in
                 chart(page, session)["data"][0], what="the chart's key line at 1.4 s")
        undo = page.get_by_role("button", name=re.compile("^Undo move key 1.00 -> 1.40 s"))
        undo.click()
        wait_for(lambda: [k.time for k in st.figure("adult").keys] == [0.0, 1.0, 2.0],
                 what="the move undone")
        # delete the picked key, then undo (Ctrl+Z, with the focus on the 3D view)
        pick(page, "Key", "key 2 at 1.00 s")
        press(page, "Delete key")
        wait_for(lambda: [k.time for k in st.figure("adult").keys] == [0.0, 2.0],
                 what="the key deleted")
        page.mouse.click(200, 780)
        page.keyboard.press("Control+z")
        wait_for(lambda: [k.time for k in st.figure("adult").keys] == [0.0, 1.0, 2.0],
                 what="the delete undone")

        # onion skins at the neighbouring keys of t = 1.5
        with st.acting(cid):
            st.set_time("adult", 1.5)
        page.locator(".uplot-container").evaluate("e => e.scrollIntoView({block: 'start'})")
        page.wait_for_timeout(3000)
        before = page.screenshot()
        page.get_by_text("Onion skins").click()
        wait_for(lambda: set(studio.onion.nodes) == {("adult", "previous"), ("adult", "next")},
                 what="two ghosts")
        page.wait_for_timeout(4000)  # software WebGL: a few frames a second
        shot = page.screenshot()
        ARTIFACTS.mkdir(exist_ok=True)
        (ARTIFACTS / "studio_timeline.png").write_bytes(shot)
        for which, rgb in GHOST_COLORS.items():
            gained = hue_pixels(shot, rgb) - hue_pixels(before, rgb)
            print(f"onion skin {which}: {gained} more pixels of its hue")
            assert gained > 60, (which, gained)

        # two captures play at once, each on its own clock; play all / pause all
        walk, mer = (next(f.id for f in st.figures() if f.name == n) for n in ("walk", "meredith"))
        session.select(walk, 0)
        press(page, "Play")
        wait_for(lambda: walk in st.playing(), what="walk playing")
        session.select(mer, 0)
        wait_for(lambda: session.timeline.play_btn.label == "Play", what="meredith's button")
        press(page, "Play")
        wait_for(lambda: st.playing() == {walk, mer}, what="both playing")
        f0 = (st.figure(walk).frame, st.figure(mer).frame)
        wait_for(lambda: st.figure(walk).frame > f0[0] + 5 and st.figure(mer).frame > f0[1] + 5,
                 what="both advancing")
        press(page, "Pause")  # meredith, the selected one
        wait_for(lambda: st.playing() == {walk}, what="meredith paused")
        held = st.figure(mer).frame
        w = st.figure(walk).frame
        wait_for(lambda: st.figure(walk).frame > w + 5, what="walk still advancing")
        assert st.figure(mer).frame == held
        press(page, "Pause all")
        wait_for(lambda: not st.playing(), what="all paused")
        st.set_loop("adult", True)  # so that it is still playing when we look
        press(page, "Play all")
        wait_for(lambda: st.playing() == {walk, mer, "adult"}, what="all playing")
        press(page, "Pause all")
        wait_for(lambda: not st.playing(), what="all paused again")
    finally:
        ctx.close()
