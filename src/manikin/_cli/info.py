"""``manikin info FILE_OR_MODEL [--json]``: joints, DOF, frames, frame time and height.

``FILE_OR_MODEL`` is a motion or skeleton file (``.bvh``; ``.urdf``; MJCF ``.xml``; H-Anim
``.x3d``/``.wrl``; glTF) or the name of a built-in model (``humanoid``, ``humanoid-child``,
``dog``, ... as ``manikin.models.load_model`` knows them).

Height is the extent of the rest pose along the up axis (+Y, or the axis a reader records in
``skeleton.metadata["up"]``, e.g. Z for URDF), joints and end sites included, in the source's own
units; ``extent`` gives the rest pose's size along X, Y and Z (BVH files declare no up axis: for
a Z-up BVH file read the stature from the Z extent).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..errors import ManikinError
from ..io.formats import READ_FORMATS as _FILE_SUFFIXES


def load_source(source: str):
    """``(kind, skeleton, motion_or_None)`` for a file path or a built-in model name."""
    from ..motion import Motion

    if not source.strip():
        raise ManikinError("empty file or model name")
    p = Path(source)
    suffix = p.suffix.lower()
    if p.is_dir():
        raise ManikinError(f"{source}: is a folder, not a file")
    if p.is_file() or suffix in _FILE_SUFFIXES:
        if not p.is_file():
            raise ManikinError(f"{source}: no such file")
        if suffix not in _FILE_SUFFIXES:
            raise ManikinError(f"{source}: unknown file type {suffix or '(no suffix)'!r}; "
                               f"readable: {', '.join(_FILE_SUFFIXES)}")
        from ..io.formats import load

        result = load(p)
        kind = suffix.lstrip(".")
    else:
        if os.sep in source or "/" in source:
            raise ManikinError(f"{source}: no such file")
        from ..models import load_model

        result = load_model(source)
        kind = "model"
    if isinstance(result, Motion):
        return kind, result.skeleton, result
    return kind, result, None


def describe(source: str) -> dict:
    """The facts ``manikin info`` prints, as a JSON-ready dict."""
    kind, sk, motion = load_source(source)
    pts = sk.rest_points()
    extent = (pts.max(axis=0) - pts.min(axis=0)).tolist()
    up = str(sk.metadata.get("up", "Y")).upper() if isinstance(sk.metadata, dict) else "Y"
    up = up if up in ("X", "Y", "Z") else "Y"
    info = {
        "source": source,
        "format": kind,
        "name": sk.name,
        "joints": len(sk.names),
        "end_sites": len(sk.end_site_names),
        "dof": int(sk.dof),
        "frames": None if motion is None else motion.n_frames,
        "frame_time": None if motion is None else motion.frame_time,
        "fps": None if motion is None else motion.fps,
        "duration": None if motion is None else motion.duration,
        "height": float(extent["XYZ".index(up)]),
        "up": up,
        "extent": extent,
        "root": sk.root,
        "joint_names": list(sk.names),
        "end_site_names": list(sk.end_site_names),
    }
    if motion is not None and "bvh_channels" in motion.metadata:
        chans = motion.metadata["bvh_channels"]
        orders: dict[str, int] = {}
        for c in chans.values():
            rot = "".join(x[0] for x in c if x.endswith("rotation"))
            orders[rot or "-"] = orders.get(rot or "-", 0) + 1
        info["rotation_orders"] = orders
        info["joints_with_position_channels"] = [
            n for n, c in chans.items() if any(x.endswith("position") for x in c)]
        info["channels"] = sum(len(c) for c in chans.values())
        info["frame_time_text"] = motion.metadata.get("bvh_frame_time_text")
    return info


def _text(info: dict) -> str:
    def num(x):
        return f"{x:.6g}"

    lines = [f"{info['source']} ({info['format']})"]
    lines.append(f"  joints:     {info['joints']} (+ {info['end_sites']} end sites), "
                 f"root {info['root']!r}")
    lines.append(f"  DOF:        {info['dof']}")
    if info["frames"] is None:
        lines.append("  frames:     none (a skeleton without motion)")
    else:
        ft = info.get("frame_time_text") or num(info["frame_time"])
        lines.append(f"  frames:     {info['frames']}")
        lines.append(f"  frame time: {ft} s ({num(info['fps'])} fps), duration "
                     f"{num(info['duration'])} s")
    ext = info["extent"]
    lines.append(f"  height:     {num(info['height'])} (rest pose, {info['up']} extent; "
                 f"extent X {num(ext[0])}, Y {num(ext[1])}, Z {num(ext[2])})")
    if "rotation_orders" in info:
        orders = ", ".join(f"{o} x{n}" for o, n in info["rotation_orders"].items())
        pos = info["joints_with_position_channels"]
        lines.append(f"  channels:   {info['channels']}; rotation orders {orders}; position "
                     f"channels on {', '.join(pos) if pos else 'no joint'}")
    return "\n".join(lines)


def run(args) -> int:
    info = describe(args.source)
    if args.json:
        print(json.dumps(info))
    else:
        print(_text(info))
    return 0


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "info", help="joints, DOF, frames, frame time and height of a file or model",
        description="Print joints, DOF, frames, frame time and height of a motion / skeleton "
                    "file (.bvh, .urdf, MJCF .xml, ...) or of a built-in model (humanoid, "
                    "dog, ...).")
    p.add_argument("source", metavar="FILE_OR_MODEL", help="a file path or a model name")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)
