"""glTF 2.0 export (``.gltf`` with an embedded base64 buffer, ``.glb``) and a small importer.

Convention: glTF is +Y up, metres, quaternions ``(x, y, z, w)`` (converted here, at the file
boundary, from and to manikin's ``(w, x, y, z)``), column-major matrices. Export writes the
skeleton as one node per joint (translation = offset, rotation = rest rotation: the rest pose is
the bind pose), a skin (inverse bind matrices of the rest pose), a skinned mesh with one small
octahedron along every bone rigidly weighted to the bone's joint (so viewers show the figure),
placed at the scene root without a transform, and the motion as one animation: a rotation
sampler per joint and a translation sampler for the root (and for joints with translations),
``LINEAR`` or ``CUBICSPLINE`` (Catmull-Rom tangents). Units are not changed: scale a motion in
centimetres first (``manikin convert --scale 0.01``).
"""

from __future__ import annotations

import base64
import json
import math
import re
import struct
import warnings
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ManikinWarning, ParseError
from ..rotations import quat_continuous
from ._limits import MAX_BUFFER_BYTES, MAX_ITEMS, check_motion, sample_count

__all__ = ["save_gltf", "load_gltf", "gltf_document"]

_FLOAT, _UBYTE, _USHORT, _UINT = 5126, 5121, 5123, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963
_COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32,
           5126: np.float32}


def _xyzw(q: np.ndarray) -> np.ndarray:
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _wxyz(q: np.ndarray) -> np.ndarray:
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


