"""The studio in a real browser: Playwright driving Debian's Chromium (BROWSER_TESTING.md).

Assertions are on the server's state and on GUI values; the screenshot of the default scene is
kept in ``tests/studio/artifacts/`` for people to look at.
"""

from __future__ import annotations

import math
import time
import urllib.error
import urllib.request

import numpy as np
import pytest
from helpers.studio_browser import (
    ARTIFACTS,
    VIEW,
    figure_is_drawn,
    framed_camera,
    newest_session,
    open_page,
    open_sessions,
    project_to_pixels,
    slider_input,
    slider_value,
)
from helpers.studio_figures import family_state
from helpers.waiting import wait_for

from manikin.studio.app import Studio, StudioConfigError
from manikin.studio.state import StudioState

pytest.importorskip("viser")


def test_default_scene_click_select_and_slider_limit(browser, studio):
    ctx, page = open_page(browser, studio.url, cheap=False)
    try:
        session = newest_session(studio)
        client = session.client
        # three figures drawn, each as a batched mesh of joints and one of bones
        assert len(studio.state) == 3 and len(studio.views) == 3
        assert page.get_by_text("adult: Adult").count() + page.get_by_role(
            "combobox", name="Figure").count() >= 1
        # the initial camera has been applied once the camera report matches it
        framed_camera(client)
        time.sleep(1.0)
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "default_scene.png"))
        # coarse pixel check: each figure's screen box holds pixels of the figure's hue
        for fig in studio.state.figures():
            assert figure_is_drawn(ARTIFACTS / "default_scene.png", client, fig), fig.name
        from dataclasses import replace

        dog_green = studio.state.figure("dog").color  # control: no green inside the adult
        assert not figure_is_drawn(ARTIFACTS / "default_scene.png", client,
                                   replace(studio.state.figure("adult"), color=dog_green))

        # click the adult's left elbow in 3D: the panel shows its name and DOF
        from manikin.studio.scene import display_points

        fig = studio.state.figure("adult")
        j = fig.skeleton.index("l_elbow")
        jp, _, _ = display_points(fig)
        x, y = project_to_pixels(client, jp[j])
        for _ in range(8):  # software WebGL: a click can land before the frame is ready
            page.mouse.click(x, y)
            try:
                wait_for(lambda: studio.state.selection(client.client_id) is not None,
                         timeout=5, what="selection")
                break
            except AssertionError:
                continue
        sel = studio.state.selection(client.client_id)
        assert sel is not None and (sel.figure_id, sel.joint) == ("adult", j), sel
        page.get_by_text(f"{fig.skeleton.names[j]}", exact=False).first.wait_for(timeout=30000)
        wait_for(lambda: len(session._dof_handles) == int(fig.skeleton.n_axes[j]),
                 what="one slider per DOF")

        # move the first DOF's slider past its limit: the server stops it at the limit
        handle = session._dof_handles[0]
        lower = fig.skeleton.lower[j, 0]
        upper = fig.skeleton.upper[j, 0]
        bound, beyond = (lower, math.degrees(lower) - 40) if np.isfinite(lower) else (
            upper, math.degrees(upper) + 40)
        inside = 0.5 * (max(lower, -math.pi) + min(upper, math.pi))
        box = slider_input(page, handle)
        box.fill(f"{math.degrees(inside):.1f}")
        box.press("Enter")
        wait_for(lambda: abs(studio.state.figure("adult").angles[j, 0] - inside) < 1e-3,
                 what="the pose to follow the slider")
        before = studio.state.figure("adult").pose.rotations.copy()
        box.fill(f"{beyond:.1f}")
        box.press("Enter")
        wait_for(lambda: abs(studio.state.figure("adult").angles[j, 0] - bound) < 1e-9,
                 what="the pose to stop at the limit")
        after = studio.state.figure("adult")
        assert not np.allclose(after.pose.rotations[j], before[j])
        wait_for(lambda: abs(slider_value(page, handle) - math.degrees(bound)) < 0.01,
                 what="the slider to show the limit")

        # the rotation gizmo sits on the selected joint; a turn past the limit is clamped on
        # the server and written back to the gizmo
        page.get_by_role("combobox", name="Mode").click()
        page.get_by_role("option", name="free rotate").click()
        wait_for(lambda: session.mode == "free rotate", what="free rotate mode")
        gizmo = wait_for(lambda: session.gizmo._handle, what="the gizmo")
        assert gizmo.visible
        fig = studio.state.figure("adult")
        jp, _, wr = display_points(fig)
        np.testing.assert_allclose(gizmo.position, jp[j], atol=1e-5)
        import asyncio

        from viser import TransformControlsEvent

        from manikin.rotations.quaternion import quat_from_axis_angle, quat_multiply

        axis = np.asarray(fig.skeleton.axes[j, 0])
        parent = wr[fig.skeleton.parents[j]]
        rest = fig.skeleton.rest_rotations[j]
        out = -1.0 if np.isfinite(lower) else 1.0  # the side of `bound`
        turned = quat_multiply(parent, quat_multiply(rest, quat_from_axis_angle(
            axis, bound - 0.3 * out)))
        far = quat_multiply(parent, quat_multiply(rest, quat_from_axis_angle(
            axis, bound + 0.6 * out)))
        for q, phase in ((turned, "start"), (far, "update"), (far, "end")):
            gizmo._impl.wxyz = np.asarray(q, dtype=np.float64)
            event = TransformControlsEvent(client=client, client_id=client.client_id,
                                           target=gizmo, phase=phase)
            asyncio.run_coroutine_threadsafe(session.gizmo._on_update(event),
                                             studio.server._event_loop).result(10)
        kept = studio.state.figure("adult").angles[j, 0]
        assert abs(kept - bound) < 1e-6, (kept, bound)
        wr2 = display_points(studio.state.figure("adult"))[2]
        assert abs(abs(float(np.dot(gizmo.wxyz, wr2[j]))) - 1.0) < 1e-5
    finally:
        ctx.close()


