"""H-Anim (ISO/IEC 19774) humanoids in X3D XML (``.x3d``), ClassicVRML (``.x3dv``) and VRML97
(``.wrl``): read into a ``Motion`` and write from one.

Convention (H-Anim): metres, +Y up, the figure faces +Z. Every joint ``center`` is the joint's
position in the humanoid frame in the default pose, where every joint rotation is the identity;
a joint rotation turns its subtree about its centre, composed as an X3D Transform
(``T(translation) T(center) R T(-center)``). Reading therefore gives a skeleton with identity
rest rotations and offsets ``center - parent center``; the file's joint rotations become the
local rotations of the ``Motion``. Writing bakes a non-identity rest pose in: the centres are the
rest world positions and a joint's X3D rotation is its world rotation relative to the rest pose,
expressed in its parent's rest frame (``W_parent_rest · q · rest⁻¹ · W_parent_rest⁻¹``), so the
world positions are the same in the file as in the ``Motion``.

Animations are read from ``TimeSensor → OrientationInterpolator / PositionInterpolator →
joint`` routes (one TimeSensor is one clip) and written the same way, so the file plays by
itself in an X3D browser.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ManikinWarning, ParseError
from ._limits import check_motion, sample_count
from ._x3d_parse import UNDEFINED_USE, Node, Scene, parse_file

__all__ = ["load_hanim", "load_hanim_clip", "save_hanim", "motion_from_scene"]

HUMANOID_TYPES = {"HAnimHumanoid", "Humanoid"}
JOINT_TYPES = {"HAnimJoint", "Joint"}
SITE_TYPES = {"HAnimSite", "Site"}
_DESCEND = ("children", "skeleton", "humanoidBody", "choice", "level")
_IDENTITY_AA = (0.0, 0.0, 1.0, 0.0)


# ----------------------------------------------------------------------------------------
# helpers


def quat_from_sfrotation(r) -> np.ndarray:
    """wxyz quaternion(s) from X3D SFRotation ``(..., 4)`` = ``(x, y, z, angle)``.

    A zero axis gives the identity (files write ``0 0 0 0``).
    """
    r = np.asarray(r, dtype=np.float64)
    axis = r[..., :3]
    big = np.max(np.abs(axis), axis=-1, keepdims=True)  # scaled first: no overflow, no underflow
    axis = axis / np.where(big > 0, big, 1.0)
    n = np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * r[..., 3:4]
    safe = np.where(n > 0, n, 1.0)
    q = np.concatenate([np.cos(half), np.sin(half) * axis / safe], axis=-1)
    return np.where(n > 0, q, np.array([1.0, 0.0, 0.0, 0.0]))


def sfrotation_from_quat(q) -> np.ndarray:
    """X3D SFRotation ``(..., 4)`` (unit axis, angle in [0, π]) from wxyz quaternion(s)."""
    from ..rotations import quat_to_axis_angle

    axis, angle = quat_to_axis_angle(np.asarray(q, dtype=np.float64))
    axis = np.where((angle < 1e-15)[..., None], np.array([0.0, 0.0, 1.0]), axis)
    return np.concatenate([axis, angle[..., None]], axis=-1)


def _qmul(a, b):
    from ..rotations import quat_multiply

    return quat_multiply(a, b)


def _qconj(q):
    from ..rotations import quat_conjugate

    return quat_conjugate(q)


def _qapply(q, v):
    from ..rotations import quat_apply

    return quat_apply(q, v)


# ----------------------------------------------------------------------------------------
# reading


def load_hanim(path, *, fps: float | None = None, clip: str | None = None,
               humanoid: str | int | None = None, names: str = "file"):
    """Read an H-Anim humanoid from ``.x3d`` (XML), ``.x3dv`` (ClassicVRML) or ``.wrl`` (VRML97).

    fps: sample the clip at this frame rate. ``None``: keep the keys as frames when every
        track of the clip has the same, evenly spaced keys (as manikin writes them), else 30.
    clip: DEF name of the ``TimeSensor`` whose animation to read; default: the one that drives
        the most joints. ``motion.metadata["hanim_clips"]`` lists them.
    humanoid: which humanoid when the file has several (index or ``name``/DEF); default first.
    names: ``"file"`` keeps the file's joint names; ``"hanim2"`` maps H-Anim 1.1 names to the
        HAnim 2.0 ones (``HumanoidRoot`` → ``humanoid_root``) and rejects non-standard names.

    Returns a ``Motion`` (one frame, the file's static pose, when nothing is animated). Geometry,
    skins, scripts and sensors are ignored. Bad files raise ``ParseError`` with file and line.
    """
    scene = parse_file(path)
    return motion_from_scene(scene, fps=fps, clip=clip, humanoid=humanoid, names=names)


class _J:
    __slots__ = ("node", "name", "file_name", "parent", "center", "rotation", "translation",
                 "llimit", "ulimit", "limit_orientation")


def _find_humanoid(scene: Scene, humanoid) -> Node:
    found = [n for n in scene.walk() if n.type in HUMANOID_TYPES]
    if not found:
        raise ParseError("no HAnimHumanoid (or H-Anim 1.1 Humanoid PROTO instance) in the file",
                         scene.path)
    if humanoid is None:
        return found[0]
    if isinstance(humanoid, int):
        if not -len(found) <= humanoid < len(found):
            raise ManikinError(f"{scene.path}: humanoid index {humanoid} out of range; the file "
                               f"has {len(found)}")
        return found[humanoid]
    for h in found:
        if humanoid in (h.def_name, h.string("name")):
            return h
    labels = [h.string("name") or h.def_name for h in found]
    raise ManikinError(f"{scene.path}: no humanoid named {humanoid!r}; the file has {labels}")


def _read_joint(node: Node, parent: int) -> _J:
    j = _J()
    j.node = node
    j.name = node.string("name") or (node.def_name or "")
    if not j.name:
        raise node.error("joint has neither a name nor a DEF name")
    j.parent = parent
    j.center = np.array(node.vector("center", 3, (0.0, 0.0, 0.0)))
    j.rotation = quat_from_sfrotation(node.vector("rotation", 4, _IDENTITY_AA))
    j.translation = np.array(node.vector("translation", 3, (0.0, 0.0, 0.0)))
    scale = node.vector("scale", 3, (1.0, 1.0, 1.0))
    if any(abs(s - 1.0) > 1e-9 for s in scale):
        raise node.error(f"joint {j.name!r}: scaled joints are not supported (scale {scale})",
                         "scale")
    lo = node.floats("llimit", ())
    hi = node.floats("ulimit", ())
    j.llimit = j.ulimit = None
    j.file_name = j.name
    j.limit_orientation = quat_from_sfrotation(node.vector("limitOrientation", 4, _IDENTITY_AA))
    if lo or hi:
        if len(lo) != 3 or len(hi) != 3:
            if any(lo) or any(hi):
                raise node.error(f"joint {j.name!r}: llimit and ulimit need 3 numbers each "
                                 f"(X, Y, Z), got {len(lo)} and {len(hi)}", "llimit")
        elif any(lo) or any(hi):
            if not all(math.isfinite(x) for x in lo + hi):
                raise node.error(f"joint {j.name!r}: limits must be finite", "llimit")
            bad = [k for k in range(3) if lo[k] > hi[k]]
            if bad:
                k = bad[0]
                raise node.error(f"joint {j.name!r}: llimit {lo[k]} > ulimit {hi[k]} on axis "
                                 f"{'XYZ'[k]}", "llimit")
            j.llimit, j.ulimit = lo, hi
    return j


def _dof_of(j: _J, info, root: bool) -> tuple[str, dict]:
    """A read joint's ``(kind, Joint keyword arguments)``: the kind and axis order that the
    humanoid's ``info`` names (``JOINT_INFO``, as manikin writes them), else from its limits:
    the axes with a zero ``llimit``..``ulimit`` range are locked (one left: a hinge, two: a
    universal joint, in X, Y, Z order); else a ball (the root: free). A hinge's axis is turned
    by ``limitOrientation``; limits are read about the joint's axes in its order."""
    lo, hi = j.llimit, j.ulimit
    if info is not None:
        kind, axes = info
    elif lo is not None:
        axes = "".join(c for k, c in enumerate("XYZ") if not (lo[k] == 0.0 and hi[k] == 0.0))
        kind = {1: "hinge", 2: "universal"}.get(len(axes), "ball")
        axes = axes if len(axes) in (1, 2) else "XYZ"
    else:
        kind, axes = "ball", None
    if root:
        kind, axes = "free", (axes if axes and len(axes) == 3 else "XYZ")
    if kind == "fixed":
        return "fixed", {}
    kw = {}
    if axes is not None:
        kw["axes"] = axes
        if lo is not None:
            kw["lower"] = tuple(lo["XYZ".index(c)] for c in axes)
            kw["upper"] = tuple(hi["XYZ".index(c)] for c in axes)
    turned = abs(abs(float(j.limit_orientation[0])) - 1.0) > 1e-12
    if turned and kind == "hinge":
        kw["axes"] = tuple(float(x) for x in _qapply(j.limit_orientation,
                                                       np.array(_LETTER_AXES[axes])))
    elif turned and lo is not None:
        warnings.warn(ManikinWarning(f"{j.node.path}:{j.node.line}: joint {j.name!r}: a "
                                     f"limitOrientation on a {kind} joint is not supported; its "
                                     "limits are read about the joint's own X, Y, Z axes"),
                      stacklevel=4)
    return kind, kw


def _collect(h: Node):
    """Joints (parents first, depth-first) and sites ``(name, parent index, translation)``."""
    joints: list[_J] = []
    sites: list[tuple[str, int, np.ndarray, Node]] = []
    seen: dict[int, int] = {}

    roots = h.nodes("skeleton") + h.nodes("humanoidBody")
    if not any(n.type in JOINT_TYPES for n in roots):
        # no containerField='skeleton': XML joints land in 'children'; else use the joint list
        roots = [n for n in h.nodes("children") if n.type in JOINT_TYPES]
    if not roots:
        listed = [n for n in h.nodes("joints") if n.type in JOINT_TYPES]
        if not listed:
            raise h.error("the humanoid has no joints: its skeleton / humanoidBody field holds "
                          "no HAnimJoint")
        inner = set()
        for n in listed:
            for c in n.nodes("children"):
                inner.add(id(c))
        roots = [n for n in listed if id(n) not in inner]

    for n in h.nodes("joints"):
        if n.type == UNDEFINED_USE:
            raise ParseError(f"USE {n.def_name!r} in the humanoid's joints: no node was "
                             "DEFined with that name before this point", n.path, n.line)
    stack = [(r, -1) for r in reversed(roots)]  # depth first, parents before children
    while stack:
        node, parent = stack.pop()
        if node.type == UNDEFINED_USE:
            raise ParseError(f"USE {node.def_name!r} in the joint hierarchy: no node was "
                             "DEFined with that name before this point", node.path, node.line)
        if node.type in JOINT_TYPES:
            if id(node) in seen:
                raise node.error("the same joint appears twice in the hierarchy (USE of a joint "
                                 "inside the skeleton)")
            j = _read_joint(node, parent)
            seen[id(node)] = len(joints)
            joints.append(j)
            me = len(joints) - 1
            stack.extend((c, me) for c in reversed(node.nodes("children")))
            continue
        if node.type in SITE_TYPES:
            if parent >= 0:
                name = node.string("name") or node.def_name or f"{joints[parent].name}_site"
                t = np.array(node.vector("translation", 3, (0.0, 0.0, 0.0)))
                sites.append((name, parent, t, node))
            continue
        if node.type in HUMANOID_TYPES:
            continue
        stack.extend((c, parent) for f in reversed(_DESCEND) for c in reversed(node.nodes(f)))
    n_roots = sum(1 for j in joints if j.parent < 0)
    if n_roots != 1:
        names = [j.name for j in joints if j.parent < 0]
        raise h.error(f"expected one root joint in the skeleton, got {n_roots}: {names}")
    return joints, sites


def _humanoid_transform(h: Node):
    t = np.array(h.vector("translation", 3, (0.0, 0.0, 0.0)))
    r = quat_from_sfrotation(h.vector("rotation", 4, _IDENTITY_AA))
    c = np.array(h.vector("center", 3, (0.0, 0.0, 0.0)))
    s = h.vector("scale", 3, (1.0, 1.0, 1.0))
    if max(s) - min(s) > 1e-9 * max(abs(x) for x in s) or s[0] <= 0:
        raise h.error(f"only a uniform positive humanoid scale is supported, got {s}", "scale")
    return t, r, c, float(s[0])


def _tracks(scene: Scene, joint_index: dict[int, int]):
    """``{sensor DEF: [(joint index, "rotation"|"translation", interpolator node)]}``."""
    defs = scene.defs
    fraction_src: dict[str, str] = {}
    targets: dict[str, list[tuple[int, str]]] = {}
    for r in scene.routes:
        src = defs.get(r.from_node)
        dst = defs.get(r.to_node)
        if src is None or dst is None:
            continue  # X3D browsers only warn about routes to undefined nodes
        if src.type == "TimeSensor" and r.from_field in ("fraction_changed", "fraction"):
            fraction_src.setdefault(r.to_node, r.from_node)
        elif (src.type in ("OrientationInterpolator", "PositionInterpolator")
              and r.from_field in ("value_changed", "value") and id(dst) in joint_index):
            field = {"set_rotation": "rotation", "rotation": "rotation",
                     "set_translation": "translation", "translation": "translation"}.get(
                r.to_field)
            if field is None:
                continue
            want = "rotation" if src.type == "OrientationInterpolator" else "translation"
            if field != want:
                raise ParseError(f"ROUTE {r.from_node}.{r.from_field} TO {r.to_node}."
                                 f"{r.to_field}: a {src.type} cannot drive {field}",
                                 scene.path, r.line)
            targets.setdefault(r.from_node, []).append((joint_index[id(dst)], field))
    clips: dict[str, list] = {}
    for interp, tgts in targets.items():
        sensor = fraction_src.get(interp)
        if sensor is None:
            continue
        for ji, field in tgts:
            clips.setdefault(sensor, []).append((ji, field, defs[interp]))
    return clips


def _keys(node: Node, width: int):
    key = node.floats("key", ())
    value = node.floats("keyValue", ())
    if len(value) != width * len(key):
        raise node.error(f"keyValue has {len(value)} numbers; {len(key)} keys need "
                         f"{width} × {len(key)} = {width * len(key)}", "keyValue")
    if not all(math.isfinite(x) for x in key):
        raise node.error("key holds NaN or infinite values", "key")
    if not all(math.isfinite(x) for x in value):
        raise node.error("keyValue holds NaN or infinite values", "keyValue")
    k = np.asarray(key, dtype=np.float64)
    if k.size > 1 and np.any(np.diff(k) < 0):
        i = int(np.flatnonzero(np.diff(k) < 0)[0])
        raise node.error(f"keys must not decrease: key[{i + 1}] = {k[i + 1]} < key[{i}] = "
                         f"{k[i]}", "key")
    return k, np.asarray(value, dtype=np.float64).reshape(len(key), width)


def _segment(keys: np.ndarray, f: np.ndarray):
    i = np.clip(np.searchsorted(keys, f, side="right") - 1, 0, len(keys) - 2)
    span = keys[i + 1] - keys[i]
    t = np.where(span > 0, (f - keys[i]) / np.where(span > 0, span, 1.0), 1.0)
    return i, np.clip(t, 0.0, 1.0)


def sample_orientation(keys, quats, fractions) -> np.ndarray:
    """X3D OrientationInterpolator: slerp (shortest path) between keys; clamped outside."""
    from ..rotations import quat_slerp

    f = np.asarray(fractions, dtype=np.float64)
    if len(keys) == 1:
        return np.broadcast_to(quats[0], (*f.shape, 4)).copy()
    i, t = _segment(keys, f)
    return quat_slerp(quats[i], quats[i + 1], t)


def sample_position(keys, values, fractions) -> np.ndarray:
    """X3D PositionInterpolator: linear between keys; clamped outside."""
    f = np.asarray(fractions, dtype=np.float64)
    if len(keys) == 1:
        return np.broadcast_to(values[0], (*f.shape, 3)).copy()
    i, t = _segment(keys, f)
    return values[i] + t[..., None] * (values[i + 1] - values[i])


def motion_from_scene(scene: Scene, *, fps=None, clip=None, humanoid=None, names="file",
                      as_clip: bool = False):
    """The ``Motion`` of one humanoid of a parsed scene (see ``load_hanim``); with
    ``as_clip`` the ``animation.Clip`` of its keys (see ``load_hanim_clip``)."""
    from ..motion import Motion
    from ..skeleton import EndSite, Joint, Skeleton
    from ._hanim_names import ALIASES, HANIM2_NAMES

    if names not in ("file", "hanim2"):
        raise ManikinError(f"names must be 'file' or 'hanim2', got {names!r}")
    if fps is not None and not (fps > 0 and math.isfinite(fps)):
        raise ManikinError(f"fps must be a positive number, got {fps}")
    h = _find_humanoid(scene, humanoid)
    joints, sites = _collect(h)
    for u in scene.undefined:  # outside the joint hierarchy (else _collect raised)
        warnings.warn(ManikinWarning(f"{scene.path}:{u.line}: USE {u.def_name!r}: no node was "
                                     "DEFined with that name before this point; skipped"),
                      stacklevel=3)

    # names
    valid = set(HANIM2_NAMES)
    seen_names: dict[str, Node] = {}
    for j in joints:
        if names == "hanim2":
            new = ALIASES.get(j.name, j.name)
            if new not in valid:
                raise j.node.error(f"unknown H-Anim joint name {j.name!r} (not an HAnim 2.0 "
                                   "name nor an H-Anim 1.1 alias); read with names='file' to "
                                   "keep it", "name")
            j.name = new
        if j.name in seen_names:
            raise j.node.error(f"duplicate joint name {j.name!r} (first at line "
                               f"{seen_names[j.name].line})", "name")
        seen_names[j.name] = j.node

    t_h, r_h, c_h, s_h = _humanoid_transform(h)
    J = len(joints)
    centers = np.array([j.center for j in joints])
    parents = np.array([j.parent for j in joints])
    offsets = centers - np.where(parents[:, None] >= 0, centers[np.maximum(parents, 0)], 0.0)
    offsets[0] = centers[0]

    # skeleton
    sk_joints = []
    kinds = _joint_kinds(h)
    for i, j in enumerate(joints):
        kind, kw = _dof_of(j, kinds.get(j.file_name), root=j.parent < 0)
        sk_joints.append(Joint(j.name, None if j.parent < 0 else joints[j.parent].name,
                               tuple(offsets[i]), kind, **kw))
    end_sites = []
    used = {j.name for j in joints}  # a site named like a joint gets a unique name
    for name, pi, t, _node in sites:
        base, k = name, 2
        while name in used:
            name = f"{base}_{k}"
            k += 1
        used.add(name)
        end_sites.append(EndSite(name, joints[pi].name, tuple(t - centers[pi])))
    skeleton = Skeleton(tuple(sk_joints), tuple(end_sites), h.string("name") or "",
                        {"hanim_version": h.string("version"), "source": scene.encoding})

    # animation
    joint_index = {id(j.node): i for i, j in enumerate(joints)}
    clips = _tracks(scene, joint_index)
    static_rot = np.array([j.rotation for j in joints])
    static_tr = np.array([j.translation for j in joints])
    chosen = None
    if clips:
        if clip is not None:
            if clip not in clips:
                raise ManikinError(f"{scene.path}: no clip {clip!r}; clips that drive joints: "
                                   f"{', '.join(clips)}")
            chosen = clip
        else:
            def size(c):  # most tracks, then the longest cycle, then the first
                cyc = scene.defs[c].floats("cycleInterval", (1.0,))
                return (len(clips[c]), cyc[0] if len(cyc) == 1 else 0.0)

            chosen = max(clips, key=size)
    cycle, loop = 0.0, False
    if chosen is None:
        fractions = np.zeros(1)
        frame_time = 1.0 / (fps or 30.0)
        tracks = []
    else:
        sensor = scene.defs[chosen]
        cycle = sensor.floats("cycleInterval", (1.0,))
        if len(cycle) != 1 or not (cycle[0] > 0 and math.isfinite(cycle[0])):
            raise sensor.error(f"cycleInterval must be one positive number, got {cycle}",
                               "cycleInterval")
        cycle = cycle[0]
        loop = sensor.boolean("loop", False)
        tracks = []
        for ji, field, node in clips[chosen]:
            k, v = _keys(node, 4 if field == "rotation" else 3)
            if len(k):
                tracks.append((ji, field, k, v))
        key_sets = [t[2] for t in tracks]
        uniform = (fps is None and key_sets and len(key_sets[0]) >= 2
                   and all(len(k) == len(key_sets[0]) and np.array_equal(k, key_sets[0])
                           for k in key_sets))
        if uniform:
            d = np.diff(key_sets[0])
            uniform = bool(d[0] > 0 and np.allclose(d, d[0], rtol=1e-6, atol=0))
        if uniform:
            fractions = key_sets[0].copy()
            frame_time = cycle * float(np.mean(np.diff(fractions)))
        else:
            rate = fps or 30.0
            n = sample_count(cycle, rate, J, scene.path, f"TimeSensor {chosen!r} cycleInterval")
            fractions = np.arange(n) / (rate * cycle)
            frame_time = 1.0 / rate
    meta = {"hanim_clips": list(clips), "hanim_clip": chosen, "source_format": scene.encoding,
            "hanim_version": h.string("version")}
    if as_clip:
        return _clip_of(skeleton, centers, offsets, static_rot, static_tr, tracks, cycle, loop,
                        (t_h, r_h, c_h, s_h), chosen or h.string("name") or "")
    T = len(fractions)
    rotations = np.broadcast_to(static_rot, (T, J, 4)).copy()
    trans = np.broadcast_to(static_tr, (T, J, 3)).copy()
    for ji, field, k, v in tracks:
        if field == "rotation":
            rotations[:, ji] = sample_orientation(k, quat_from_sfrotation(v), fractions)
        else:
            trans[:, ji] = sample_position(k, v, fractions)
    root_positions = centers[0] + trans[:, 0]
    translations = None
    if J > 1 and np.any(trans[:, 1:] != 0):
        translations = offsets[None] + trans
        translations[:, 0] = offsets[0]

    # the humanoid's own transform: world = t + c + s R (x - c)
    if s_h != 1.0 or np.any(t_h) or np.any(r_h[1:]):
        skeleton = skeleton.scaled(s_h) if s_h != 1.0 else skeleton
        root_positions = t_h + c_h + s_h * _qapply(r_h, root_positions - c_h)
        rotations[:, 0] = _qmul(r_h, rotations[:, 0])
        if translations is not None:
            translations = translations * s_h
            translations[:, 0] = skeleton.offsets[0]
    return check_motion(Motion(skeleton, rotations, root_positions, translations, frame_time,
                               name=h.string("name") or "", metadata=meta), scene.path)


def load_hanim_clip(path, *, clip: str | None = None, humanoid: str | int | None = None,
                    names: str = "file"):
    """The keys of an H-Anim file's animation as an ``animation.Clip`` (nothing resampled).

    One ``RotationTrack`` (slerp, as X3D OrientationInterpolator) or ``TranslationTrack``
    (linear, as PositionInterpolator) per routed interpolator, at the key times ``key ×
    cycleInterval``; one-key tracks hold the static rotation / translation of joints the clip
    does not animate. A repeated key (an X3D jump) is moved 1e-9 × cycleInterval later, as
    tracks need strictly increasing times. The clip carries the skeleton; its ``duration`` is
    the cycle and ``loop`` the TimeSensor's. Options as ``load_hanim``.
    """
    scene = parse_file(path)
    return motion_from_scene(scene, clip=clip, humanoid=humanoid, names=names, as_clip=True)


def _clip_of(skeleton, centers, offsets, static_rot, static_tr, tracks, cycle, loop,
             humanoid_transform, name):
    from ..animation import Clip, RotationTrack, TranslationTrack

    t_h, r_h, c_h, s_h = humanoid_transform
    moved = s_h != 1.0 or bool(np.any(t_h)) or bool(np.any(r_h[1:]))
    if s_h != 1.0:
        skeleton = skeleton.scaled(s_h)
    names = skeleton.names
    out = []
    have = set()
    for ji, field, k, v in tracks:
        times = np.asarray(k, dtype=np.float64) * cycle
        for i in range(1, len(times)):  # equal keys: a jump; tracks need increasing times
            if times[i] <= times[i - 1]:
                times[i] = times[i - 1] + 1e-9 * max(cycle, 1.0)
        if field == "rotation":
            q = quat_from_sfrotation(v)
            if ji == 0 and moved:
                q = _qmul(r_h, q)
            out.append(RotationTrack(names[ji], times, q, "slerp"))
        else:
            if ji == 0:
                val = centers[0] + v
                if moved:
                    val = t_h + c_h + s_h * _qapply(r_h, val - c_h)
            else:
                val = (offsets[ji] + v) * s_h
            out.append(TranslationTrack(names[ji], times, val, "linear"))
        have.add((field, ji))
    for ji in range(len(names)):  # the static pose of joints the clip leaves alone
        q = static_rot[ji]
        if ji == 0 and moved:
            q = _qmul(r_h, q)
        if ("rotation", ji) not in have and np.any(np.abs(q[1:]) > 0):
            out.append(RotationTrack(names[ji], [0.0], q[None], "slerp"))
        t = static_tr[ji]
        if ("translation", ji) not in have and (np.any(t) or (ji == 0 and moved)):
            val = (centers[0] + t) if ji == 0 else offsets[ji] + t
            if ji == 0 and moved:
                val = t_h + c_h + s_h * _qapply(r_h, val - c_h)
            elif ji != 0:
                val = val * s_h
            out.append(TranslationTrack(names[ji], [0.0], val[None], "linear"))
    return Clip(name, out, duration=cycle if cycle > 0 else None, loop=loop and cycle > 0,
                skeleton=skeleton)


# ----------------------------------------------------------------------------------------
# writing

class _W:
    """A node to write: type, DEF name, fields ``[(name, kind, value)]``; ``use`` for USE."""

    __slots__ = ("type", "def_name", "fields", "use")

    def __init__(self, type_: str, def_name: str | None = None, use: bool = False):
        self.type = type_
        self.def_name = def_name
        self.fields: list[tuple[str, str, object]] = []
        self.use = use

    def add(self, name: str, kind: str, value) -> _W:
        self.fields.append((name, kind, value))
        return self

    def as_use(self) -> _W:
        return _W(self.type, self.def_name, use=True)


def _fmt(values, precision: int) -> str:
    out = []
    for x in np.asarray(values, dtype=np.float64).ravel():
        s = f"{x:.{precision}g}"
        out.append("0" if s in ("-0", "0") else s)
    return " ".join(out)


_FIXED_DEFS = ("hanim_Humanoid", "hanim_Clock", "hanim_FrontView", "hanim_BoneAppearance")


class _Defs:
    """Unique DEF names: ``hanim_<name>`` with unsafe characters replaced; the fixed names
    (humanoid, clock, viewpoint, appearance) are reserved first."""

    def __init__(self):
        self.used = set(_FIXED_DEFS)

    def new(self, label: str, prefix: str = "hanim_") -> str:
        d = prefix + re.sub(r"[^A-Za-z0-9_]", "_", label)
        base, k = d, 2
        while d in self.used:
            d = f"{base}_{k}"
            k += 1
        self.used.add(d)
        return d


def _align_y(d: np.ndarray) -> np.ndarray:
    """SFRotation turning +Y onto direction ``d``."""
    n = np.linalg.norm(d)
    if n < 1e-12:
        return np.array(_IDENTITY_AA)
    u = d / n
    axis = np.cross([0.0, 1.0, 0.0], u)
    s = np.linalg.norm(axis)
    c = float(np.clip(u[1], -1.0, 1.0))
    if s < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0 if c > 0 else math.pi])
    return np.concatenate([axis / s, [math.atan2(s, c)]])


