"""The studio in a real browser: undo / redo per user with hotkeys and the buttons that say what
they undo, framing beside the panel, the camera kept above the ground, bodies drawn as bodies.
One studio and few page loads for the module (software WebGL on 2 cores is slow)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_browser import (
    ARTIFACTS,
    VIEW,
    newest_session,
    open_page,
    project_to_pixels,
    slider_input,
)
from helpers.waiting import wait_for

from manikin.studio.camera import MIN_HEIGHT, PANEL_PX, scene_points  # noqa: E402

pytest.importorskip("viser")
BVH = Path(__file__).parents[1] / "data" / "bvh"


def in_view_left_of_panel(client, points) -> bool:
    px = np.array([project_to_pixels(client, p) for p in points])
    return bool(px[:, 0].min() >= 0 and px[:, 1].min() >= 0 and px[:, 1].max() <= VIEW["height"]
                and px[:, 0].max() <= VIEW["width"] - PANEL_PX)


def camera_settled(client, points):
    """The camera has been framed (reported back by the browser) so the points are in view."""
    return wait_for(lambda: client.camera.image_width and in_view_left_of_panel(client, points),
                    timeout=30, what="the figures in view, left of the panel")


def undo_button_text(page):
    return page.get_by_role("button", name=re.compile("^(Undo |Nothing to undo)")).inner_text()


def test_undo_redo_per_user_with_hotkeys_and_framing(browser, studio):  # noqa: F811
    ctx, page = open_page(browser, studio.url)
    ctx2, page2 = None, None
    try:
        a = newest_session(studio)
        client = a.client
        # framing at start: every figure in view and not behind the panel
        camera_settled(client, scene_points(studio.state.figures()))
        fig = studio.state.figure("adult")
        sk = fig.skeleton
        elbow = sk.index("l_elbow")
        a.select("adult", elbow)
        box = slider_input(page, a._dof_handles[0])
        box.fill("-40")
        box.press("Enter")
        wait_for(lambda: abs(studio.state.figure("adult").angles[elbow, 0] - math.radians(-40))
                 < 1e-6, what="the typed elbow angle")
        wait_for(lambda: "Undo turn l_elbow of Adult" in undo_button_text(page),
                 what="the undo button naming the step")
        # a second user edits another joint; my undo leaves it
        ctx2, page2 = open_page(browser, studio.url)
        b = newest_session(studio, known={client.client_id})
        knee = sk.index("r_knee")
        b.select("adult", knee)
        box2 = slider_input(page2, b._dof_handles[0])
        box2.fill("30")
        box2.press("Enter")
        wait_for(lambda: studio.state.figure("adult").angles[knee, 0] > 0.1, what="B's knee")
        page.mouse.click(300, 760)  # focus the view (the ground, left of the panel)
        page.keyboard.press("Control+z")
        wait_for(lambda: studio.state.figure("adult").angles[elbow, 0] == 0.0,
                 what="Ctrl+Z undoing the elbow")
        assert studio.state.figure("adult").angles[knee, 0] == pytest.approx(math.radians(30))
        wait_for(lambda: "Nothing to undo" in undo_button_text(page), what="undo emptied")
        page.keyboard.press("Control+Shift+z")
        wait_for(lambda: abs(studio.state.figure("adult").angles[elbow, 0] - math.radians(-40))
                 < 1e-6, what="Ctrl+Shift+Z redoing it")
        # the panel's undo button does the same
        page.get_by_role("button", name="Undo turn l_elbow of Adult").click()
        wait_for(lambda: studio.state.figure("adult").angles[elbow, 0] == 0.0,
                 what="the undo button")
        # mode keys
        page.keyboard.press("g")
        wait_for(lambda: a.mode == "IK drag", what="G: IK drag mode")
        page.keyboard.press("r")
        wait_for(lambda: a.mode == "rings", what="R: rings mode")
        # an imported file is framed with the rest
        a.import_file("walk.bvh", next(BVH.glob("*.bvh")).read_bytes())
        camera_settled(client, scene_points(studio.state.figures()))
        # the camera never goes under the ground: orbit hard downwards with the mouse
        page.mouse.move(300, 300)
        page.mouse.down()
        for y in range(300, 40, -20):
            page.mouse.move(300, y)
        page.mouse.up()
        wait_for(lambda: client.camera.position[1] >= MIN_HEIGHT - 1e-6
                 and client.camera.update_timestamp > 0, what="camera above the ground")
        page.wait_for_timeout(500)
        assert client.camera.position[1] >= MIN_HEIGHT - 1e-6
        page.screenshot(path=str(ARTIFACTS / "studio2_framed.png"))
    finally:
        for c in (ctx, ctx2):
            if c is not None:
                c.close()