def test_ring_drag_turns_one_dof_and_stops_at_the_limit(browser, studio):
    """The CylinderSensor joint: drag a ring with the mouse; its DOF turns, within limits."""
    from manikin.rotations.quaternion import quat_apply
    from manikin.studio.scene import display_points

    ctx, page = open_page(browser, studio.url)
    try:
        session = newest_session(studio)
        client = session.client
        fig = studio.state.figure("adult")
        j = fig.skeleton.index("l_shoulder")
        session.select("adult", j)
        assert session.mode == "rings"
        rings = wait_for(lambda: len(session.rings.handles) == int(fig.skeleton.n_axes[j])
                         and session.rings.handles, what="one ring per DOF")
        framed_camera(client)
        view = np.asarray(fig.placement) + np.array([0, 1.0, 0]) - client.camera.position
        view /= np.linalg.norm(view)
        from manikin.studio.interaction import dof_frames

        frames = dof_frames(fig, j, display_points(fig)[2])
        k = int(np.argmax([abs(np.dot(axis, view)) for _, axis in frames]))
        ring = rings[k]
        center = np.asarray(ring.position, float)
        radius = float(np.atleast_1d(ring.scale)[0])
        before = studio.state.figure("adult").angles[j].copy()

        def ring_point(u):
            return center + quat_apply(np.asarray(ring.wxyz, float),
                                       radius * np.array([math.cos(u), math.sin(u), 0.0]))

        time.sleep(1.5)  # software WebGL: let the rings be drawn before grabbing one
        u0 = 0.3
        page.mouse.move(*project_to_pixels(client, ring_point(u0)))
        page.mouse.down()
        for step in range(1, 5):
            page.mouse.move(*project_to_pixels(client, ring_point(u0 + step * 0.2)))
            time.sleep(0.08)
        page.mouse.up()
        moved = wait_for(lambda: abs(studio.state.figure("adult").angles[j, k] - before[k])
                         > math.radians(15), timeout=30, what="the ring's DOF to turn")
        assert moved
        after = studio.state.figure("adult").angles[j]
        assert abs(after[k] - before[k]) < math.radians(80)
        others = [i for i in range(3) if i != k]
        np.testing.assert_allclose(after[others], before[others], atol=1e-9)

        # keep turning the same way, three quarters of a turn: the DOF stops at its limit
        direction = 1.0 if after[k] > before[k] else -1.0
        limit = fig.skeleton.upper[j, k] if direction > 0 else fig.skeleton.lower[j, k]
        page.mouse.move(*project_to_pixels(client, ring_point(u0 + 0.8)))
        page.mouse.down()
        for step in range(1, 11):
            page.mouse.move(*project_to_pixels(client, ring_point(u0 + 0.8 + step * 0.45)))
            time.sleep(0.08)
        page.mouse.up()
        wait_for(lambda: abs(studio.state.figure("adult").angles[j, k] - limit) < 1e-9,
                 timeout=30, what="the ring to stop at the limit")
    finally:
        ctx.close()