def _hanim_frames(motion):
    """Rest centres and per-frame X3D rotations / translations of every joint (see module)."""
    from ..kinematics import forward_kinematics

    sk = motion.skeleton
    rest = sk.rest_pose()
    w_rest, p_rest = forward_kinematics(sk, rest.rotations, rest.root_position)
    par = sk.parents
    wp_rest = np.where(par[:, None] >= 0, w_rest[np.maximum(par, 0)],
                       np.array([1.0, 0.0, 0.0, 0.0]))
    q = motion.rotations
    x3d_rot = _qmul(_qmul(wp_rest, q), _qmul(_qconj(sk.rest_rotations), _qconj(wp_rest)))
    T, J = q.shape[:2]
    x3d_tr = np.zeros((T, J, 3))
    if motion.translations is not None:
        x3d_tr = _qapply(wp_rest, motion.translations - sk.offsets)
    x3d_tr[:, 0] = motion.root_positions - p_rest[0]
    return w_rest, p_rest, x3d_rot, x3d_tr


def _motion_animation(motion):
    """Static X3D joint fields and interpolator keys of a Motion (one key per frame)."""
    w_rest, p_rest, x3d_rot, x3d_tr = _hanim_frames(motion)
    T, J = x3d_rot.shape[:2]
    anim = []
    if T >= 2:
        keys = np.arange(T) / (T - 1)
        for i in range(J):
            r = x3d_rot[:, i]
            if np.any(np.abs(np.abs(np.sum(r * r[0], axis=-1)) - 1.0) > 1e-13):
                anim.append((i, "rotation", keys, r))
            t = x3d_tr[:, i]
            if np.any(np.abs(t - t[0]) > 0):
                anim.append((i, "translation", keys, t))
    return x3d_rot[0], x3d_tr[0], anim, (T - 1) * motion.frame_time


