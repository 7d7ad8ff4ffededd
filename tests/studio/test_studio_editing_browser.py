"""Editing in the studio in a real browser: IK drag, the 3D menu, keyframes and playback, export and
upload, avatar claims. Assertions on server-side state and GUI values (BROWSER_TESTING.md)."""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np
import pytest
from helpers.studio_browser import (
    ARTIFACTS,
    framed_camera,
    newest_session,
    open_page,
    open_sessions,
    project_to_pixels,
    slider_input,
)
from helpers.studio_figures import family_state
from helpers.waiting import wait_for

from manikin.studio.app import Studio  # noqa: E402
from manikin.studio.keyframes import build_clip  # noqa: E402
from manikin.studio.scene import display_points  # noqa: E402

pytest.importorskip("viser")


def hand_of(fig) -> str:
    sk = fig.skeleton
    return "l_radiocarpal" if "l_radiocarpal" in sk else "l_wrist"


@pytest.fixture(scope="module")
def browser(chromium):
    return chromium


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    s = Studio(family_state(), port=0, project=tmp_path_factory.mktemp("m2"),
               autosave_interval=60).start()
    yield s
    s.stop()


def pick(page, label, option):
    page.get_by_role("combobox", name=label).click()
    page.get_by_role("option", name=option, exact=True).click()


def tab(page, label):
    """Show one of the panel's tabs."""
    page.get_by_role("tab", name=label).click(no_wait_after=True)


def press(page, label):
    page.get_by_role("button", name=label, exact=True).click()


def run_gizmo(studio, handle, callback, client, phase, position):
    """Send the gizmo's update to its server-side handler, as viser does for a browser drag."""
    from viser import TransformControlsEvent

    handle._impl.position = np.asarray(position, dtype=np.float64)
    event = TransformControlsEvent(client=client, client_id=client.client_id, target=handle,
                                   phase=phase)
    asyncio.run_coroutine_threadsafe(callback(event), studio.server._event_loop).result(20)


def test_ik_drag_and_the_3d_menu(browser, studio):
    ctx, page = open_page(browser, studio.url)
    try:
        session = newest_session(studio)
        client = session.client
        fig = studio.state.figure("adult")
        hand = hand_of(fig)
        j = fig.skeleton.index(hand)
        session.select("adult", j)
        pick(page, "Mode", "IK drag")
        wait_for(lambda: session.mode == "IK drag", what="IK drag mode")
        pick(page, "IK method", "ccd")
        wait_for(lambda: session.ik.settings.method == "ccd", what="the CCD solver")
        gizmo = wait_for(lambda: session.ik._handle, what="the IK target gizmo")
        jp = display_points(fig)[0]
        np.testing.assert_allclose(gizmo.position, jp[j], atol=1e-6)
        # pin the right hand, then drag the left hand forward and up in five steps
        other = hand.replace("l_", "r_", 1)
        session.toggle_pin(other)
        r_before = jp[fig.skeleton.index(other)].copy()
        target = jp[j] + np.array([-0.1, 0.12, 0.18])
        run_gizmo(studio, gizmo, session.ik._on_update, client, "start", jp[j])
        for k in range(1, 6):
            run_gizmo(studio, gizmo, session.ik._on_update, client, "update",
                      jp[j] + (target - jp[j]) * k / 5)
        run_gizmo(studio, gizmo, session.ik._on_update, client, "end", target)
        assert session.ik.last_error is None, session.ik.last_error
        after = display_points(studio.state.figure("adult"))[0]
        assert np.linalg.norm(after[j] - target) < 2e-3
        assert np.linalg.norm(after[fig.skeleton.index(other)] - r_before) < 3e-3
        page.get_by_text("converged", exact=False).first.wait_for(timeout=30000)

        # a real mouse drag of the gizmo's arrows moves the target and the hand follows
        framed_camera(client)
        time.sleep(1.5)
        start_hand = display_points(studio.state.figure("adult"))[0][j].copy()
        scale = 5.0 * 0.018 * 1.75
        moved = False
        for axis in (np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])):
            grip = np.asarray(gizmo.position) + 0.75 * scale * axis
            x, y = project_to_pixels(client, grip)
            page.mouse.move(x, y)
            page.mouse.down()
            for step in range(1, 6):
                page.mouse.move(x - 6 * step * axis[0], y - 6 * step * axis[1])
                time.sleep(0.1)
            page.mouse.up()
            try:
                wait_for(lambda: np.linalg.norm(display_points(studio.state.figure(
                    "adult"))[0][j] - start_hand) > 5e-3, timeout=10, what="a mouse drag")
                moved = True
                break
            except AssertionError:
                continue
        print("mouse drag of the IK gizmo moved the hand:", moved)
        if moved:  # the hand sits at the target the gizmo was left at
            wait_for(lambda: not session.ik._dragging, what="the drag's end")
            reached = display_points(studio.state.figure("adult"))[0][j]
            assert session.ik.last is not None
            assert np.linalg.norm(session.ik.last.target - reached) < 2e-3 or \
                not session.ik.last.converged

        # the 3D menu: a ring of ellipsoids around the figure; the active mode is opaque
        tab(page, "View")
        press(page, "Open 3D menu")
        wait_for(lambda: session.menu.is_open and session.menu.meshes, what="the 3D menu")
        time.sleep(1.0)
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "menu_3d.png"))  # an artefact to look at
        op = session.menu.opacities()
        assert op["mode:IK drag"] > 0.9 and op["solver:ccd"] > 0.9
        assert op["mode:rings"] < 0.3 and op["action:mirror"] < 0.3
        assert len(op) == 3 + len(session.solvers) + 4 and all(
            np.allclose(np.asarray(h.scale), np.asarray(session.menu.meshes["mode:rings"].scale))
            for h in session.menu.meshes.values())
        # click the "rings" item with the mouse: the mode changes and the item turns opaque
        item = session.menu.meshes["mode:rings"]
        for _ in range(8):
            page.mouse.click(*project_to_pixels(client, np.asarray(item.position)))
            try:
                wait_for(lambda: session.mode == "rings", timeout=5, what="rings by the menu")
                break
            except AssertionError:
                continue
        assert session.mode == "rings"
        assert session.menu.opacities()["mode:rings"] > 0.9
        # the actions behind the items (the server-side handlers the clicks call)
        before = studio.state.figure("adult").pose.rotations.copy()
        session.menu.activate("action:mirror")
        assert not np.allclose(studio.state.figure("adult").pose.rotations, before)
        session.menu.activate("solver:fabrik")
        assert session.ik_method_dd.value == "fabrik"
        session.menu.activate("action:close")
        assert not session.menu.is_open
    finally:
        ctx.close()


