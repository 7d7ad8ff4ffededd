"""Framing: where a browser's camera goes so that given points are in view beside the panel,
and the ground rule (the camera never goes under the floor).

viser's floating panel covers the right of the view (``control_width="large"``: 24 em = 384 CSS
px, plus its margin), so a framed scene is centred in the part of the view left of the panel.
A browser reports its drawing-buffer size, not its CSS size (viser scales the buffer by 0.75-1
of the device pixel ratio), so the panel is taken as at least 30 % of the width: right for a
1280 px window at any pixel ratio, a little generous for wider ones.
"""

from __future__ import annotations

import math

import numpy as np

#: pixels on the right of the view covered by viser's floating panel (384 px + margins)
PANEL_PX = 400
#: the least fraction of the view's width taken as covered by the panel
PANEL_FRACTION = 0.3
#: vertical field of view set when framing (viser's 75° default bends figures off-centre)
FOV = math.radians(45.0)
#: lowest height (m) of the camera above the ground plane y = 0
MIN_HEIGHT = 0.05
#: the default view direction (camera -> scene): from the front, a little above
VIEW_DIRECTION = np.array([0.0, -0.28, -1.0])


def frame_points(points, *, fov: float = FOV, width: int = 1280,
                 height: int = 800, direction=VIEW_DIRECTION, panel_px: int = PANEL_PX,
                 margin: float = 1.3):
    """``(position (3,), look_at (3,))`` of a camera looking along ``direction`` that shows
    every point ``(N, 3)`` (world, metres, +Y up) in the part of a ``width`` x ``height``
    view left of the panel. ``fov``: vertical field of view (radians)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    right = np.cross(d, [0.0, 1.0, 0.0])
    if np.linalg.norm(right) < 1e-6:
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, d)
    free = 1.0 - min(0.5, max(PANEL_FRACTION, panel_px / max(width, 1)))
    tv = math.tan(fov / 2.0)
    th = tv * width / max(height, 1)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = 0.5 * (lo + hi)
    rel = pts - center
    x, y, z = rel @ right, rel @ up, rel @ d
    hw = max(np.abs(x).max(), 0.05)
    hh = max(np.abs(y).max(), 0.05)
    dist = margin * max(hw / (th * free), hh / tv) + max(z.max(), 0.0)
    look = center + right * (dist * th * (1.0 - free))
    position = look - d * dist
    if position[1] < MIN_HEIGHT:
        position[1] = MIN_HEIGHT
    return position, look


def frame_client(client, points) -> None:
    """Move one browser's camera so that ``points`` are in view beside its panel."""
    cam = client.camera
    w, h = int(cam.image_width or 1280), int(cam.image_height or 800)
    position, look = frame_points(points, fov=FOV, width=w, height=h)
    with client.atomic():  # viser moves look_at with the position: set the position first
        cam.fov = FOV
        cam.up_direction = (0.0, 1.0, 0.0)
        cam.position = position
        cam.look_at = look


def keep_above_ground(camera) -> bool:
    """Lift a camera that went under the ground back above it (its target kept); returns
    whether it had to."""
    p = np.asarray(camera.position, dtype=np.float64)
    if p[1] >= MIN_HEIGHT:
        return False
    look = np.array(camera.look_at, dtype=np.float64)
    look[1] = max(look[1], 0.0)
    p = p.copy()
    p[1] = MIN_HEIGHT
    camera.position = p  # (viser shifts look_at along with it: put it back after)
    camera.look_at = look
    return True


def scene_points(figures) -> np.ndarray:
    """Drawn world points (metres) of the figures' joints and end sites, ``(N, 3)``, with the
    ground under them (so that framing keeps the feet and the floor in view)."""
    from .scene import display_points

    out = []
    for fig in figures:
        jp, ep, _ = display_points(fig)
        out += [jp, ep]
    pts = np.concatenate(out) if out else np.zeros((1, 3))
    floor = pts.copy()
    floor[:, 1] = np.minimum(floor[:, 1], 0.0)
    return np.concatenate([pts, floor])