def _clip_animation(clip, sk, fps: float = 30.0):
    """Static X3D joint fields and interpolator keys of an ``animation.Clip``: slerp / linear
    tracks at their own keys, step tracks as repeated keys (X3D jumps), other methods sampled
    at ``fps`` (plus their keys)."""
    from ..kinematics import forward_kinematics

    rest = sk.rest_pose()
    w_rest, p_rest = forward_kinematics(sk, rest.rotations, rest.root_position)
    par = sk.parents
    wp_rest = np.where(par[:, None] >= 0, w_rest[np.maximum(par, 0)],
                       np.array([1.0, 0.0, 0.0, 0.0]))
    J = len(sk.names)
    static_rot = np.tile([1.0, 0.0, 0.0, 0.0], (J, 1))
    static_tr = np.zeros((J, 3))
    duration = float(clip.duration)
    anim = []
    for track in clip.tracks:
        j = sk.index(track.joint)
        times = np.asarray(track.times, dtype=np.float64)
        method = track.interpolation
        if method in ("linear", "slerp"):
            values = np.asarray(track.values, dtype=np.float64)
        elif method == "step":
            times = np.repeat(times, 2)[1:]
            values = np.repeat(np.asarray(track.values, dtype=np.float64), 2, axis=0)[:-1]
        else:
            grid = np.arange(math.floor(times[0] * fps), math.ceil(times[-1] * fps) + 1) / fps
            times = np.unique(np.concatenate([times, grid[(grid > times[0])
                                                          & (grid < times[-1])]]))
            values = np.asarray(track(times), dtype=np.float64)
        if track.kind == "rotation":
            x3d = _qmul(_qmul(wp_rest[j], values),
                        _qconj(_qmul(wp_rest[j], sk.rest_rotations[j])))
            field = "rotation"
            static_rot[j] = np.asarray(track(np.array([0.0])), dtype=np.float64)[0]
            static_rot[j] = _qmul(_qmul(wp_rest[j], static_rot[j]),
                                  _qconj(_qmul(wp_rest[j], sk.rest_rotations[j])))
        else:
            v0 = np.asarray(track(np.array([0.0])), dtype=np.float64)[0]
            if j == 0:
                x3d = values - p_rest[0]
                static_tr[j] = v0 - p_rest[0]
            else:
                x3d = _qapply(wp_rest[j], values - sk.offsets[j])
                static_tr[j] = _qapply(wp_rest[j], v0 - sk.offsets[j])
            field = "translation"
        if duration > 0 and len(times) >= 2:
            anim.append((j, field, times / duration, x3d))
    return static_rot, static_tr, anim, duration