def test_second_browser_sees_the_first_ones_edit(browser, studio):
    (ctx1, page1, s1), (ctx2, page2, s2) = open_sessions(browser, studio)
    try:
        fig = studio.state.figure("child")
        j = fig.skeleton.index("l_shoulder")
        # user 1 picks the child's shoulder with the side panel, user 2 the same joint
        page1.get_by_role("combobox", name="Figure").click()
        page1.get_by_role("option", name="child: Child").click()
        page1.get_by_role("combobox", name="Joint").click()
        page1.get_by_role("option", name="left shoulder · l_shoulder", exact=True).click()
        s2.select("child", j)
        for s in (s1, s2):
            wait_for(lambda s=s: s.state.selection(s.client.client_id) == type(
                s.state.selection(s.client.client_id))("child", j), what="selection")
            wait_for(lambda s=s: len(s._dof_handles) > 0, what="sliders")
        assert s1.state.selection(s1.client.client_id) is not s2.state.selection(
            s2.client.client_id)
        box = slider_input(page1, s1._dof_handles[0])
        box.fill("25")
        box.press("Enter")
        wait_for(lambda: abs(studio.state.figure("child").angles[j, 0] - math.radians(25))
                 < 1e-6, what="user 1's edit on the server")
        # user 2's slider follows, pushed by the server
        wait_for(lambda: abs(slider_value(page2, s2._dof_handles[0]) - 25.0) < 0.01,
                 what="user 2 to see the edit")
        # and user 2's selection is their own: deselecting it leaves user 1's
        page2.get_by_role("combobox", name="Figure").click()
        page2.get_by_role("option", name="(none)").click()
        wait_for(lambda: studio.state.selection(s2.client.client_id) is None, what="deselect")
        assert studio.state.selection(s1.client.client_id) is not None
    finally:
        ctx1.close()
        ctx2.close()


def test_save_stop_restart_restores_the_scene(browser, tmp_path):
    project = tmp_path / "proj"
    first = Studio(family_state(), port=0, project=project, autosave_interval=60).start()
    try:
        ctx, page = open_page(browser, first.url)
        session = newest_session(first)
        fig = first.state.figure("dog")
        j = int(np.flatnonzero(np.array(fig.skeleton.n_axes) > 0)[1])
        session.select("dog", j)
        wait_for(lambda: len(session._dof_handles) > 0, what="sliders")
        box = slider_input(page, session._dof_handles[0])
        box.fill("12.5")
        box.press("Enter")
        wait_for(lambda: abs(first.state.figure("dog").angles[j, 0] - math.radians(12.5))
                 < 1e-9, what="the edit")
        page.get_by_role("tab", name="Files").click()
        page.get_by_role("button", name="Save project").click()
        wait_for(lambda: (project / "scene.json").exists(), what="the save")
        page.get_by_text("Saved to").wait_for(timeout=30000)
        ctx.close()
        saved = {f.id: (f.pose.rotations.copy(), f.pose.root_position.copy(), f.angles.copy())
                 for f in first.state.figures()}
    finally:
        first.stop()
    second = Studio(StudioState(), port=0, project=project).start()
    try:
        assert [f.id for f in second.state.figures()] == list(saved)
        for f in second.state.figures():
            rot, root, angles = saved[f.id]
            np.testing.assert_array_equal(f.pose.rotations, rot)
            np.testing.assert_array_equal(f.pose.root_position, root)
            np.testing.assert_array_equal(f.angles, angles)
        ctx, page = open_page(browser, second.url)
        s = newest_session(second)
        s.select("dog", j)
        wait_for(lambda: len(s._dof_handles) > 0, what="sliders")
        wait_for(lambda: abs(slider_value(page, s._dof_handles[0]) - 12.5) < 0.01,
                 what="the restored value in the panel")
        ctx.close()
    finally:
        second.stop()


def test_token_gate_refuses_a_browser_without_the_token(browser):
    token = "test-token-0123456789"
    s = Studio(family_state(), host="127.0.0.1", port=0, token=token).start()
    try:
        bare = f"http://127.0.0.1:{s.port}/"
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(bare, timeout=10)
        assert info.value.code == 403
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(bare + "?token=wrong-token-0000000", timeout=10)
        # a browser without the token sees the refusal and never becomes a client
        ctx = browser.new_context(viewport=VIEW)
        page = ctx.new_page()
        page.goto(bare)
        page.get_by_text("needs its access token").wait_for(timeout=30000)
        time.sleep(0.5)
        assert not s.sessions
        ctx.close()
        # with the printed URL it works, websocket included (through the cookie)
        assert s.url.endswith(f"?token={token}")
        ctx, page = open_page(browser, s.url)
        session = newest_session(s)
        session.select("adult", 0)  # the root: rotation sliders and the root position
        wait_for(lambda: len(session._dof_handles) > 0 and session._root_handle is not None,
                 what="sliders through the gate")
        ctx.close()
        assert s.gate.refused >= 2
    finally:
        s.stop()


def test_non_local_bind_without_token_never_starts():
    with pytest.raises(StudioConfigError):
        Studio(host="0.0.0.0", token="")
    s = Studio(host="0.0.0.0", port=0)
    assert s.token and len(s.token) >= 32  # generated: the bind always goes through the gate
