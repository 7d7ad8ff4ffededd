"""Load and save by file extension, and the conversions ``manikin convert`` applies.

=========  =======================================  ==========================
extension  format                                    read / write
=========  =======================================  ==========================
``.bvh``   Biovision hierarchy                       ``Motion`` / ``Motion``
``.x3d``   H-Anim in X3D 4.0 XML                     ``Motion`` / ``Motion``
``.x3dv``  H-Anim in X3D ClassicVRML                 ``Motion`` / ``Motion``
``.wrl``   H-Anim 1.1 PROTOs in VRML97               ``Motion`` / ``Motion``
``.gltf``  glTF 2.0, embedded buffer                 ``Motion`` / ``Motion``
``.glb``   glTF 2.0 binary                           ``Motion`` / ``Motion``
``.urdf``  robot description                         ``Skeleton`` / —
=========  =======================================  ==========================

A name that is not a file but a built-in model (``humanoid``, ``dog``, ``humanoid:loa=1``...)
loads as that model's ``Skeleton``. Writers take a ``Motion`` or a ``Skeleton`` (its rest pose).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import ManikinError

__all__ = ["load", "save", "convert", "to_motion", "scale_motion", "resample", "change_up",
           "READ_FORMATS", "WRITE_FORMATS"]

READ_FORMATS = (".bvh", ".x3d", ".x3dv", ".wrl", ".gltf", ".glb", ".urdf", ".xml", ".mjcf")
WRITE_FORMATS = (".bvh", ".x3d", ".x3dv", ".wrl", ".gltf", ".glb", ".xml", ".mjcf", ".npy")


def _suffix(path) -> str:
    return Path(path).suffix.lower()


def load(path, **options):
    """A ``Motion`` (or ``Skeleton`` for URDF, MJCF and model names) from a file, by its extension.

    ``options`` go to the format's reader (``fps``/``clip`` for H-Anim, ``animation``/``fps``
    for glTF, ``scale`` for BVH).
    """
    p = Path(path)
    ext = _suffix(p)
    if not p.exists() and ext not in READ_FORMATS:
        from ..models import load_model

        try:
            return load_model(str(path))
        except ManikinError as exc:
            raise ManikinError(f"{path}: no such file, and not a model name ({exc})") from None
    if ext == ".bvh":
        from .bvh import load_bvh

        return load_bvh(p, **options)
    if ext in (".x3d", ".x3dv", ".wrl", ".x3dz", ".x3dvz", ".wrz"):
        from .hanim import load_hanim

        return load_hanim(p, **options)
    if ext in (".gltf", ".glb"):
        from .gltf import load_gltf

        return load_gltf(p, **options)
    if ext == ".urdf":
        from .urdf import load_urdf

        return load_urdf(p, **options)
    if ext in (".xml", ".mjcf"):
        from .mjcf import load_mjcf

        return load_mjcf(p, **options)
    raise ManikinError(f"{p}: unknown file type {ext!r}; readable: {', '.join(READ_FORMATS)} "
                       "or a model name (humanoid, dog)")


def save(motion, path, **options) -> None:
    """Write a ``Motion`` (or a ``Skeleton``, or an ``animation.Clip``: kept as keys in H-Anim
    and glTF, baked at 30 fps for BVH and MJCF) to ``path`` in the format of its extension.
    MJCF gets the figure as a MuJoCo model and a motion's frames as ``<keyframe>`` keys;
    ``.npy`` the frames as MuJoCo ``qpos`` rows of that model."""
    from ..skeleton import Skeleton

    p = Path(path)
    ext = _suffix(p)
    if ext == ".bvh":
        from .bvh import save_bvh

        save_bvh(to_motion(motion), p, **options)
    elif ext in (".x3d", ".x3dv", ".wrl"):
        from .hanim import save_hanim

        save_hanim(motion, p, **options)
    elif ext in (".gltf", ".glb"):
        from .gltf import save_gltf

        save_gltf(motion, p, **options)
    elif ext in (".xml", ".mjcf"):
        from .mjcf import save_mjcf

        save_mjcf(motion if isinstance(motion, Skeleton) else to_motion(motion), p, **options)
    elif ext == ".npy":
        from .mjcf import save_qpos

        save_qpos(to_motion(motion), p, **options)
    else:
        raise ManikinError(f"{p}: cannot write {ext or 'files without an extension'!r}; "
                           f"writable: {', '.join(WRITE_FORMATS)}")


def to_motion(obj, fps: float = 30.0):
    """A ``Motion`` as is; a ``Skeleton`` as a one-frame motion of its rest pose; an
    ``animation.Clip`` (carrying its skeleton) baked at ``fps``."""
    from ..motion import Motion
    from ..skeleton import Skeleton

    if isinstance(obj, Motion):
        return obj
    if type(obj).__name__ == "Clip":
        from ..animation import Clip

        if isinstance(obj, Clip):
            if obj.skeleton is None:
                raise ManikinError(f"clip {obj.name!r} carries no skeleton; bake it first")
            return obj.bake(fps=fps)
    if isinstance(obj, Skeleton):
        rest = obj.rest_pose()
        return Motion(obj, rest.rotations[None], rest.root_position[None], name=obj.name)
    raise ManikinError(f"expected a Motion or a Skeleton, got {type(obj).__name__}")


def scale_motion(motion, factor: float):
    """The same motion with every length (offsets, root path, translations) times ``factor``."""
    from ..motion import Motion

    if not (isinstance(factor, (int, float)) and factor > 0 and math.isfinite(factor)):
        raise ManikinError(f"scale must be a positive number, got {factor!r}")
    m = to_motion(motion)
    tr = None if m.translations is None else m.translations * factor
    return Motion(m.skeleton.scaled(factor), m.rotations.copy(), m.root_positions * factor, tr,
                  m.frame_time, m.name, dict(m.metadata))


def resample(motion, fps: float):
    """The motion sampled at ``fps`` frames per second over the same duration (slerp / lerp)."""
    from ..motion import Motion
    from ..rotations import quat_slerp

    if not (isinstance(fps, (int, float)) and fps > 0 and math.isfinite(fps)):
        raise ManikinError(f"fps must be a positive number, got {fps!r}")
    m = to_motion(motion)
    if m.n_frames < 2:
        return Motion(m.skeleton, m.rotations.copy(), m.root_positions.copy(),
                      None if m.translations is None else m.translations.copy(), 1.0 / fps,
                      m.name, dict(m.metadata))
    n = int(math.floor(m.duration * fps + 1e-9)) + 1
    t = np.arange(n) / fps / m.frame_time  # in old frames
    i = np.clip(np.floor(t).astype(np.int64), 0, m.n_frames - 2)
    u = np.clip(t - i, 0.0, 1.0)
    rot = quat_slerp(m.rotations[i], m.rotations[i + 1], u[:, None])

    def lerp(a):
        return a[i] + u.reshape(-1, *([1] * (a.ndim - 1))) * (a[i + 1] - a[i])

    tr = None if m.translations is None else lerp(m.translations)
    meta = {k: v for k, v in m.metadata.items() if k != "bvh_frame_time_text"}
    return Motion(m.skeleton, rot, lerp(m.root_positions), tr, 1.0 / fps, m.name, meta)


def change_up(motion, up: str):
    """Re-express a motion recorded with ``up`` (``"Y"`` or ``"Z"``) as +Y up.

    A proper rotation of the whole figure (about the world origin), applied to the root: its
    rest rotation and offset, its rotation every frame and its position. Z-up to Y-up is −90°
    about X (+Z goes to +Y, +Y to −Z); never a swap of components, which would mirror the figure.
    """
    from ..motion import Motion
    from ..rotations import quat_apply, quat_from_axis_angle, quat_multiply
    from ..skeleton import Skeleton

    up = str(up).upper().lstrip("+")
    if up == "Y":
        return motion
    if up != "Z":
        raise ManikinError(f"up must be 'Y' or 'Z', got {up!r}")
    q = quat_from_axis_angle(np.array([1.0, 0.0, 0.0]), -math.pi / 2)
    m = to_motion(motion)
    sk = m.skeleton
    root = sk.joints[0]
    new_root = replace(root, offset=tuple(quat_apply(q, np.asarray(root.offset, float))),
                       rest=tuple(quat_multiply(q, np.asarray(root.rest, float))))
    skeleton = Skeleton((new_root,) + tuple(sk.joints[1:]), sk.end_sites, sk.name,
                        dict(sk.metadata))
    rot = m.rotations.copy()
    rot[:, 0] = quat_multiply(q, rot[:, 0])
    tr = None
    if m.translations is not None:
        tr = m.translations.copy()
        tr[:, 0] = skeleton.offsets[0]
    return Motion(skeleton, rot, quat_apply(q, m.root_positions), tr, m.frame_time, m.name,
                  dict(m.metadata))


def convert(src, dst, *, scale: float | None = None, fps: float | None = None,
            up: str = "Y", load_options: dict | None = None,
            save_options: dict | None = None):
    """Read ``src`` (a file or a model name), transform, write ``dst``; returns the Motion written.

    Order: axis change (``up`` is the input's up axis), then ``scale``, then resampling at
    ``fps``.
    """
    m = to_motion(load(src, **(load_options or {})))
    if str(up).upper().lstrip("+") != "Y":
        m = change_up(m, up)
    if scale is not None and scale != 1:
        m = scale_motion(m, scale)
    if fps is not None:
        m = resample(m, fps)
    save(m, dst, **(save_options or {}))
    return m