#: prefix of the humanoid ``info`` strings that name a joint's kind and axis order:
#: ``"manikin_joint=hinge X l_elbow"`` (H-Anim's ``info`` holds ``tag=value`` strings)
JOINT_INFO = "manikin_joint="
_LETTER_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


class _Dof:
    """How a joint's degrees of freedom are written: kind, axis letters (in the joint's order),
    ``llimit`` / ``ulimit`` about X, Y, Z (zero ranges on the locked axes; ``None`` when a used
    axis has an open limit) and a ``limitOrientation`` (axis-angle) or ``None``."""

    __slots__ = ("kind", "axes", "llimit", "ulimit", "orientation")


def _joint_dof(sk, i, w_rest) -> _Dof | None:
    """The ``_Dof`` of joint ``i`` (world rest rotation ``w_rest``), or ``None`` when the file
    cannot say it (a prismatic joint, or axes not along the file's X, Y, Z: only a hinge's
    axis is carried then, by ``limitOrientation`` turning X onto it)."""
    kind = sk.kinds[i]
    n = int(sk.n_axes[i])
    if kind not in ("hinge", "universal", "ball", "free", "fixed"):
        return None
    d = _Dof()
    d.kind, d.orientation = kind, None
    d.llimit = d.ulimit = None
    if kind == "fixed" or n == 0:
        d.kind, d.axes = "fixed", "-"
        d.llimit = d.ulimit = [0.0, 0.0, 0.0]
        return d
    axes = _qapply(np.broadcast_to(w_rest, (n, 4)), sk.axes[i, :n])  # in the file's frame
    letters = ""
    for a in axes:
        hit = [c for c, v in _LETTER_AXES.items() if np.allclose(a, v, atol=1e-9)]
        letters += hit[0] if hit else "?"
    lo, hi = sk.lower[i, :n], sk.upper[i, :n]
    limited = bool(np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)))
    if "?" in letters:
        if kind != "hinge":
            return None
        x = np.array([1.0, 0.0, 0.0])
        a = axes[0] / np.linalg.norm(axes[0])
        c = float(np.clip(np.dot(x, a), -1.0, 1.0))
        k = np.cross(x, a)
        k = k / np.linalg.norm(k) if np.linalg.norm(k) > 1e-12 else np.array([0.0, 0.0, 1.0])
        d.orientation = [*k, math.acos(c)]
        letters = "X"
    d.axes = letters
    if limited:
        d.llimit, d.ulimit = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for k, c in enumerate(letters):
            d.llimit["XYZ".index(c)] = float(lo[k])
            d.ulimit["XYZ".index(c)] = float(hi[k])
    return d


