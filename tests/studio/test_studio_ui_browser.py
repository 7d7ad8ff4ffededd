"""The studio's tabbed panel in a real browser: the default scene not covered by the panel (the
docs' screenshot), the Help tab, and the Display switch changing one browser's view only."""

from __future__ import annotations

import time

import pytest
from helpers.studio_browser import (
    ARTIFACTS,
    figure_pixels,
    framed_camera,
    open_sessions,
)
from helpers.waiting import wait_for

pytest.importorskip("viser")


def test_tabs_help_and_a_display_of_ones_own(browser, studio):
    (ctx1, page1, s1), (ctx2, page2, s2) = open_sessions(browser, studio, cheap=(False, True))
    try:
        for role, name in (("tab", "Pose"), ("tab", "Help"), ("combobox", "Mode")):
            page1.get_by_role(role, name=name).first.wait_for(timeout=30000)
        figures = list(studio.state.figures())
        for s in (s1, s2):
            framed_camera(s.client)
        try:  # viser's "software WebGL" notice, over the scene's corner
            page1.locator(".mantine-Notification-closeButton").first.click(timeout=5000)
        except Exception:  # no notice shown: nothing to close
            pass
        time.sleep(1.0)
        ARTIFACTS.mkdir(exist_ok=True)
        shots = {}
        for key, page in (("1", page1), ("2", page2)):
            shots[key] = ARTIFACTS / f"tabs_default_{key}.png"
            page.screenshot(path=str(shots[key]))
        before = {k: [figure_pixels(shots[k], s.client, f) for f in figures]
                  for k, s in (("1", s1), ("2", s2))}
        assert min(before["1"]) > 200, before  # every figure drawn, none behind the panel

        page1.get_by_role("tab", name="Help").click(no_wait_after=True)
        page1.get_by_text("orbit the camera").first.wait_for(timeout=30000)  # the help text
        s1.set_display("skeleton")  # what View -> Display -> skeleton calls (test_studio_panel)
        wait_for(lambda: s1.view.display == "skeleton", what="user 1's skeleton display")
        time.sleep(2.0)
        for key, page in (("1", page1), ("2", page2)):
            page.screenshot(path=str(ARTIFACTS / f"tabs_skeleton_{key}.png"))
        after1 = [figure_pixels(ARTIFACTS / "tabs_skeleton_1.png", s1.client, f)
                  for f in figures]
        after2 = [figure_pixels(ARTIFACTS / "tabs_skeleton_2.png", s2.client, f)
                  for f in figures]
        # user 1 sees sticks (far fewer figure-coloured pixels), user 2 still sees bodies
        assert all(a < 0.6 * b for a, b in zip(after1, before["1"], strict=True)), (
            after1, before["1"])
        assert all(a > 0.8 * b for a, b in zip(after2, before["2"], strict=True)), (
            after2, before["2"])
        assert s2.view.display == "body" and s2.display_dd.value == "body"
    finally:
        ctx1.close()
        ctx2.close()
