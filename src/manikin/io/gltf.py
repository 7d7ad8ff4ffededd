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
import struct
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ParseError
from ..rotations import quat_continuous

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

    clip = None
    if isinstance(motion, Clip):
        clip = motion
        sk_clip = skeleton if skeleton is not None else clip.skeleton
        if sk_clip is None:
            raise ManikinError(f"glTF export of clip {clip.name!r}: pass skeleton= (the clip "
                               "carries none)")
        motion = sk_clip
    if interpolation is None:
        interpolation = "AUTO" if clip is not None else "LINEAR"
    if isinstance(motion, Skeleton):
        rest = motion.rest_pose()
        motion = Motion(motion, rest.rotations[None], rest.root_position[None])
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
            if kind == b"JSON":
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
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ParseError(f"invalid JSON: {exc.msg}", str(p), exc.lineno) from None
    if not isinstance(doc, dict) or str(doc.get("asset", {}).get("version", "")) [:1] != "2":
        raise ParseError("not a glTF 2.0 document (asset.version must be 2.0)", str(p))
    return doc, blob


class _Reader:
    def __init__(self, doc, blob, p: Path):
        self.doc, self.p = doc, p
        self.buffers = []
        for i, b in enumerate(doc.get("buffers", [])):
            uri = b.get("uri")
            if uri is None:
                if blob is None:
                    raise self.error(f"buffers[{i}] has no uri and there is no GLB BIN chunk")
                self.buffers.append(blob)
            elif uri.startswith("data:"):
                try:
                    self.buffers.append(base64.b64decode(uri.split(",", 1)[1], validate=True))
                except (ValueError, IndexError):
                    raise self.error(f"buffers[{i}]: bad base64 data URI") from None
            else:
                from urllib.parse import unquote

                self.buffers.append((p.parent / unquote(uri)).read_bytes())

    def error(self, msg):
        return ParseError(msg, str(self.p))

    def get(self, key, i, what):
        items = self.doc.get(key, [])
        if not isinstance(i, int) or not 0 <= i < len(items):
            raise self.error(f"{what}: {key}[{i}] does not exist (the file has {len(items)})")
        return items[i]

    def accessor(self, i, what) -> np.ndarray:
        a = self.get("accessors", i, what)
        if "sparse" in a:
            raise self.error(f"accessors[{i}]: sparse accessors are not supported")
        n = _COMPONENTS.get(a.get("type"))
        dtype = _DTYPES.get(a.get("componentType"))
        count = a.get("count")
        if n is None or dtype is None or not isinstance(count, int):
            raise self.error(f"accessors[{i}]: bad type/componentType/count")
        if "bufferView" not in a:
            return np.zeros((count, n))
        v = self.get("bufferViews", a["bufferView"], f"accessors[{i}]")
        data = self.buffers[v.get("buffer", 0)]
        item = np.dtype(dtype).itemsize * n
        stride = v.get("byteStride", item)
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        need = start + (count - 1) * stride + item if count else start
        if need > len(data) or need > v.get("byteOffset", 0) + v.get("byteLength", 0):
            raise self.error(f"accessors[{i}]: {count} items do not fit in bufferView "
                             f"{a['bufferView']}")
        out = np.ndarray((count, n), dtype=dtype, buffer=data, offset=start,
                         strides=(stride, np.dtype(dtype).itemsize)).astype(np.float64)
        if a.get("normalized"):
            out /= float(np.iinfo(dtype).max)
        if not np.all(np.isfinite(out)):
            raise self.error(f"accessors[{i}] ({what}) holds NaN or infinite values")
        return out


def _node_trs(node, where, reader):
    from ..rotations import quat_from_matrix

    if "matrix" in node:
        m = np.asarray(node["matrix"], dtype=np.float64).reshape(4, 4).T
        lin = m[:3, :3]
        s = np.linalg.norm(lin, axis=0)
        if np.any(np.abs(s - 1.0) > 1e-5):
            raise reader.error(f"{where}: scaled nodes are not supported (scale {s.tolist()})")
        return m[:3, 3].copy(), quat_from_matrix(lin)
    s = np.asarray(node.get("scale", [1, 1, 1]), dtype=np.float64)
    if np.any(np.abs(s - 1.0) > 1e-5):
        raise reader.error(f"{where}: scaled nodes are not supported (scale {s.tolist()})")
    t = np.asarray(node.get("translation", [0, 0, 0]), dtype=np.float64)
    r = _wxyz(np.asarray(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64))
    return t, r / np.linalg.norm(r)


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