def _joint_kinds(h: Node) -> dict:
    """``{joint name: (kind, axis letters)}`` from the humanoid's ``info`` (``JOINT_INFO``)."""
    out = {}
    for text in _strings(h, "info"):
        if not text.startswith(JOINT_INFO):
            continue
        parts = text[len(JOINT_INFO):].split(" ", 2)
        if len(parts) != 3 or parts[0] not in ("hinge", "universal", "ball", "free", "fixed"):
            raise h.error(f"info {text!r}: expected '{JOINT_INFO}<kind> <axes> <joint name>'",
                          "info")
        kind, axes, name = parts
        if kind == "fixed":
            axes = ""
        elif not axes or any(c not in "XYZ" for c in axes) or len(set(axes)) != len(axes) or (
                len(axes) != {"hinge": 1, "universal": 2}.get(kind, 3)):
            raise h.error(f"info {text!r}: axes {axes!r} do not fit a {kind} joint", "info")
        out[name] = (kind, axes)
    return out


def _strings(node: Node, name: str) -> list[str]:
    """The strings of an MFString field (XML attribute text or ClassicVRML tokens)."""
    value = node.fields.get(name)
    if value is None:
        return []
    if isinstance(value, str):
        return [re.sub(r"\\(.)", r"\1", m.group(1))
                for m in re.finditer(r'"((?:[^"\\]|\\.)*)"', value)]
    return [v for v in value if isinstance(v, str)]