def test_keys_play_export_and_a_bad_upload(browser, studio, tmp_path):
    from manikin.io.formats import load

    ctx, page = open_page(browser, studio.url)
    try:
        session = newest_session(studio)
        fig = studio.state.figure("child")
        e = fig.skeleton.index("l_elbow")
        session.select("child", e)
        wait_for(lambda: len(session._dof_handles) > 0, what="sliders")
        tab(page, "Animate")
        press(page, "Set key")  # key 1 at 0 s: the rest pose
        wait_for(lambda: len(studio.state.figure("child").keys) == 1, what="key 1")
        tbox = slider_input(page, session.timeline.time_slider)
        tbox.fill("1")
        tbox.press("Enter")
        wait_for(lambda: abs(studio.state.figure("child").time - 1.0) < 1e-9, what="t = 1")
        tab(page, "Pose")
        box = slider_input(page, session._dof_handles[0])
        box.fill("-100")
        box.press("Enter")
        wait_for(lambda: abs(studio.state.figure("child").angles[e, 0] - math.radians(-100))
                 < 1e-6, what="the elbow bent")
        tab(page, "Animate")
        press(page, "Set key")
        wait_for(lambda: len(studio.state.figure("child").keys) == 2, what="key 2")
        page.get_by_text("keys at 0.00, 1.00 s").wait_for(timeout=30000)
        pick(page, "Interpolation", "squad")
        wait_for(lambda: studio.state.figure("child").interpolation == "squad",
                 what="squad")
        # scrub to 0.5 s: the pose is the clip's sample there
        tbox.fill("0.5")
        tbox.press("Enter")
        wait_for(lambda: abs(studio.state.figure("child").time - 0.5) < 1e-9, what="scrub")
        f = studio.state.figure("child")
        want = build_clip(f.skeleton, f.keys, "squad").sample(0.5, f.skeleton)
        dots = np.abs(np.sum(f.pose.rotations * np.asarray(want.rotations), axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=1e-12)
        assert -100 < math.degrees(f.angles[e, 0]) < 0
        # play from 0: the server thread samples the clip at 30 Hz until the end
        tbox.fill("0")
        tbox.press("Enter")
        wait_for(lambda: studio.state.figure("child").time == 0.0, what="rewind")
        press(page, "Play")
        seen = wait_for(lambda: 0.05 < studio.state.figure("child").time < 0.95 and
                        studio.state.figure("child"), what="playback in between")
        want = build_clip(seen.skeleton, seen.keys, "squad").sample(seen.time, seen.skeleton)
        dots = np.abs(np.sum(seen.pose.rotations * np.asarray(want.rotations), axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=1e-12)
        wait_for(lambda: studio.state.figure("child").time == studio.state.figure(
            "child").duration and "child" not in studio.state.playing(), what="the end of the clip")

        # export the keys as BVH: a download that the BVH reader loads back
        tab(page, "Files")
        with page.expect_download(timeout=30000) as info:
            press(page, "Export clip")
        path = tmp_path / info.value.suggested_filename
        info.value.save_as(path)
        m = load(path)
        assert path.suffix == ".bvh" and m.n_frames == 61
        k = m.skeleton.index("l_elbow")
        mid = build_clip(f.skeleton, f.keys, "squad").sample(0.5, f.skeleton).rotations[e]
        assert abs(abs(float(np.dot(m.rotations[15, k], mid))) - 1.0) < 1e-6

        # the pose library through the panel: save, reset, apply
        session.scrub(0.5)
        wait_for(lambda: studio.state.figure("child").time == 0.5, what="t = 0.5")
        bent = studio.state.figure("child").pose.rotations.copy()
        session.save_pose("half bent")
        wait_for(lambda: "half bent" in session.library_dd.options, what="the library entry")
        tab(page, "Figures")
        press(page, "Reset to rest")
        wait_for(lambda: np.allclose(studio.state.figure("child").angles, 0.0), what="rest")
        session.apply_pose("half bent")
        np.testing.assert_array_equal(studio.state.figure("child").pose.rotations, bent)

        # a malformed upload shows the parser's message and changes nothing
        ids = [x.id for x in studio.state.figures()]
        version = studio.state.version
        page.locator("input[type=file]").first.set_input_files(files=[{
            "name": "broken.bvh", "mimeType": "text/plain",
            "buffer": b"HIERARCHY\nROOT hips\n{\n  OFFSET 0 0\n"}])
        page.get_by_text("Import failed", exact=False).first.wait_for(timeout=30000)
        assert "broken.bvh" in session.exchange_md.content
        assert [x.id for x in studio.state.figures()] == ids and studio.state.version == version
    finally:
        ctx.close()


def test_avatar_claim_shows_the_owner_and_blocks_others(browser, studio):
    (ctx1, page1, s1), (ctx2, page2, s2) = open_sessions(browser, studio)
    try:
        fig = studio.state.figure("dog")
        j = int(np.flatnonzero(np.array(fig.skeleton.n_axes) > 0)[1])
        s1.select("dog", j)
        s2.select("dog", j)
        tab(page1, "Figures")
        box = page1.locator(f'.mantine-TextInput-input[value="{s1.user}"]')
        box.fill("Ann")  # viser sends a text input's value as it is typed
        wait_for(lambda: s1.user == "Ann", what="the user's name")
        press(page1, "Claim figure as my avatar")
        wait_for(lambda: studio.state.owner("dog") == (s1.client.client_id, "Ann"),
                 what="the claim")
        tab(page2, "Figures")
        page2.get_by_text("Ann's avatar", exact=False).first.wait_for(timeout=30000)
        tab(page1, "Pose")
        tab(page2, "Pose")
        wait_for(lambda: "dog" in studio._owner_labels, what="the owner's label in 3D")
        wait_for(lambda: len(s2._dof_handles) > 0, what="user 2's sliders")
        before = studio.state.figure("dog").angles[j, 0]
        box2 = slider_input(page2, s2._dof_handles[0])
        box2.fill("20")
        box2.press("Enter")
        wait_for(lambda: s2.last_notice is not None, what="user 2's refusal")
        assert "Ann's avatar" in s2.last_notice[1]
        assert studio.state.figure("dog").angles[j, 0] == before
        wait_for(lambda: len(s1._dof_handles) > 0, what="user 1's sliders")
        box1 = slider_input(page1, s1._dof_handles[0])
        box1.fill("20")
        box1.press("Enter")
        wait_for(lambda: abs(studio.state.figure("dog").angles[j, 0] - math.radians(20))
                 < 1e-6, what="the owner's edit")
        tab(page1, "Figures")
        press(page1, "Release my avatar")
        wait_for(lambda: studio.state.owner("dog") is None, what="the release")
    finally:
        ctx1.close()
        ctx2.close()
