"""Driving the studio in a real browser (Playwright + Debian's Chromium, BROWSER_TESTING.md):
opening pages, waiting for a client's session and framed camera, reading sliders, and finding a
figure's pixels in a screenshot from the client's reported camera."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from helpers.waiting import wait_for

#: screenshots kept for people to look at (git-ignored)
ARTIFACTS = Path(__file__).resolve().parents[1] / "studio" / "artifacts"
VIEW = {"width": 1280, "height": 800}


def open_page(browser, url, viewport=VIEW, cheap=True):
    """A new browser context (= a new viser client). ``cheap``: render at a quarter of the
    pixel ratio (viser's ``fixedDpr``), since software WebGL on 2 cores pays for every pixel."""
    ctx = browser.new_context(viewport=viewport)
    page = ctx.new_page()
    if cheap:
        url += ("&" if "?" in url else "?") + "fixedDpr=0.25"
    page.goto(url)
    page.get_by_text("manikin studio").first.wait_for(timeout=90000)
    return ctx, page


def framed_camera(client, timeout=60.0):
    """Wait until the browser shows the framed camera (``camera.frame_client``: the studio
    frames the scene beside the panel when a browser first reports its view) and its report
    has come back; returns the camera."""
    from manikin.studio.camera import FOV

    wait_for(lambda: client.camera.image_width > 0 and abs(client.camera.fov - FOV) < 1e-6,
             timeout=timeout, what="the framed camera")
    last = None
    end = time.time() + timeout
    while time.time() < end:  # until two reports a second apart agree
        now = np.array(client.camera.position)
        if last is not None and np.allclose(now, last, atol=1e-4):
            break
        last = now
        time.sleep(1.0)
    return client.camera


def newest_session(studio, known=()):
    return wait_for(lambda: next((s for cid, s in studio.sessions.items() if cid not in known),
                                 None), what="a client session")


def open_sessions(browser, studio, cheap=(True, True)):
    """One page per entry of ``cheap`` (``open_page``'s flag) on ``studio``, each waited for
    until its session exists: ``[(context, page, session), ...]`` in opening order."""
    out, known = [], set()
    for c in cheap:
        ctx, page = open_page(browser, studio.url, cheap=c)
        session = newest_session(studio, known=known)
        known.add(session.client.client_id)
        out.append((ctx, page, session))
    return out


def slider_input(page, handle):
    return page.locator(f'[id="{handle._impl.uuid}"]').locator("xpath=..").locator(
        ".mantine-NumberInput-input")


def slider_value(page, handle) -> float:
    return float(page.locator(f'[id="{handle._impl.uuid}"] [role="slider"]')
                 .get_attribute("aria-valuenow"))


def project_to_pixels(client, point):
    """Viewport pixel of a world point, from the client's reported camera (OpenCV axes)."""
    from manikin.rotations.matrix import matrix_from_quat

    cam = client.camera
    R = matrix_from_quat(np.asarray(cam.wxyz, float))
    pc = R.T @ (np.asarray(point, float) - np.asarray(cam.position, float))
    f = 0.5 * cam.image_height / math.tan(0.5 * cam.fov)
    u = 0.5 * cam.image_width + f * pc[0] / pc[2]
    v = 0.5 * cam.image_height + f * pc[1] / pc[2]
    return u * VIEW["width"] / cam.image_width, v * VIEW["height"] / cam.image_height


def figure_is_drawn(png, client, fig) -> bool:
    """True if the screenshot shows, inside the figure's projected box, enough pixels whose
    colour is close in hue to the figure's colour (the grid and background are grey)."""
    return figure_pixels(png, client, fig) >= 15


def figure_pixels(png, client, fig) -> int:
    """How many pixels of the screenshot, inside the figure's projected box, are close in hue
    to the figure's colour."""
    import colorsys

    from PIL import Image

    from manikin.studio.scene import display_points

    img = np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255.0
    jp, ep, _ = display_points(fig)
    px = np.array([project_to_pixels(client, p) for p in np.concatenate([jp, ep])])
    x0, y0 = np.floor(px.min(axis=0)).astype(int) - 3
    x1, y1 = np.ceil(px.max(axis=0)).astype(int) + 3
    crop = img[max(y0, 0):y1, max(x0, 0):x1].reshape(-1, 3)
    hsv = np.array([colorsys.rgb_to_hsv(*c) for c in crop])
    want = colorsys.rgb_to_hsv(*(np.array(fig.color) / 255.0))[0]
    dh = np.minimum(abs(hsv[:, 0] - want), 1 - abs(hsv[:, 0] - want))
    return int(np.sum((hsv[:, 1] > 0.08) & (dh < 0.06)))