def _build_scene(sk, static_rot, static_tr, anim, duration, name: str, precision: int,
                 loop: bool, vrml97: bool):
    """The nodes to write: (top-level nodes, routes). ``anim``: ``(joint index, "rotation" |
    "translation", key fractions, X3D values (quaternions / vectors))``."""
    from ..kinematics import forward_kinematics

    rest = sk.rest_pose()
    w_rest, p_rest = forward_kinematics(sk, rest.rotations, rest.root_position)
    J = len(sk.names)
    registry = _Defs()
    defs = [registry.new(n) for n in sk.names]
    sites_pos = []
    if sk.end_site_names:
        sites_pos = p_rest[sk.end_site_parents] + _qapply(w_rest[sk.end_site_parents],
                                                          sk.end_site_offsets)
    lo = np.min(p_rest, axis=0)
    hi = np.max(p_rest, axis=0)
    if len(sites_pos):
        lo = np.minimum(lo, np.min(sites_pos, axis=0))
        hi = np.maximum(hi, np.max(sites_pos, axis=0))
    size = float(np.max(hi - lo)) or 1.0
    radius = 0.012 * size
    f = lambda v: _fmt(v, precision)  # noqa: E731

    appearance = _W("Appearance", "hanim_BoneAppearance").add(
        "material", "node", _W("Material").add("diffuseColor", "sf", "0.8 0.6 0.45"))
    first_appearance = [True]

    def shape(geometry: _W) -> _W:
        if first_appearance[0]:
            first_appearance[0] = False
            app = appearance
        else:
            app = appearance.as_use()
        return _W("Shape").add("appearance", "node", app).add("geometry", "node", geometry)

    children_of = [[] for _ in range(J)]
    for i in range(1, J):
        children_of[sk.parents[i]].append(i)
    sites_of = [[] for _ in range(J)]
    for e, pi in enumerate(sk.end_site_parents):
        sites_of[int(pi)].append(e)

    kinds: list[str] = []  # "manikin_joint=<kind> <axes> <name>" for the humanoid's info
    joint_nodes: list[_W] = []
    segment_nodes: list[_W] = []
    site_nodes: list[_W] = []
    for i in range(J):
        jn = _W("HAnimJoint", defs[i])
        joint_nodes.append(jn)
    for i in range(J):
        jn = joint_nodes[i]
        jn.add("name", "str", sk.names[i]).add("center", "sf", f(p_rest[i]))
        r0 = sfrotation_from_quat(static_rot[i])
        if r0[3] != 0:
            jn.add("rotation", "sf", f(r0))
        if np.any(static_tr[i]):
            jn.add("translation", "sf", f(static_tr[i]))
        dof = _joint_dof(sk, i, w_rest[i])
        if dof is not None:
            kinds.append(f"{JOINT_INFO}{dof.kind} {dof.axes} {sk.names[i]}")
            if dof.llimit is not None:
                jn.add("llimit", "mf", f(dof.llimit)).add("ulimit", "mf", f(dof.ulimit))
            if dof.orientation is not None:
                jn.add("limitOrientation", "sf", f(dof.orientation))
        # the segment: a thin cylinder along each bone, a small ball at a leaf
        seg = _W("HAnimSegment", registry.new(sk.names[i], "hanim_seg_"))
        seg.add("name", "str", f"{sk.names[i]}_segment")
        pieces = []
        ends = [p_rest[c] for c in children_of[i]] + [sites_pos[e] for e in sites_of[i]]
        for end in ends:
            d = end - p_rest[i]
            length = float(np.linalg.norm(d))
            if length < 1e-9:
                continue
            tf = _W("Transform").add("translation", "sf", f(p_rest[i] + d / 2)).add(
                "rotation", "sf", f(_align_y(d)))
            tf.add("children", "nodes", [shape(_W("Cylinder").add("radius", "sf", f([radius]))
                                               .add("height", "sf", f([length])))])
            pieces.append(tf)
        if not pieces:
            tf = _W("Transform").add("translation", "sf", f(p_rest[i]))
            tf.add("children", "nodes", [shape(_W("Sphere").add("radius", "sf",
                                                                 f([1.5 * radius])))])
            pieces.append(tf)
        seg.add("children", "nodes", pieces)
        segment_nodes.append(seg)
        kids: list[_W] = [seg]
        for e in sites_of[i]:
            sn = _W("HAnimSite", registry.new(sk.end_site_names[e], "hanim_site_"))
            sn.add("name", "str", sk.end_site_names[e]).add("translation", "sf",
                                                              f(sites_pos[e]))
            site_nodes.append(sn)
            kids.append(sn)
        kids += [joint_nodes[c] for c in children_of[i]]
        jn.add("children", "nodes", kids)

    hum = _W("HAnimHumanoid", "hanim_Humanoid")
    hum.add("name", "str", name)
    if kinds:
        hum.add("info", "mfstr", kinds)
    if vrml97:
        hum.add("version", "str", "1.1")
        hum.add("humanoidBody", "nodes", [joint_nodes[0]])
    else:
        hum.add("version", "str", "2.0").add("skeletalConfiguration", "str", "BASIC")
        hum.add("skeleton", "nodes", [joint_nodes[0]])
    hum.add("joints", "nodes", [j.as_use() for j in joint_nodes])
    hum.add("segments", "nodes", [s.as_use() for s in segment_nodes])
    if site_nodes:
        hum.add("sites", "nodes", [s.as_use() for s in site_nodes])

    centre = (lo + hi) / 2
    top: list[_W] = [
        _W("WorldInfo").add("title", "str", name or "manikin humanoid").add(
            "info", "mfstr", ["written by manikin", f"duration {duration!r} s"]),
        _W("NavigationInfo").add("type", "mfstr", ["EXAMINE", "ANY"]),
        _W("Viewpoint", "hanim_FrontView").add("description", "str", "Front").add(
            "position", "sf", f(centre + np.array([0.0, 0.0, 2.2 * size]))),
        hum,
    ]
    routes = []
    if anim:
        clock = _W("TimeSensor", "hanim_Clock").add("cycleInterval", "sf", f([duration])).add(
            "loop", "bool", bool(loop))
        top.append(clock)
        shared: dict[int, str] = {}
        for i, field, fractions, values in anim:
            key = shared.get(id(fractions))
            if key is None:
                key = shared[id(fractions)] = f(fractions)
            if field == "rotation":
                d = registry.new(f"{defs[i]}_RotInterp", "")
                top.append(_W("OrientationInterpolator", d).add("key", "mf", key).add(
                    "keyValue", "mf", f(sfrotation_from_quat(values))))
                routes += [("hanim_Clock", "fraction_changed", d, "set_fraction"),
                           (d, "value_changed", defs[i], "set_rotation")]
            else:
                d = registry.new(f"{defs[i]}_PosInterp", "")
                top.append(_W("PositionInterpolator", d).add("key", "mf", key).add(
                    "keyValue", "mf", f(values)))
                routes += [("hanim_Clock", "fraction_changed", d, "set_fraction"),
                           (d, "value_changed", defs[i], "set_translation")]
    return top, routes


