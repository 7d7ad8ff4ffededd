"""Keyframes and mirroring in the studio: pure functions over arrays.

A figure's keys are ``Key(time, rotations (J, 4), root_position (3,))`` records (whole poses);
``build_clip`` turns them into a ``manikin.animation.Clip`` (one rotation track per joint, one
translation track for the root, all with the clip's interpolation method), which the studio
samples for scrubbing and playback and bakes for export. Nothing here is re-implemented: the
interpolation is ``manikin.animation``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ManikinError
from ..skeleton import Pose, Skeleton

#: interpolation methods offered per clip (``manikin.animation`` rotation method names)
METHODS = ("slerp", "step", "nlerp", "squad", "catmull_rom", "centripetal", "kochanek_bartels",
           "bezier", "c2")
#: the root translation's method for each rotation method (same name where both exist)
_TRANSLATION = {"slerp": "linear", "nlerp": "linear", "squad": "catmull_rom"}
#: two keys closer than this (seconds) are the same key
KEY_EPS = 1e-6


@dataclass(frozen=True, eq=False)
class Key:
    """One key: a whole pose at ``time`` (seconds)."""

    time: float
    rotations: np.ndarray
    root_position: np.ndarray


def translation_method(method: str) -> str:
    return _TRANSLATION.get(method, method)


def check_method(method: str) -> str:
    if method not in METHODS:
        raise ManikinError(f"unknown interpolation {method!r}; methods: {', '.join(METHODS)}")
    return method


def build_clip(skeleton: Skeleton, keys, method: str = "slerp", loop: bool = False,
               duration: float | None = None, name: str = "studio"):
    """The ``Clip`` through ``keys`` (sorted by time, at least one)."""
    from ..animation import Clip, RotationTrack, TranslationTrack

    check_method(method)
    keys = sorted(keys, key=lambda k: k.time)
    if not keys:
        raise ManikinError("the clip has no keys")
    times = np.array([k.time for k in keys], dtype=np.float64)
    rot = np.stack([k.rotations for k in keys])  # (K, J, 4)
    root = np.stack([k.root_position for k in keys])  # (K, 3)
    rm = method if len(keys) > 1 else "step"
    tm = translation_method(method) if len(keys) > 1 else "step"
    tracks = [RotationTrack(n, times, rot[:, j], rm) for j, n in enumerate(skeleton.names)]
    tracks.append(TranslationTrack(skeleton.names[0], times, root, tm))
    if duration is not None:
        duration = max(float(duration), float(times[-1]))
    return Clip(name, tracks, duration=duration, loop=bool(loop), skeleton=skeleton)


# ---- mirroring ------------------------------------------------------------------------------
def mirror_names(names) -> np.ndarray:
    """Index of each joint's mirror partner (``l_x`` <-> ``r_x``, also ``left``/``right``
    prefixes and ``.L``/``.R`` suffixes); a joint without one is its own partner."""
    index = {n: i for i, n in enumerate(names)}
    out = np.arange(len(names))
    pairs = (("l_", "r_"), ("L_", "R_"), ("left", "right"), ("Left", "Right"))
    for i, n in enumerate(names):
        for a, b in pairs:
            for x, y in ((a, b), (b, a)):
                if n.startswith(x) and y + n[len(x):] in index:
                    out[i] = index[y + n[len(x):]]
        for x, y in ((".L", ".R"), (".R", ".L"), ("_l", "_r"), ("_r", "_l")):
            if n.endswith(x) and n[:-len(x)] + y in index:
                out[i] = index[n[:-len(x)] + y]
    return out


def mirror_pose(skeleton: Skeleton, pose: Pose) -> Pose:
    """The pose reflected across the sagittal plane (x -> -x): left and right joints swap and
    each local wxyz rotation ``(w, x, y, z)`` becomes ``(w, x, -y, -z)``; the root's x moves to
    the other side of its rest x."""
    partner = mirror_names(skeleton.names)
    q = np.asarray(pose.rotations, dtype=np.float64)[partner].copy()
    q[:, 2:] *= -1.0
    root = np.array(pose.root_position, dtype=np.float64)
    root[0] = 2.0 * float(skeleton.offsets[0, 0]) - root[0]
    tr = None
    if pose.translations is not None:
        tr = np.asarray(pose.translations, dtype=np.float64)[partner].copy()
        tr[:, 0] *= -1.0
    return Pose(q, root, tr)
