"""Load and save by file extension (the one table of formats, ``FORMATS``), and the conversions
``manikin convert`` applies.

Every list of extensions in manikin (the CLI's, the batch's, the studio's) derives from
``FORMATS``. A name that is not a file but a built-in model (``humanoid``, ``dog``,
``humanoid:loa=1``...) loads as that model's ``Skeleton``. Writers take a ``Motion``, a
``Skeleton`` (its rest pose) or an ``animation.Clip``.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import ManikinError

__all__ = ["load", "save", "convert", "to_motion", "scale_motion", "resample", "change_up",
           "Format", "FORMATS", "READ_FORMATS", "WRITE_FORMATS", "CLIP_FORMATS", "STUDIO_FORMATS",
           "Z_UP_TO_Y_UP", "Z_UP_TO_Y_UP_MATRIX"]


@dataclass(frozen=True)
class Format:
    """One file format: what it holds and which functions of ``manikin.io`` read and write it.

    kind: ``"motion"`` (a clip of a figure: BVH, MuJoCo ``qpos`` rows), ``"figure"`` (a character
    with its rest pose and optional animation: H-Anim, glTF) or ``"robot"`` (a kinematic model,
    +Z up: URDF, MJCF). ``reader`` / ``writer``: ``"module:function"`` in ``manikin.io``,
    imported on first use (``None``: not read / not written). ``write_as``: what the writer is
    given: ``"motion"`` (a ``Motion``, a skeleton or clip converted by ``to_motion``), ``"any"``
    (the object as given), ``"figure"`` (a ``Skeleton`` as given, anything else as a ``Motion``).
    ``external``: the reader takes ``allow_external``. ``gzip``: the reader also takes gzip'd
    content under this extension. ``studio``: the studio loads it as a figure; ``studio_export``:
    the label of the studio's export button for it.
    """

    name: str
    kind: str
    reader: str | None
    writer: str | None = None
    write_as: str = "motion"
    external: bool = False
    gzip: bool = False
    studio: bool = False
    studio_export: str | None = None

    def function(self, which: str):
        """The reader (``which="reader"``) or writer, imported."""
        module, name = getattr(self, which).split(":")
        return getattr(importlib.import_module(f".{module}", __package__), name)


_HANIM = dict(kind="figure", reader="hanim:load_hanim", writer="hanim:save_hanim", write_as="any")
_GLTF = dict(kind="figure", reader="gltf:load_gltf", writer="gltf:save_gltf", write_as="any",
             external=True, studio=True)
_MJCF = dict(kind="robot", reader="mjcf:load_mjcf", writer="mjcf:save_mjcf", write_as="figure",
             external=True)

#: extension -> format, the one registry (order: how the lists below and messages show them)
FORMATS: dict[str, Format] = {
    ".bvh": Format("Biovision hierarchy", "motion", "bvh:load_bvh", "bvh:save_bvh",
                   studio=True, studio_export="BVH"),
    ".gltf": Format("glTF 2.0, embedded buffer", **_GLTF, studio_export="glTF"),
    ".glb": Format("glTF 2.0 binary", **_GLTF, studio_export="GLB"),
    ".x3d": Format("H-Anim in X3D 4.0 XML", **_HANIM, gzip=True, studio=True,
                   studio_export="X3D"),
    ".x3dv": Format("H-Anim in X3D ClassicVRML", **_HANIM, gzip=True, studio=True),
    ".wrl": Format("H-Anim 1.1 PROTOs in VRML97", **_HANIM, gzip=True, studio=True),
    ".x3dz": Format("gzip'd X3D XML", "figure", "hanim:load_hanim"),
    ".x3dvz": Format("gzip'd X3D ClassicVRML", "figure", "hanim:load_hanim"),
    ".wrz": Format("gzip'd VRML97", "figure", "hanim:load_hanim"),
    ".urdf": Format("robot description (URDF)", "robot", "urdf:load_urdf", studio=True),
    ".xml": Format("MuJoCo model (MJCF)", **_MJCF),
    ".mjcf": Format("MuJoCo model (MJCF)", **_MJCF),
    ".npy": Format("MuJoCo qpos rows of the MJCF model", "motion", None, "mjcf:save_qpos"),
}

#: extensions ``load`` reads
READ_FORMATS = tuple(e for e, f in FORMATS.items() if f.reader)
#: extensions ``save`` writes
WRITE_FORMATS = tuple(e for e, f in FORMATS.items() if f.writer)
#: clips read and written both (the batch's inputs and ``--to`` choices)
CLIP_FORMATS = tuple(e for e, f in FORMATS.items()
                     if f.reader and f.writer and f.kind in ("motion", "figure"))
#: what the studio loads as a figure (uploads and ``manikin studio FILE``)
STUDIO_FORMATS = tuple(e for e, f in FORMATS.items() if f.studio)

#: the turn of a +Z-up figure (URDF, MJCF, Z-up captures) into manikin's +Y-up world: −90°
#: about X (+Z goes to +Y, +Y to −Z)
Z_UP_TO_Y_UP = (math.cos(-math.pi / 4), math.sin(-math.pi / 4), 0.0, 0.0)
#: the same turn as an exact rotation matrix (for positions)
Z_UP_TO_Y_UP_MATRIX = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))


def _suffix(path) -> str:
    return Path(path).suffix.lower()


def load(path, *, allow_external: bool = True, **options):
    """A ``Motion`` (or ``Skeleton`` for URDF, MJCF and model names) from a file, by its extension.

    ``options`` go to the format's reader (``fps``/``clip`` for H-Anim, ``animation``/``fps``
    for glTF, ``scale`` for BVH). ``allow_external=False`` refuses any file the document
    references (glTF buffers and images other than ``data:`` URIs or the GLB BIN chunk); use
    it for files from strangers (MJCF ``<include>`` is refused too). The other formats read
    no referenced files.
    """
    p = Path(path)
    ext = _suffix(p)
    if not p.exists() and ext not in READ_FORMATS:
        from ..models import load_model

        try:
            return load_model(str(path))
        except ManikinError as exc:
            raise ManikinError(f"{path}: no such file, and not a model name ({exc})") from None
    fmt = FORMATS.get(ext)
    if fmt is None or fmt.reader is None:
        raise ManikinError(f"{p}: unknown file type {ext!r}; readable: "
                           f"{', '.join(READ_FORMATS)} or a model name (humanoid, dog)")
    if fmt.external:
        options["allow_external"] = allow_external
    return fmt.function("reader")(p, **options)


def save(motion, path, **options) -> None:
    """Write a ``Motion`` (or a ``Skeleton``, or an ``animation.Clip``: kept as keys in H-Anim
    and glTF, baked at 30 fps for BVH and MJCF) to ``path`` in the format of its extension.
    MJCF gets the figure as a MuJoCo model and a motion's frames as ``<keyframe>`` keys;
    ``.npy`` the frames as MuJoCo ``qpos`` rows of that model."""
    from ..skeleton import Skeleton

    p = Path(path)
    ext = _suffix(p)
    fmt = FORMATS.get(ext)
    if fmt is None or fmt.writer is None:
        raise ManikinError(f"{p}: cannot write {ext or 'files without an extension'!r}; "
                           f"writable: {', '.join(WRITE_FORMATS)}")
    if fmt.write_as == "motion" or (fmt.write_as == "figure" and not isinstance(motion, Skeleton)):
        motion = to_motion(motion)
    fmt.function("writer")(motion, p, **options)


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
        return Motion.rest(obj, name=obj.name)
    raise ManikinError(f"expected a Motion or a Skeleton, got {type(obj).__name__}")


def clip_skeleton(clip, skeleton, writer: str):
    """The figure a writer gives ``clip``'s keys: ``skeleton`` if given, else the clip's own
    (``writer`` names the writer in the error when there is neither)."""
    sk = skeleton if skeleton is not None else clip.skeleton
    if sk is None:
        raise ManikinError(f"{writer} of clip {clip.name!r}: pass skeleton= (the clip carries "
                           "none)")
    return sk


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
    from ..rotations import quat_apply, quat_multiply
    from ..skeleton import Skeleton

    up = str(up).upper().lstrip("+")
    if up == "Y":
        return motion
    if up != "Z":
        raise ManikinError(f"up must be 'Y' or 'Z', got {up!r}")
    q = np.array(Z_UP_TO_Y_UP)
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