_DEFAULT_CONTAINER = {"Box": "geometry", "Cylinder": "geometry", "Sphere": "geometry",
                      "Appearance": "appearance", "Material": "material"}


def _xml(top, routes, name: str) -> str:
    from xml.sax.saxutils import quoteattr

    from .. import __version__

    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           '<!DOCTYPE X3D PUBLIC "ISO//Web3D//DTD X3D 4.0//EN" '
           '"https://www.web3d.org/specifications/x3d-4.0.dtd">',
           "<X3D profile='Immersive' version='4.0' "
           "xmlns:xsd='http://www.w3.org/2001/XMLSchema-instance' "
           "xsd:noNamespaceSchemaLocation='https://www.web3d.org/specifications/x3d-4.0.xsd'>",
           "  <head>",
           "    <component name='HAnim' level='1'/>",
           f"    <meta name='title' content={quoteattr(name or 'humanoid')}/>",
           f"    <meta name='generator' content={quoteattr('manikin ' + __version__)}/>",
           "  </head>",
           "  <Scene>"]

    # depth first without recursion: a stack of nodes to write and closing tags
    todo: list = [(n, "children", 2) for n in reversed(top)]
    while todo:
        item = todo.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        node, container, depth = item
        pad = "  " * depth
        attrs = []
        cf = "" if container == _DEFAULT_CONTAINER.get(node.type, "children") else (
            f" containerField='{container}'")
        if node.use:
            out.append(f"{pad}<{node.type} USE='{node.def_name}'{cf}/>")
            continue
        if node.def_name:
            attrs.append(f"DEF='{node.def_name}'")
        kids = []
        for fname, kind, value in node.fields:
            if kind in ("node", "nodes"):
                kids += [(fname, v) for v in (value if kind == "nodes" else [value])]
            elif kind == "str":
                attrs.append(f"{fname}={quoteattr(value)}")
            elif kind == "mfstr":
                text = " ".join(_quote(s) for s in value)
                attrs.append(f"{fname}={quoteattr(text)}")
            elif kind == "bool":
                attrs.append(f"{fname}='{'true' if value else 'false'}'")
            else:
                attrs.append(f"{fname}='{value}'")
        head = f"{pad}<{node.type}" + "".join(" " + a for a in attrs) + cf
        if not kids:
            out.append(head + "/>")
            continue
        out.append(head + ">")
        todo.append(f"{pad}</{node.type}>")
        todo.extend((k, fname, depth + 1) for fname, k in reversed(kids))

    for a, af, b, bf in routes:
        out.append(f"    <ROUTE fromNode='{a}' fromField='{af}' toNode='{b}' toField='{bf}'/>")
    out += ["  </Scene>", "</X3D>", ""]
    return "\n".join(out)


_VRML97_TYPES = {"HAnimHumanoid": "Humanoid", "HAnimJoint": "Joint", "HAnimSegment": "Segment",
                 "HAnimSite": "Site"}


def _proto(name: str, interface: str, node: str, forwarded: tuple, children: str = "") -> str:
    """A VRML97 PROTO declaration: its interface (field lines) and a body ``node`` that takes
    each of ``forwarded`` from the interface (``f IS f``), then ``children`` lines."""
    body = "".join(f"    {f} IS {f}\n" for f in forwarded)
    return f"PROTO {name} [\n{interface}] {{\n  {node} {{\n{body}{children}  }}\n}}\n"


# the interface and forwarded fields of the grouping nodes (Joint, Segment, Site)
_GROUPING_FIELDS = """\
  field SFVec3f bboxCenter 0 0 0
  field SFVec3f bboxSize -1 -1 -1
  exposedField MFNode children [ ]
  eventIn MFNode addChildren
  eventIn MFNode removeChildren
"""
_BBOX = ("bboxCenter", "bboxSize")
_GROUPING = (*_BBOX, "children", "addChildren", "removeChildren")
_TRANSFORM = ("translation", "rotation", "center", "scale", "scaleOrientation", *_BBOX)