def load_gltf(path, *, animation: int | str = 0, fps: float | None = None):
    """Read the skeleton (the first skin's joints) and one animation of a glTF 2.0 file.

    animation: index or name of the animation. fps: resample at this rate; ``None`` keeps the
    keys as frames when every channel shares one evenly spaced time accessor (as manikin writes),
    else samples at 30 fps. Returns a ``Motion`` (one frame, the bind pose, without animation).
    Node scale, morph weights and sparse accessors are not supported (``ParseError``).
    """
    from ..motion import Motion
    from ..rotations import quat_apply, quat_multiply
    from ..skeleton import EndSite, Joint, Skeleton

    p = Path(path)
    doc, blob = _read_document(p)
    reader = _Reader(doc, blob, p)
    nodes = doc.get("nodes", [])
    parent_of = {}
    for i, n in enumerate(nodes):
        for c in n.get("children", []):
            if not isinstance(c, int) or not 0 <= c < len(nodes):
                raise reader.error(f"nodes[{i}].children: node {c} does not exist")
            parent_of[c] = i
    skins = doc.get("skins", [])
    if skins:
        joint_nodes = list(skins[0].get("joints", []))
    else:
        joint_nodes = [i for i, n in enumerate(nodes) if "mesh" not in n]
    if not joint_nodes:
        raise reader.error("no skeleton: the file has no skin joints and no nodes")
    jset = set(joint_nodes)
    roots = [j for j in joint_nodes if parent_of.get(j) not in jset]
    if len(roots) != 1:
        raise reader.error(f"the skeleton must have one root joint, got {len(roots)}: "
                           f"{[nodes[r].get('name', r) for r in roots]}")
    # joint order: depth first from the root
    order, stack = [], [roots[0]]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed([c for c in nodes[j].get("children", []) if c in jset]))
    if len(order) != len(jset):
        raise reader.error("skin joints are not one connected tree")
    index = {n: k for k, n in enumerate(order)}
    names, used = [], set()
    for k, j in enumerate(order):
        nm = str(nodes[j].get("name") or f"joint{k}")
        base, s = nm, 2
        while nm in used:
            nm = f"{base}_{s}"
            s += 1
        used.add(nm)
        names.append(nm)
    trs = [_node_trs(nodes[j], f"nodes[{j}]", reader) for j in order]
    # the root's non-joint ancestors
    anc_r, anc_t = np.array([1.0, 0, 0, 0]), np.zeros(3)
    a = parent_of.get(roots[0])
    chain = []
    while a is not None:
        chain.append(a)
        a = parent_of.get(a)
    for a in reversed(chain):
        t, r = _node_trs(nodes[a], f"nodes[{a}]", reader)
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
        for c in nodes[j].get("children", []):
            n = nodes[c]
            if c in jset or n.get("children") or "mesh" in n or "camera" in n:
                continue
            t, _ = _node_trs(n, f"nodes[{c}]", reader)
            nm = str(n.get("name") or f"{names[k]}_end")
            while nm in used:
                nm += "_"
            used.add(nm)
            sites.append(EndSite(nm, names[k], tuple(t)))
    scene_name = str(doc["scenes"][0].get("name", "")) if doc.get("scenes") else ""
    skeleton = Skeleton(tuple(joints), tuple(sites), scene_name)
    J = len(order)

    anims = doc.get("animations", [])
    rest_rot = np.array([r for _, r in trs])
    rest_t = np.array([t for t, _ in trs])
    if not anims:
        return Motion(skeleton, skeleton.rest_rotations[None].copy(), rest_root[None],
                      frame_time=1.0 / (fps or 30.0), metadata={"source_format": "glTF"})
    if isinstance(animation, str):
        match = [k for k, an in enumerate(anims) if an.get("name") == animation]
        if not match:
            raise ManikinError(f"{p}: no animation {animation!r}; it has "
                               f"{[an.get('name') for an in anims]}")
        animation = match[0]
    an = reader.get("animations", animation, "animation")
    tracks = []
    inputs = set()
    for ci, ch in enumerate(an.get("channels", [])):
        tgt = ch.get("target", {})
        node, path_ = tgt.get("node"), tgt.get("path")
        if node not in index or path_ not in ("rotation", "translation"):
            continue
        smp = an.get("samplers", [])[ch.get("sampler", -1)] if isinstance(
            ch.get("sampler"), int) and 0 <= ch["sampler"] < len(an.get("samplers", [])) else None
        if smp is None:
            raise reader.error(f"animations[{animation}].channels[{ci}]: bad sampler index")
        interp = smp.get("interpolation", "LINEAR")
        times = reader.accessor(smp["input"], "animation input")[:, 0]
        values = reader.accessor(smp["output"], "animation output")
        per = 3 if interp == "CUBICSPLINE" else 1
        if len(values) != per * len(times):
            raise reader.error(f"animations[{animation}].samplers[{ch['sampler']}]: "
                               f"{len(times)} times need {per * len(times)} outputs, got "
                               f"{len(values)}")
        if len(times) > 1 and np.any(np.diff(times) <= 0):
            raise reader.error(f"animations[{animation}].samplers[{ch['sampler']}]: times are "
                               "not strictly increasing")
        width = 4 if path_ == "rotation" else 3
        if values.shape[1] != width:
            raise reader.error(f"animations[{animation}].samplers[{ch['sampler']}]: expected "
                               f"VEC{width} output for {path_}")
        if path_ == "rotation":
            values = _wxyz(values)  # tangents of CUBICSPLINE keys too
        tracks.append((index[node], path_, interp, times, values))
        inputs.add(smp["input"])
    if not tracks:
        return Motion(skeleton, skeleton.rest_rotations[None].copy(), rest_root[None],
                      metadata={"source_format": "glTF"})
    t0 = min(t[3][0] for t in tracks)
    t1 = max(t[3][-1] for t in tracks)
    first = tracks[0][3]
    d = np.diff(first)
    if (fps is None and len(inputs) == 1 and len(first) >= 2
            and np.allclose(d, d.mean(), rtol=1e-4, atol=1e-7)):
        at = first.copy()
        frame_time = float(d.mean())
        exact = an.get("extras", {}).get("manikin", {}).get("frameTime") if isinstance(
            an.get("extras"), dict) and isinstance(an["extras"].get("manikin"), dict) else None
        if isinstance(exact, (int, float)) and abs(exact - frame_time) <= 1e-6 * frame_time:
            frame_time = float(exact)  # the float64 frame time manikin wrote
    else:
        rate = fps or 30.0
        n = int(math.floor((t1 - t0) * rate + 1e-6)) + 1
        at = t0 + np.arange(n) / rate
        frame_time = 1.0 / rate
    T = len(at)
    rot = np.broadcast_to(rest_rot, (T, J, 4)).copy()
    tr = np.broadcast_to(rest_t, (T, J, 3)).copy()
    for j, path_, interp, times, values in tracks:
        v = _sample(interp, times, values, at, path_ == "rotation")
        if path_ == "rotation":
            rot[:, j] = v / np.linalg.norm(v, axis=-1, keepdims=True)
        else:
            tr[:, j] = v
    rot[:, 0] = quat_multiply(anc_r, rot[:, 0])
    root_positions = anc_t + quat_apply(anc_r, tr[:, 0])
    translations = None
    if J > 1 and not np.allclose(tr[:, 1:], rest_t[None, 1:], rtol=0, atol=0):
        translations = tr.copy()
        translations[:, 0] = skeleton.offsets[0]
    return Motion(skeleton, rot, root_positions, translations, frame_time,
                  name=str(an.get("name", "")), metadata={"source_format": "glTF"})
