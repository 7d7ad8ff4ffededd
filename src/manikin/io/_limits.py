"""Bounds every reader enforces, and the checks a loaded result passes before it is returned.

The bounds stop allocation bombs (a tiny file asking for billions of frames or bytes) with a
``ParseError``; no real file comes near them (docs/security.md, section "Readers", says why).
"""

from __future__ import annotations

import numpy as np

from ..errors import ParseError

#: frames x joints a reader may *sample* from keys (H-Anim cycleInterval, glTF key span, BVH
#: frames without channels): 4 M is 37 minutes of a 60-joint figure at 30 fps, ~220 MB of
#: float64 rotations and translations
MAX_SAMPLES = 4_000_000
#: values (items x components) of one glTF accessor (160 MB as float64), bytes of one buffer
MAX_ITEMS = 20_000_000
MAX_BUFFER_BYTES = 512 * 2**20
#: what a gzip'd file may expand to (bytes): as much as an upload may be
MAX_INFLATED_BYTES = 64 * 2**20
#: nested nodes in X3D / VRML / URDF, nested values in JSON
MAX_DEPTH = 200


def sample_count(duration: float, rate: float, joints: int, path, what: str) -> int:
    """Frames of ``duration`` seconds at ``rate`` fps (both finite and positive), bounded."""
    frames = duration * rate
    if not np.isfinite(frames) or frames * max(joints, 1) > MAX_SAMPLES:
        raise ParseError(f"{what}: {duration:g} s at {rate:g} fps for {joints} joints is more "
                         f"than the {MAX_SAMPLES:,} samples a file may expand to", path)
    return int(np.floor(frames + 1e-9)) + 1


def gunzip(data: bytes, path) -> bytes:
    """The inflated bytes of gzip data (every member), at most ``MAX_INFLATED_BYTES``."""
    import zlib

    out, total = [], 0
    while data:
        d = zlib.decompressobj(wbits=31)
        try:
            chunk = d.decompress(data, MAX_INFLATED_BYTES - total + 1)
        except zlib.error as exc:
            raise ParseError(f"corrupt gzip data: {exc}", str(path)) from None
        total += len(chunk)
        if total > MAX_INFLATED_BYTES:
            raise ParseError(f"gzip data expands to more than {MAX_INFLATED_BYTES // 2**20} MB",
                             str(path))
        out.append(chunk)
        if not d.eof:
            raise ParseError("corrupt gzip data: truncated", str(path))
        data = d.unused_data.lstrip(b"\0")
    return b"".join(out)


def check_motion(motion, path):
    """``motion`` if every value is finite, forward kinematics included; else a ``ParseError``
    naming the first joint and frame whose value or world position is not finite."""
    from ..kinematics import forward_kinematics

    sk = motion.skeleton
    arrays = [("offset", sk.offsets[None]), ("rotation", motion.rotations),
              ("position", motion.root_positions[:, None]),
              ("translation", motion.translations)]
    if motion.rotations.shape[0] == 0:  # a skeleton without frames: its rest pose
        check_skeleton(sk, path)
        return motion
    for what, a in arrays:
        if a is None:
            continue
        bad = ~np.isfinite(a).reshape(a.shape[0], a.shape[1], -1).all(axis=-1)
        if bad.any():
            f, j = (int(x[0]) for x in np.nonzero(bad))
            raise ParseError(f"joint {sk.names[j]!r}: {what} is not finite (frame {f})", path)
    with np.errstate(all="ignore"):
        w, p = forward_kinematics(sk, motion.rotations, motion.root_positions,
                                  motion.translations)
        names = list(sk.names)
        if len(sk.end_site_names):
            from ..kinematics import end_site_positions

            p = np.concatenate([p, end_site_positions(sk, w, p)], axis=-2)
            names += list(sk.end_site_names)
    bad = ~np.isfinite(p).all(axis=-1)
    if bad.any():
        f, j = (int(x[0]) for x in np.nonzero(bad))
        raise ParseError(f"{names[j]!r}: its world position overflows (frame {f}); offsets "
                         "or translations too large", path)
    return motion


def check_skeleton(skeleton, path):
    """``skeleton`` if its rest pose has finite world positions; else a ``ParseError``."""
    from ..motion import Motion

    check_motion(Motion.rest(skeleton), path)
    return skeleton