_VRML97_PROTOS = "".join([
    _proto("Humanoid", """\
  exposedField SFString name ""
  exposedField SFString version "1.1"
  exposedField MFString info [ ]
  exposedField SFVec3f translation 0 0 0
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f center 0 0 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  field SFVec3f bboxCenter 0 0 0
  field SFVec3f bboxSize -1 -1 -1
  exposedField MFNode humanoidBody [ ]
  exposedField MFNode joints [ ]
  exposedField MFNode segments [ ]
  exposedField MFNode sites [ ]
  exposedField MFNode viewpoints [ ]
""", "Transform", _TRANSFORM, """\
    children [
      Group { children IS viewpoints }
      Group { children IS humanoidBody }
    ]
"""),
    _proto("Joint", """\
  exposedField SFString name ""
  exposedField SFVec3f center 0 0 0
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f translation 0 0 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField MFFloat llimit [ ]
  exposedField MFFloat ulimit [ ]
  exposedField SFRotation limitOrientation 0 0 1 0
  exposedField MFFloat stiffness [ 0 0 0 ]
  exposedField MFInt32 skinCoordIndex [ ]
  exposedField MFFloat skinCoordWeight [ ]
""" + _GROUPING_FIELDS, "Transform", (*_TRANSFORM, *_GROUPING[2:])),
    _proto("Segment", """\
  exposedField SFString name ""
  exposedField SFFloat mass 0
  exposedField SFVec3f centerOfMass 0 0 0
  exposedField MFFloat momentsOfInertia [ 0 0 0 0 0 0 0 0 0 ]
""" + _GROUPING_FIELDS + """\
  exposedField SFNode coord NULL
  exposedField MFNode displacers [ ]
""", "Group", _GROUPING),
    _proto("Site", """\
  exposedField SFString name ""
  exposedField SFVec3f translation 0 0 0
  exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f scale 1 1 1
  exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField SFVec3f center 0 0 0
""" + _GROUPING_FIELDS, "Transform", ("translation", "rotation", "scale", "scaleOrientation",
                                      "center", *_GROUPING)),
])


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _classic(top, routes, name: str, vrml97: bool) -> str:
    from .. import __version__

    if vrml97:
        out = ["#VRML V2.0 utf8", f"# {name or 'humanoid'}: H-Anim 1.1 humanoid written by "
               f"manikin {__version__}", "", _VRML97_PROTOS]
    else:
        out = ["#X3D V4.0 utf8", "PROFILE Immersive", "COMPONENT HAnim:1",
               f"META \"title\" {_quote(name or 'humanoid')}",
               f"META \"generator\" {_quote('manikin ' + __version__)}", ""]

    # depth first without recursion: a stack of nodes to write and of finished lines
    todo: list = [(n, 0, "") for n in reversed(top)]
    while todo:
        item = todo.pop()
        if isinstance(item, str):
            out.append(item)
            continue
        node, depth, prefix = item
        pad = "  " * depth
        ntype = _VRML97_TYPES.get(node.type, node.type) if vrml97 else node.type
        if node.use:
            out.append(f"{pad}{prefix}USE {node.def_name}")
            continue
        d = f"DEF {node.def_name} " if node.def_name else ""
        out.append(f"{pad}{prefix}{d}{ntype} {{")
        parts: list = []
        for fname, kind, value in node.fields:
            if kind == "node":
                parts.append((value, depth + 1, f"{fname} "))
            elif kind == "nodes":
                parts.append(f"{pad}  {fname} [")
                parts += [(v, depth + 2, "") for v in value]
                parts.append(f"{pad}  ]")
            elif kind == "str":
                parts.append(f"{pad}  {fname} {_quote(value)}")
            elif kind == "mfstr":
                parts.append(f"{pad}  {fname} [ {' '.join(_quote(s) for s in value)} ]")
            elif kind == "bool":
                parts.append(f"{pad}  {fname} {'TRUE' if value else 'FALSE'}")
            elif kind == "mf":
                parts.append(f"{pad}  {fname} [ {value} ]")
            else:
                parts.append(f"{pad}  {fname} {value}")
        parts.append(f"{pad}}}")
        todo.extend(reversed(parts))

    for a, af, b, bf in routes:
        out.append(f"ROUTE {a}.{af} TO {b}.{bf}")
    out.append("")
    return "\n".join(out)


_ENCODINGS = {".x3d": "xml", ".x3dv": "classic", ".wrl": "vrml97"}


def save_hanim(motion, path, *, encoding: str | None = None, name: str | None = None,
               loop: bool | None = None, precision: int = 10, skeleton=None,
               fps: float = 30.0) -> None:
    """Write a ``Motion`` (or a ``Skeleton``, as its rest pose, or an ``animation.Clip``) as
    an H-Anim humanoid.

    encoding: ``"xml"`` (X3D 4.0 XML, HAnim 2.0 nodes), ``"classic"`` (X3D 4.0 ClassicVRML) or
        ``"vrml97"`` (VRML97 with the H-Anim 1.1 Humanoid / Joint / Segment / Site PROTOs
        declared in the file); default from the extension ``.x3d`` / ``.x3dv`` / ``.wrl``.
    name: the humanoid's name (default: the motion's or skeleton's name).
    loop: whether the TimeSensor loops (default: yes for a Motion, the clip's flag for a
        Clip). precision: significant digits of the numbers.
    A Clip keeps its keys: slerp / linear tracks become interpolators at their own key times,
    step tracks repeated keys (X3D jumps), other methods are sampled at ``fps`` (and their
    keys); ``skeleton=`` when the clip carries none; the TimeSensor cycle is its duration.

    Each joint gets an HAnimSegment with a thin cylinder along every bone, so viewers show the
    figure; every joint is listed in the humanoid's ``joints`` field; joints whose rotation
    (translation) changes get an OrientationInterpolator (PositionInterpolator) with one key per
    frame, driven by one looping TimeSensor. The file is written atomically.
    """
    from ..animation import Clip
    from ..motion import Motion
    from ..skeleton import Skeleton
    from .formats import clip_skeleton

    p = Path(path)
    clip = None
    if isinstance(motion, Clip):
        clip = motion
        sk = clip_skeleton(clip, skeleton, "save_hanim")
        if not (isinstance(fps, (int, float)) and fps > 0 and math.isfinite(fps)):
            raise ManikinError(f"fps must be a positive number, got {fps!r}")
        motion = Motion(sk, sk.rest_rotations[None].copy(), sk.offsets[:1].copy(),
                        name=clip.name)
    if isinstance(motion, Motion) and motion.n_frames == 0:  # a skeleton-only file
        motion = motion.skeleton
    if isinstance(motion, Skeleton):
        motion = Motion.rest(motion)
    if not isinstance(motion, Motion):
        raise ManikinError(f"save_hanim: expected a Motion, Skeleton or Clip, got "
                           f"{type(motion).__name__}")
    enc = encoding or _ENCODINGS.get(p.suffix.lower())
    if enc not in ("xml", "classic", "vrml97"):
        raise ManikinError(f"{p}: cannot tell the H-Anim encoding from the extension "
                           f"{p.suffix!r}; use .x3d, .x3dv or .wrl or pass encoding=")
    if not (isinstance(precision, int) and 6 <= precision <= 17):
        raise ManikinError(f"precision must be an integer from 6 to 17, got {precision!r}")
    label = name if name is not None else (motion.name or motion.skeleton.name or "humanoid")
    if clip is not None:
        static_rot, static_tr, anim, duration = _clip_animation(clip, motion.skeleton, fps)
        loop = clip.loop if loop is None else loop
    else:
        static_rot, static_tr, anim, duration = _motion_animation(motion)
        loop = True if loop is None else loop
    top, routes = _build_scene(motion.skeleton, static_rot, static_tr, anim, duration, label,
                               precision, loop, vrml97=(enc == "vrml97"))
    if enc == "xml":
        text = _xml(top, routes, label)
    else:
        text = _classic(top, routes, label, vrml97=(enc == "vrml97"))
    from .._files import atomic_write_bytes

    atomic_write_bytes(p, text.encode("utf-8"))