class _Buffer:
    def __init__(self):
        self.chunks: list[bytes] = []
        self.length = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, array: np.ndarray, type_: str, component: int, target: int | None = None,
            bounds: bool = False) -> int:
        data = np.ascontiguousarray(array, dtype=_DTYPES[component]).tobytes()
        pad = (-self.length) % 4
        if pad:
            self.chunks.append(b"\0" * pad)
            self.length += pad
        view = {"buffer": 0, "byteOffset": self.length, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.chunks.append(data)
        self.length += len(data)
        self.views.append(view)
        n = _COMPONENTS[type_]
        flat = np.asarray(array).reshape(-1, n)
        acc = {"bufferView": len(self.views) - 1, "componentType": component,
               "count": int(flat.shape[0]), "type": type_}
        if bounds:
            f = flat.astype(_DTYPES[component])
            conv = float if component == _FLOAT else int
            acc["min"] = [conv(x) for x in f.min(axis=0)]
            acc["max"] = [conv(x) for x in f.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def bytes(self) -> bytes:
        data = b"".join(self.chunks)
        return data + b"\0" * ((-len(data)) % 4)


def _bone_mesh(p_rest: np.ndarray, parents: np.ndarray, sites: list, scale: float):
    """Octahedra along every bone (joint → child / end site), weighted to the joint."""
    J = len(p_rest)
    bones = [(int(parents[c]), p_rest[int(parents[c])], p_rest[c]) for c in range(1, J)]
    bones += [(pi, p_rest[pi], s) for pi, s in sites]
    has_bone = {b[0] for b in bones if np.linalg.norm(b[2] - b[1]) > 1e-9}
    for j in range(J):  # a joint with no bone gets a small octahedron around it
        if j not in has_bone:
            d = np.array([0.0, 0.04 * scale, 0.0])
            bones.append((j, p_rest[j] - d / 2, p_rest[j] + d / 2))
    positions, joints, indices = [], [], []
    for j, a, b in bones:
        d = b - a
        length = float(np.linalg.norm(d))
        if length < 1e-9:
            continue
        u = d / length
        helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        e1 = np.cross(u, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        w = min(0.1 * length, 0.05 * scale)
        m = a + 0.2 * d
        ring = [m + w * e1, m + w * e2, m - w * e1, m - w * e2]
        base = len(positions)
        positions += [a, b] + ring
        joints += [j] * 6
        centre = (a + b) / 2
        for k in range(4):
            r0, r1 = 2 + k, 2 + (k + 1) % 4
            for apex in (0, 1):
                tri = [apex, r0, r1]
                pts = [positions[base + t] for t in tri]
                normal = np.cross(pts[1] - pts[0], pts[2] - pts[0])
                if np.dot(normal, (pts[0] + pts[1] + pts[2]) / 3 - centre) < 0:
                    tri = [apex, r1, r0]
                indices += [base + t for t in tri]
    return np.array(positions), np.array(joints), np.array(indices)


def _catmull_rom(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Tangents (per second) of a Catmull-Rom spline through ``values (T, ...)``."""
    m = np.zeros_like(values)
    if len(times) < 2:
        return m
    dt = (times[2:] - times[:-2]).reshape(-1, *([1] * (values.ndim - 1)))
    m[1:-1] = (values[2:] - values[:-2]) / dt
    m[0] = (values[1] - values[0]) / (times[1] - times[0])
    m[-1] = (values[-1] - values[-2]) / (times[-1] - times[-2])
    return m


def _clip_samplers(buf: _Buffer, clip, sk, forced: str | None):
    """Samplers and channels of an ``animation.Clip``, each track at its own keys.

    step → STEP, linear / slerp → LINEAR, any other method (splines, Bezier, per-segment
    lists) → CUBICSPLINE with the track's own tangents at the keys (one-sided differences of the
    track's curve, so piecewise cubic translation splines are reproduced). ``forced`` makes
    every track use one interpolation.
    """
    samplers, channels = [], []
    for track in clip.tracks:
        j = sk.index(track.joint)
        times64 = np.asarray(track.times, dtype=np.float64)
        times = times64.astype(np.float32)
        if np.any(np.diff(times) <= 0):
            raise ManikinError(f"glTF export: {track.label}: key times are not strictly "
                               "increasing in float32")
        method = track.interpolation
        if forced is not None:
            kind = forced
        elif method == "step":
            kind = "STEP"
        elif method in ("linear", "slerp"):
            kind = "LINEAR"
        else:
            kind = "CUBICSPLINE"
        is_rot = track.kind == "rotation"
        values = np.asarray(track(times64), dtype=np.float64)
        if is_rot:
            values = quat_continuous(values)
        if kind == "CUBICSPLINE":
            span = float(times64[-1] - times64[0]) or 1.0
            h = 1e-6 * span
            inner = np.diff(times64).min() if len(times64) > 1 else span
            h = min(h, 0.25 * inner)
            lo = np.asarray(track(times64 - h), dtype=np.float64)
            hi = np.asarray(track(times64 + h), dtype=np.float64)
            if is_rot:  # the neighbours in the hemisphere of the key
                lo = np.where((np.sum(lo * values, -1) < 0)[:, None], -lo, lo)
                hi = np.where((np.sum(hi * values, -1) < 0)[:, None], -hi, hi)
            a = (values - lo) / h
            b = (hi - values) / h
            a[0], b[-1] = b[0], a[-1]  # no curve outside the keys
            out = np.stack([a, values, b], axis=1).reshape(-1, values.shape[-1])
        else:
            out = values
        if is_rot:
            out = _xyzw(out)
            if kind != "CUBICSPLINE":
                out = out / np.linalg.norm(out, axis=-1, keepdims=True)
            else:
                v3 = out.reshape(-1, 3, 4)
                v3[:, 1] /= np.linalg.norm(v3[:, 1], axis=-1, keepdims=True)
        t_acc = buf.add(times, "SCALAR", _FLOAT, bounds=True)
        o_acc = buf.add(out.astype(np.float32), "VEC4" if is_rot else "VEC3", _FLOAT)
        samplers.append({"input": t_acc, "output": o_acc, "interpolation": kind})
        channels.append({"sampler": len(samplers) - 1,
                         "target": {"node": j, "path": "rotation" if is_rot else "translation"}})
    return samplers, channels


def gltf_document(motion, *, interpolation: str | None = None, name: str | None = None,
                  skeleton=None):
    """The glTF JSON (``dict``) and its binary buffer (``bytes``) for a Motion, a Skeleton or
    an ``animation.Clip`` (with ``skeleton=`` unless the clip carries one)."""
    from .. import __version__
    from ..animation import Clip
    from ..kinematics import forward_kinematics, world_matrices
    from ..motion import Motion
    from ..skeleton import Skeleton
    from .formats import clip_skeleton

    clip = None
    if isinstance(motion, Clip):
        clip = motion
        motion = clip_skeleton(clip, skeleton, "glTF export")
    if interpolation is None:
        interpolation = "AUTO" if clip is not None else "LINEAR"
    if isinstance(motion, Skeleton):
        motion = Motion.rest(motion)
    if not isinstance(motion, Motion):
        raise ManikinError(f"glTF export: expected a Motion or Skeleton, got "
                           f"{type(motion).__name__}")
    interpolation = str(interpolation).upper()
    if interpolation not in ("LINEAR", "CUBICSPLINE", "STEP") and not (
            clip is not None and interpolation == "AUTO"):
        raise ManikinError(f"interpolation must be LINEAR, CUBICSPLINE or STEP, got "
                           f"{interpolation!r}")
    sk = motion.skeleton
    J = len(sk.names)
    rest = sk.rest_pose()
    w_rest, p_rest = forward_kinematics(sk, rest.rotations, rest.root_position)
    buf = _Buffer()

    nodes = []
    for i in range(J):
        node = {"name": sk.names[i]}
        t = rest.root_position if i == 0 else sk.offsets[i]
        if np.any(t):
            node["translation"] = [float(x) for x in t]
        r = _xyzw(sk.rest_rotations[i])
        if not np.allclose(r, [0, 0, 0, 1], rtol=0, atol=0):
            node["rotation"] = [float(x) for x in r]
        kids = [int(c) for c in np.flatnonzero(sk.parents == i)]
        if kids:
            node["children"] = kids
        nodes.append(node)

    # inverse bind matrices: column-major, last row exactly 0 0 0 1
    ibm = np.linalg.inv(world_matrices(w_rest, p_rest))
    ibm[:, 3, :] = [0.0, 0.0, 0.0, 1.0]
    ibm_acc = buf.add(np.transpose(ibm, (0, 2, 1)).reshape(J, 16), "MAT4", _FLOAT)

    # the skinned mesh
    sites = []
    if sk.end_site_names:
        from ..kinematics import end_site_positions

        es = end_site_positions(sk, w_rest, p_rest)
        sites = [(int(p), es[k]) for k, p in enumerate(sk.end_site_parents)]
    lo, hi = p_rest.min(axis=0), p_rest.max(axis=0)
    size = float(np.max(hi - lo)) or 1.0
    pos, vjoint, idx = _bone_mesh(p_rest, sk.parents, sites, size)
    attributes = {"POSITION": buf.add(pos.astype(np.float32), "VEC3", _FLOAT, _ARRAY_BUFFER,
                                      bounds=True)}
    jcomp = _UBYTE if J < 256 else _USHORT
    joints4 = np.zeros((len(pos), 4), dtype=np.uint16)
    joints4[:, 0] = vjoint
    attributes["JOINTS_0"] = buf.add(joints4, "VEC4", jcomp, _ARRAY_BUFFER)
    weights4 = np.zeros((len(pos), 4), dtype=np.float32)
    weights4[:, 0] = 1.0
    attributes["WEIGHTS_0"] = buf.add(weights4, "VEC4", _FLOAT, _ARRAY_BUFFER)
    icomp = _USHORT if len(pos) < 65535 else _UINT
    ind_acc = buf.add(idx, "SCALAR", icomp, _ELEMENT_ARRAY_BUFFER)

    label = name if name is not None else (motion.name or sk.name or "figure")
    mesh_node = J
    nodes.append({"name": f"{label}_bones", "mesh": 0, "skin": 0})
    for k, site in enumerate(sk.end_site_names):  # end sites: leaf nodes that are not joints
        parent = int(sk.end_site_parents[k])
        node = {"name": site, "extras": {"manikin": "end site"}}
        if np.any(sk.end_site_offsets[k]):
            node["translation"] = [float(x) for x in sk.end_site_offsets[k]]
        nodes[parent].setdefault("children", []).append(len(nodes))
        nodes.append(node)
    doc = {
        "asset": {"version": "2.0", "generator": f"manikin {__version__}"},
        "scene": 0,
        "scenes": [{"name": label, "nodes": [0, mesh_node]}],
        "nodes": nodes,
        "skins": [{"name": label, "joints": list(range(J)), "skeleton": 0,
                   "inverseBindMatrices": ibm_acc}],
        "meshes": [{"name": f"{label}_bones", "primitives": [
            {"attributes": attributes, "indices": ind_acc, "material": 0, "mode": 4}]}],
        "materials": [{"name": "bone", "pbrMetallicRoughness": {
            "baseColorFactor": [0.8, 0.6, 0.45, 1.0], "metallicFactor": 0.0,
            "roughnessFactor": 0.8}}],
    }

    T = motion.n_frames
    if clip is not None and clip.tracks:
        samplers, channels = _clip_samplers(buf, clip, sk,
                                            None if interpolation == "AUTO" else interpolation)
        doc["animations"] = [{"name": clip.name or "clip", "samplers": samplers,
                              "channels": channels}]
    elif T >= 2:
        times = (np.arange(T) * motion.frame_time).astype(np.float32)
        if np.any(np.diff(times) <= 0):
            raise ManikinError("glTF export: frame times are not strictly increasing in float32 "
                               f"(frame time {motion.frame_time} s, {T} frames)")
        t_acc = buf.add(times, "SCALAR", _FLOAT, bounds=True)
        times64 = times.astype(np.float64)
        samplers, channels = [], []

        def sampler(values: np.ndarray, type_: str):
            v = values
            if interpolation == "CUBICSPLINE":
                tang = _catmull_rom(times64, v)
                v = np.stack([tang, v, tang], axis=1).reshape(-1, v.shape[-1])
            out = buf.add(v.astype(np.float32), type_, _FLOAT)
            samplers.append({"input": t_acc, "output": out, "interpolation": interpolation})
            return len(samplers) - 1

        rot = quat_continuous(_xyzw(motion.rotations))
        rot32 = rot.astype(np.float32)
        rot = rot32 / np.linalg.norm(rot32, axis=-1, keepdims=True)
        for i in range(J):
            s = sampler(rot[:, i], "VEC4")
            channels.append({"sampler": s, "target": {"node": i, "path": "rotation"}})
        s = sampler(motion.root_positions, "VEC3")
        channels.append({"sampler": s, "target": {"node": 0, "path": "translation"}})
        if motion.translations is not None:
            for i in range(1, J):
                tr = motion.translations[:, i]
                if np.any(tr != sk.offsets[i]):
                    s = sampler(tr, "VEC3")
                    channels.append({"sampler": s, "target": {"node": i,
                                                              "path": "translation"}})
        doc["animations"] = [{"name": motion.name or "clip", "samplers": samplers,
                              "channels": channels,
                              "extras": {"manikin": {"frameTime": motion.frame_time}}}]
    data = buf.bytes()
    doc["buffers"] = [{"byteLength": len(data)}]
    doc["bufferViews"] = buf.views
    doc["accessors"] = buf.accessors
    return doc, data


def save_gltf(motion, path, *, interpolation: str | None = None, binary: bool | None = None,
              name: str | None = None, skeleton=None) -> None:
    """Write a Motion (or a Skeleton, as its bind pose, or an ``animation.Clip``) as glTF 2.0.

    binary: ``.glb`` when True, ``.gltf`` with an embedded base64 buffer when False; default
    from the extension. interpolation: ``"LINEAR"`` (slerp / lerp, the default for a Motion),
    ``"CUBICSPLINE"`` (with Catmull-Rom tangents through the frames) or ``"STEP"``. A Clip keeps
    its keys: each track becomes a sampler at its own key times, STEP / LINEAR for step and
    linear tracks and CUBICSPLINE with the track's tangents for the spline methods (unless
    ``interpolation`` forces one); ``skeleton=`` when the clip carries none. The file is
    written atomically.
    """
    from .._files import atomic_write_bytes

    p = Path(path)
    if binary is None:
        if p.suffix.lower() not in (".gltf", ".glb"):
            raise ManikinError(f"{p}: expected a .gltf or .glb file name (or pass binary=)")
        binary = p.suffix.lower() == ".glb"
    doc, data = gltf_document(motion, interpolation=interpolation, name=name, skeleton=skeleton)
    if binary:
        js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
        js += b" " * ((-len(js)) % 4)
        total = 12 + 8 + len(js) + 8 + len(data)
        out = (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<I4s", len(js), b"JSON")
               + js + struct.pack("<I4s", len(data), b"BIN\0") + data)
    else:
        doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                    + base64.b64encode(data).decode("ascii"))
        out = json.dumps(doc, indent=1).encode("utf-8")
    atomic_write_bytes(p, out)


# ----------------------------------------------------------------------------------------
# import


_TOP_ARRAYS = ("accessors", "animations", "bufferViews", "buffers", "images", "meshes", "nodes",
               "scenes", "skins")


def _reject_constant(name):
    raise ValueError(f"{name} is not JSON")


def _read_document(p: Path):
    raw = p.read_bytes()
    blob = None
    if raw[:4] == b"glTF":
        if len(raw) < 20:
            raise ParseError("truncated GLB header", str(p))
        _, version, total = struct.unpack_from("<4sII", raw, 0)
        if version != 2:
            raise ParseError(f"GLB version {version}; only glTF 2.0 is supported", str(p))
        if total > len(raw):
            raise ParseError(f"truncated GLB: header says {total} bytes, file has {len(raw)}",
                             str(p))
        off = 12
        js = None
        while off + 8 <= total:
            n, kind = struct.unpack_from("<I4s", raw, off)
            chunk = raw[off + 8: off + 8 + n]
            if len(chunk) != n:
                raise ParseError("truncated GLB chunk", str(p))
            if kind == b"JSON" and js is None:
                js = chunk
            elif kind == b"BIN\0" and blob is None:
                blob = chunk
            off += 8 + n + ((-n) % 4 if kind == b"JSON" else 0)
        if js is None:
            raise ParseError("GLB without a JSON chunk", str(p))
        text = js.decode("utf-8", errors="replace")
    else:
        text = raw.decode("utf-8-sig", errors="replace")
    try:
        doc = json.loads(text, parse_constant=_reject_constant)
    except json.JSONDecodeError as exc:
        raise ParseError(f"invalid JSON: {exc.msg}", str(p), exc.lineno) from None
    except ValueError as exc:  # NaN / Infinity
        raise ParseError(f"invalid JSON: {exc}", str(p)) from None
    except RecursionError:
        raise ParseError("invalid JSON: nested too deeply", str(p)) from None
    if not isinstance(doc, dict):
        raise ParseError("not a glTF 2.0 document: the JSON is not an object", str(p))
    asset = doc.get("asset")
    version = asset.get("version") if isinstance(asset, dict) else None
    if not isinstance(version, str) or version[:1] != "2":
        raise ParseError("not a glTF 2.0 document (/asset/version must be \"2.0\")", str(p))
    for key in _TOP_ARRAYS:
        items = doc.get(key, [])
        if not isinstance(items, list):
            raise ParseError(f"/{key}: must be an array, got {type(items).__name__}", str(p))
        for i, item in enumerate(items):
            if not isinstance(item, dict):
                raise ParseError(f"/{key}/{i}: must be an object, got {type(item).__name__}",
                                 str(p))
    return doc, blob


_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
_MISSING = object()


def _check_uri(uri, pointer: str, folder: Path, allow_external: bool, error) -> Path | None:
    """The file a non-``data:`` ``uri`` names: a relative path resolving inside ``folder``
    (no absolute path, no ``..`` or symbolic link out of it, no other scheme); ``None`` for a
    ``data:`` URI. ``error(pointer, message)`` makes the ``ParseError``."""
    from urllib.parse import unquote

    if not isinstance(uri, str):
        raise error(pointer, f"uri must be a string, got {type(uri).__name__}")
    if uri.startswith("data:"):
        return None
    if not allow_external:
        raise error(pointer, f"external file {uri[:80]!r} refused: only data: URIs and "
                             "GLB-embedded buffers are allowed here")
    rel = unquote(uri)
    if (not rel or "\0" in rel or _SCHEME.match(rel) or rel.startswith(("/", "\\"))):
        raise error(pointer, f"{uri[:80]!r} is not a relative path (only data: URIs and "
                             "files in the glTF file's own folder are read)")
    root = folder.resolve()
    try:
        target = (root / rel).resolve()
    except (OSError, RuntimeError, ValueError):
        raise error(pointer, f"cannot resolve {uri[:80]!r}") from None
    if not target.is_relative_to(root):
        raise error(pointer, f"{uri[:80]!r} points outside the glTF file's folder")
    return target


class _Reader:
    """The document's buffers, and typed, range-checked access to its fields: every error is a
    ``ParseError`` naming the file and the JSON pointer."""

    def __init__(self, doc, blob, p: Path, allow_external: bool = True):
        self.doc, self.p = doc, p
        self.buffers = []
        for i, b in enumerate(doc.get("buffers", [])):
            where = f"/buffers/{i}"
            length = self.integer(b, "byteLength", where, 1, MAX_BUFFER_BYTES)
            uri = b.get("uri")
            if uri is None:
                if blob is None:
                    raise self.at(where, "has no uri and there is no GLB BIN chunk")
                data = blob
            else:
                target = _check_uri(uri, f"{where}/uri", p.parent, allow_external, self.at)
                data = (self._data_uri(uri, f"{where}/uri") if target is None
                        else self._file(target, uri, length, f"{where}/uri"))
            if len(data) < length:
                raise self.at(f"{where}/byteLength", f"{length} bytes declared, the buffer has "
                                                     f"{len(data)}")
            self.buffers.append(data[:length])
        for i, im in enumerate(doc.get("images", [])):
            if "uri" in im:  # images are not read; only checked
                _check_uri(im["uri"], f"/images/{i}/uri", p.parent, allow_external, self.at)

    def _data_uri(self, uri: str, pointer: str) -> bytes:
        head, sep, body = uri.partition(",")
        if not sep or not head.endswith(";base64"):
            raise self.at(pointer, "data URI is not base64")
        try:
            return base64.b64decode(body, validate=True)
        except ValueError:
            raise self.at(pointer, "bad base64 data URI") from None

    def _file(self, target: Path, uri: str, length: int, pointer: str) -> bytes:
        """At most ``length`` bytes of a regular file no larger than ``length``."""
        import os
        import stat

        try:
            fd = os.open(target, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
                         | getattr(os, "O_NONBLOCK", 0))
        except OSError as exc:
            raise self.at(pointer, f"cannot open {uri[:80]!r}: {exc.strerror}") from None
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode):
                raise self.at(pointer, f"{uri[:80]!r} is not a regular file")
            if st.st_size > length:
                raise self.at(pointer, f"{uri[:80]!r} has {st.st_size} bytes, more than the "
                                       f"{length} of byteLength")
            chunks, left = [], length
            while left > 0:
                chunk = os.read(fd, left)
                if not chunk:
                    break
                chunks.append(chunk)
                left -= len(chunk)
            return b"".join(chunks)
        except OSError as exc:
            raise self.at(pointer, f"cannot read {uri[:80]!r}: {exc.strerror}") from None
        finally:
            os.close(fd)

    def at(self, pointer: str, msg: str) -> ParseError:
        """A ``ParseError`` naming the file and the JSON pointer."""
        return ParseError(f"{pointer}: {msg}", str(self.p))

    def error(self, msg):
        return ParseError(msg, str(self.p))

    # ---- typed fields ----------------------------------------------------------------
    def integer(self, obj: dict, key: str, where: str, lo: int = 0, hi: int | None = None,
            default=_MISSING) -> int:
        v = obj.get(key, default)
        if v is _MISSING:
            raise self.at(f"{where}/{key}", "missing")
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None
                                                                        and v > hi):
            rng = f"from {lo}" + (f" to {hi}" if hi is not None else "")
            raise self.at(f"{where}/{key}", f"must be an integer {rng}, got {v!r:.40}")
        return v

    def index(self, obj: dict, key: str, where: str, array: str, default=_MISSING) -> int:
        """An index into the top-level ``array`` (``default`` when absent)."""
        n = len(self.doc.get(array, []))
        if key not in obj and default is not _MISSING:
            return default
        if n == 0:
            raise self.at(f"{where}/{key}", f"the file has no {array}")
        return self.integer(obj, key, where, 0, n - 1)

    def numbers(self, obj: dict, key: str, where: str, n: int, default) -> np.ndarray:
        v = obj.get(key, default)
        if (not isinstance(v, list) or len(v) != n or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)):
            raise self.at(f"{where}/{key}", f"must be {n} numbers, got {v!r:.60}")
        a = np.array(v, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise self.at(f"{where}/{key}", "must be finite")
        return a

    def array(self, obj: dict, key: str, where: str) -> list:
        v = obj.get(key, [])
        if not isinstance(v, list):
            raise self.at(f"{where}/{key}", f"must be an array, got {type(v).__name__}")
        return v

    def object(self, obj: dict, key: str, where: str) -> dict:
        v = obj.get(key, {})
        if not isinstance(v, dict):
            raise self.at(f"{where}/{key}", f"must be an object, got {type(v).__name__}")
        return v

    def get(self, key, i, what):
        items = self.doc.get(key, [])
        if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(items):
            raise self.error(f"{what}: {key}[{i!r:.40}] does not exist (the file has "
                             f"{len(items)})")
        return items[i]

    def accessor(self, i: int, what: str) -> np.ndarray:
        """Accessor ``i`` as float64 ``(count, components)``, every value finite."""
        a = self.doc["accessors"][i]
        where = f"/accessors/{i}"
        if "sparse" in a:
            raise self.at(where, "sparse accessors are not supported")
        n = _COMPONENTS.get(a.get("type")) if isinstance(a.get("type"), str) else None
        if n is None:
            raise self.at(f"{where}/type", f"must be one of {', '.join(_COMPONENTS)}")
        ctype = a.get("componentType")
        dtype = _DTYPES.get(ctype) if isinstance(ctype, int) and not isinstance(
            ctype, bool) else None
        if dtype is None:
            raise self.at(f"{where}/componentType", f"must be one of "
                                                    f"{', '.join(map(str, _DTYPES))}")
        count = self.integer(a, "count", where, 1, MAX_ITEMS // n)
        normalized = a.get("normalized", False)
        if not isinstance(normalized, bool) or (normalized and dtype == np.float32):
            raise self.at(f"{where}/normalized", "must be false, or true for integer types")
        if "bufferView" not in a:
            return np.zeros((count, n))
        vi = self.index(a, "bufferView", where, "bufferViews")
        v = self.doc["bufferViews"][vi]
        vw = f"/bufferViews/{vi}"
        data = self.buffers[self.index(v, "buffer", vw, "buffers")]
        item = np.dtype(dtype).itemsize * n
        v_off = self.integer(v, "byteOffset", vw, 0, default=0)
        v_len = self.integer(v, "byteLength", vw, 1)
        stride = self.integer(v, "byteStride", vw, item, 252, default=item)
        if v_off + v_len > len(data):
            raise self.at(vw, f"bytes {v_off}..{v_off + v_len} are outside its buffer of "
                              f"{len(data)}")
        start = v_off + self.integer(a, "byteOffset", where, 0, default=0)
        need = start + (count - 1) * stride + item
        if need > v_off + v_len:
            raise self.at(f"{where}/count", f"{count} items do not fit in bufferView {vi}")
        out = np.ndarray((count, n), dtype=dtype, buffer=data, offset=start,
                         strides=(stride, np.dtype(dtype).itemsize)).astype(np.float64)
        if normalized:
            out /= float(np.iinfo(dtype).max)
        if not np.all(np.isfinite(out)):
            raise self.at(where, f"({what}) holds NaN or infinite values")
        return out


def _node_trs(node, where, reader):
    """Translation ``(3,)`` and unit wxyz rotation ``(4,)`` of a node (scale must be 1)."""
    from ..rotations import quat_from_matrix

    if "matrix" in node:
        m = reader.numbers(node, "matrix", where, 16, None).reshape(4, 4).T
        lin = m[:3, :3]
        if (not np.allclose(lin.T @ lin, np.eye(3), rtol=0, atol=1e-5)
                or np.linalg.det(lin) <= 0 or not np.allclose(m[3], [0, 0, 0, 1])):
            raise reader.at(f"{where}/matrix", "only rotation + translation matrices are "
                                               "supported (no scale, shear or reflection)")
        return m[:3, 3].copy(), quat_from_matrix(lin)
    s = reader.numbers(node, "scale", where, 3, [1, 1, 1])
    if np.any(np.abs(s - 1.0) > 1e-5):
        raise reader.at(f"{where}/scale", f"scaled nodes are not supported (scale {s.tolist()})")
    t = reader.numbers(node, "translation", where, 3, [0, 0, 0])
    r = _wxyz(reader.numbers(node, "rotation", where, 4, [0, 0, 0, 1]))
    norm = np.linalg.norm(r)
    if not 1e-6 < norm < 1e6:
        raise reader.at(f"{where}/rotation", f"not a rotation quaternion (norm {norm:g})")
    return t, r / norm


def _sample(interp: str, times, values, at, rotation: bool):
    from ..rotations import quat_slerp

    n = len(times)
    width = values.shape[-1]
    if interp == "CUBICSPLINE":
        v3 = values.reshape(n, 3, width)
        a, v, b = v3[:, 0], v3[:, 1], v3[:, 2]
    else:
        v = values
    if n == 1:
        out = np.broadcast_to(v[0], (len(at), width)).copy()
        return out
    i = np.clip(np.searchsorted(times, at, side="right") - 1, 0, n - 2)
    td = times[i + 1] - times[i]
    t = np.clip((at - times[i]) / td, 0.0, 1.0)
    if interp == "STEP":
        out = np.where((at >= times[i + 1])[:, None], v[i + 1], v[i])
    elif interp == "CUBICSPLINE":
        t2, t3 = t * t, t * t * t
        h = [2 * t3 - 3 * t2 + 1, (t3 - 2 * t2 + t) * td, -2 * t3 + 3 * t2, (t3 - t2) * td]
        out = (h[0][:, None] * v[i] + h[1][:, None] * b[i] + h[2][:, None] * v[i + 1]
               + h[3][:, None] * a[i + 1])
        if rotation:
            out /= np.linalg.norm(out, axis=-1, keepdims=True)
    elif rotation:
        out = quat_slerp(v[i], v[i + 1], t)
    else:
        out = v[i] + t[:, None] * (v[i + 1] - v[i])
    return out


def load_gltf(path, *, animation: int | str = 0, fps: float | None = None,
              allow_external: bool = True):
    """Read the skeleton (the first skin's joints) and one animation of a glTF 2.0 file.

    animation: index or name of the animation. fps: resample at this rate; ``None`` keeps the
    keys as frames when every channel shares one evenly spaced time accessor (as manikin writes),
    else samples at 30 fps. Returns a ``Motion`` (one frame, the bind pose, without animation).
    Node scale, morph weights and sparse accessors are not supported (``ParseError``).
    allow_external: read buffers from files next to ``path`` (a ``uri`` must be a relative path
    inside its folder, to a regular file no larger than ``byteLength``); ``False`` accepts
    only ``data:`` URIs and the GLB BIN chunk (for files from strangers, e.g. uploads).
    """
    from ..motion import Motion
    from ..rotations import quat_apply, quat_multiply
    from ..skeleton import EndSite, Joint, Skeleton

    if fps is not None and not (isinstance(fps, (int, float)) and fps > 0
                                and math.isfinite(fps)):
        raise ManikinError(f"fps must be a positive number, got {fps!r}")
    p = Path(path)
    doc, blob = _read_document(p)
    reader = _Reader(doc, blob, p, allow_external)
    nodes = doc.get("nodes", [])
    parent_of: dict[int, int] = {}
    kids_of: list[list[int]] = []
    for i, n in enumerate(nodes):
        kids = reader.array(n, "children", f"/nodes/{i}")
        for k, c in enumerate(kids):
            if isinstance(c, bool) or not isinstance(c, int) or not 0 <= c < len(nodes):
                raise reader.at(f"/nodes/{i}/children/{k}", f"node {c!r:.40} does not exist")
            if c in parent_of or c == i:
                raise reader.at(f"/nodes/{i}/children/{k}", f"node {c} has two parents or is "
                                                            "its own child")
            parent_of[c] = i
        kids_of.append(kids)
    skins = doc.get("skins", [])
    if skins:
        joint_nodes = reader.array(skins[0], "joints", "/skins/0")
        for k, j in enumerate(joint_nodes):
            if isinstance(j, bool) or not isinstance(j, int) or not 0 <= j < len(nodes):
                raise reader.at(f"/skins/0/joints/{k}", f"node {j!r:.40} does not exist (the "
                                                        f"file has {len(nodes)} nodes)")
        if len(set(joint_nodes)) != len(joint_nodes):
            raise reader.at("/skins/0/joints", "a node is listed twice")
    else:
        joint_nodes = [i for i, n in enumerate(nodes) if "mesh" not in n]
    if not joint_nodes:
        raise reader.error("no skeleton: the file has no skin joints and no nodes")
    jset = set(joint_nodes)
    roots = [j for j in joint_nodes if parent_of.get(j) not in jset]
    if len(roots) != 1:
        raise reader.error(f"the skeleton must have one root joint, got {len(roots)}: "
                           f"{[str(nodes[r].get('name', r))[:40] for r in roots[:10]]}")
    # joint order: depth first from the root
    order, stack, seen = [], [roots[0]], set()
    while stack:
        j = stack.pop()
        if j in seen:
            raise reader.at(f"/nodes/{j}/children", "the node hierarchy has a cycle")
        seen.add(j)
        order.append(j)
        stack.extend(reversed([c for c in kids_of[j] if c in jset]))
    if len(order) != len(jset):
        raise reader.error("skin joints are not one connected tree")
    index = {n: k for k, n in enumerate(order)}
    names, used = [], set()
    for k, j in enumerate(order):
        nm = nodes[j].get("name")
        nm = nm if isinstance(nm, str) and nm else f"joint{k}"
        base, s = nm, 2
        while nm in used:
            nm = f"{base}_{s}"
            s += 1
        used.add(nm)
        names.append(nm)
    trs = [_node_trs(nodes[j], f"/nodes/{j}", reader) for j in order]
    # the root's non-joint ancestors
    anc_r, anc_t = np.array([1.0, 0, 0, 0]), np.zeros(3)
    a = parent_of.get(roots[0])
    chain: list[int] = []
    while a is not None:
        if a in chain or a in jset:
            raise reader.at(f"/nodes/{a}/children", "the node hierarchy has a cycle")
        chain.append(a)
        a = parent_of.get(a)
    for a in reversed(chain):
        t, r = _node_trs(nodes[a], f"/nodes/{a}", reader)
        anc_t = anc_t + quat_apply(anc_r, t)
        anc_r = quat_multiply(anc_r, r)
    rest_root = anc_t + quat_apply(anc_r, trs[0][0])
    joints = []
    for k, j in enumerate(order):
        t, r = trs[k]
        if k == 0:
            t, r = rest_root, quat_multiply(anc_r, r)
        pj = None if k == 0 else names[index[parent_of[j]]]
        joints.append(Joint(names[k], pj, tuple(t), "free" if k == 0 else "ball",
                            rest=tuple(r)))
    sites = []
    for k, j in enumerate(order):  # leaf children that are not joints: end sites
        for c in kids_of[j]:
            n = nodes[c]
            if c in jset or kids_of[c] or "mesh" in n or "camera" in n:
                continue
            t, _ = _node_trs(n, f"/nodes/{c}", reader)
            nm = n.get("name")
            nm = nm if isinstance(nm, str) and nm else f"{names[k]}_end"
            while nm in used:
                nm += "_"
            used.add(nm)
            sites.append(EndSite(nm, names[k], tuple(t)))
    scenes = doc.get("scenes", [])
    scene_name = scenes[0].get("name", "") if scenes else ""
    skeleton = Skeleton(tuple(joints), tuple(sites),
                        scene_name if isinstance(scene_name, str) else "")
    J = len(order)

    anims = doc.get("animations", [])
    rest_rot = np.array([r for _, r in trs])
    rest_t = np.array([t for t, _ in trs])
    meta = {"source_format": "glTF"}
    if not anims:
        return check_motion(Motion(skeleton, skeleton.rest_rotations[None].copy(),
                                   rest_root[None], frame_time=1.0 / (fps or 30.0),
                                   metadata=meta), str(p))
    if isinstance(animation, str):
        match = [k for k, an in enumerate(anims) if an.get("name") == animation]
        if not match:
            raise ManikinError(f"{p}: no animation {animation!r}; it has "
                               f"{[an.get('name') for an in anims]}")
        animation = match[0]
    an = reader.get("animations", animation, "animation")
    aw = f"/animations/{animation}"
    samplers = reader.array(an, "samplers", aw)
    tracks = []
    inputs = set()
    for ci, ch in enumerate(reader.array(an, "channels", aw)):
        cw = f"{aw}/channels/{ci}"
        if not isinstance(ch, dict):
            raise reader.at(cw, "must be an object")
        tgt = reader.object(ch, "target", cw)
        node, path_ = tgt.get("node"), tgt.get("path")
        if not isinstance(node, int) or isinstance(node, bool) or node not in index:
            continue
        if path_ == "scale":
            smp = _sampler(reader, samplers, ch, cw, aw)
            vals = reader.accessor(reader.index(smp, "output", f"{aw}/samplers/"
                                                f"{ch['sampler']}", "accessors"), "scale")
            if np.any(np.abs(vals - 1.0) > 1e-5):
                warnings.warn(ManikinWarning(
                    f"{p}: {cw}: animated scale of joint {names[index[node]]!r} is not "
                    "supported and was ignored"), stacklevel=2)
            continue
        if path_ not in ("rotation", "translation"):
            continue
        smp = _sampler(reader, samplers, ch, cw, aw)
        sw = f"{aw}/samplers/{ch['sampler']}"
        interp = smp.get("interpolation", "LINEAR")
        if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise reader.at(f"{sw}/interpolation", "must be LINEAR, STEP or CUBICSPLINE, got "
                                                   f"{interp!r:.40}")
        i_acc = reader.index(smp, "input", sw, "accessors")
        times = reader.accessor(i_acc, "animation input")
        if times.shape[1] != 1:
            raise reader.at(f"/accessors/{i_acc}/type", "animation input must be SCALAR")
        times = times[:, 0]
        values = reader.accessor(reader.index(smp, "output", sw, "accessors"),
                                 "animation output")
        per = 3 if interp == "CUBICSPLINE" else 1
        if len(values) != per * len(times):
            raise reader.at(sw, f"{len(times)} times need {per * len(times)} outputs, got "
                                f"{len(values)}")
        if len(times) > 1 and np.any(np.diff(times) <= 0):
            raise reader.at(sw, "times are not strictly increasing")
        width = 4 if path_ == "rotation" else 3
        if values.shape[1] != width:
            raise reader.at(sw, f"expected VEC{width} output for {path_}")
        if path_ == "rotation":
            values = _wxyz(values)  # tangents of CUBICSPLINE keys too
            keys = values.reshape(len(times), per, 4)[:, per // 2]
            norm = np.linalg.norm(keys, axis=-1)
            bad = np.flatnonzero(~(norm > 1e-6))
            if bad.size:
                raise reader.at(sw, f"joint {names[index[node]]!r}: key {int(bad[0])} is not a "
                                    f"rotation quaternion (norm {norm[bad[0]]:g})")
        tracks.append((index[node], path_, interp, times, values))
        inputs.add(i_acc)
    if not tracks:
        return check_motion(Motion(skeleton, skeleton.rest_rotations[None].copy(),
                                   rest_root[None], metadata=meta), str(p))
    t0 = min(t[3][0] for t in tracks)
    t1 = max(t[3][-1] for t in tracks)
    first = tracks[0][3]
    d = np.diff(first)
    if (fps is None and len(inputs) == 1 and len(first) >= 2
            and np.allclose(d, d.mean(), rtol=1e-4, atol=1e-7)):
        at = first.copy()
        frame_time = float(d.mean())
        extras = an.get("extras")
        mk = extras.get("manikin") if isinstance(extras, dict) else None
        exact = mk.get("frameTime") if isinstance(mk, dict) else None
        if (isinstance(exact, (int, float)) and not isinstance(exact, bool)
                and abs(exact - frame_time) <= 1e-6 * frame_time):
            frame_time = float(exact)  # the float64 frame time manikin wrote
    else:
        rate = fps or 30.0
        n = sample_count(t1 - t0, rate, J, str(p), f"{aw}: key times {t0:g}..{t1:g}")
        at = t0 + np.arange(n) / rate
        frame_time = 1.0 / rate
    T = len(at)
    rot = np.broadcast_to(rest_rot, (T, J, 4)).copy()
    tr = np.broadcast_to(rest_t, (T, J, 3)).copy()
    for j, path_, interp, times, values in tracks:
        with np.errstate(all="ignore"):
            v = _sample(interp, times, values, at, path_ == "rotation")
        if path_ == "rotation":
            norm = np.linalg.norm(v, axis=-1, keepdims=True)
            if not np.all(norm > 1e-9):
                f = int(np.flatnonzero(~(norm[:, 0] > 1e-9))[0])
                raise reader.error(f"joint {names[j]!r}: the rotation at {at[f]:g} s is not a "
                                   "quaternion (zero or non-finite spline)")
            rot[:, j] = v / norm
        else:
            tr[:, j] = v
    rot[:, 0] = quat_multiply(anc_r, rot[:, 0])
    root_positions = anc_t + quat_apply(anc_r, tr[:, 0])
    translations = None
    if J > 1 and not np.allclose(tr[:, 1:], rest_t[None, 1:], rtol=0, atol=0):
        translations = tr.copy()
        translations[:, 0] = skeleton.offsets[0]
    name = an.get("name", "")
    return check_motion(Motion(skeleton, rot, root_positions, translations, frame_time,
                               name=name if isinstance(name, str) else "", metadata=meta),
                        str(p))


def _sampler(reader, samplers: list, ch: dict, cw: str, aw: str) -> dict:
    si = ch.get("sampler")
    if isinstance(si, bool) or not isinstance(si, int) or not 0 <= si < len(samplers):
        raise reader.at(f"{cw}/sampler", f"sampler {si!r:.40} does not exist (the animation has "
                                         f"{len(samplers)})")
    smp = samplers[si]
    if not isinstance(smp, dict):
        raise reader.at(f"{aw}/samplers/{si}", "must be an object")
    return smp
