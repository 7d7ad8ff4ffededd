"""BVH (Biovision Hierarchy) motion files: read into a ``Motion``, write one back.

Conventions (the ones Blender's importer uses, checked against its positions in the tests):

* a joint's local rotation for a frame is ``R = R1 · R2 · R3`` for its rotation channels in the
  order listed (``Zrotation Xrotation Yrotation`` gives ``Rz · Rx · Ry``), i.e. intrinsic Euler
  angles, degrees in the file;
* ``T_world_joint = T_world_parent · [R | t]`` with ``t`` the joint's ``OFFSET``, or its position
  channels in place of the ``OFFSET`` where it has them (a joint with only some of the three
  position channels gets 0 for the others, as Blender reads it);
* the root's position channels give ``Motion.root_positions``; a root without position channels
  stays at its ``OFFSET`` every frame;
* ``End Site`` blocks become ``EndSite`` objects named ``<parent>_end`` (or the name written
  after ``End Site`` if the file gives one).

Mapping to a ``Skeleton``: one ``Joint`` per ROOT/JOINT, in file order; kind ``"free"`` when the
joint has position channels, else ``"ball"`` (``"universal"``/``"hinge"``/``"fixed"`` for joints
with 2/1/0 rotation channels) with ``axes`` = its rotation channel order (e.g. ``"ZXY"``). The
rest pose is the file's: identity rotations, root at its OFFSET.

``Motion.metadata`` keeps what the writer needs to reproduce the file: ``"bvh_channels"`` (joint
name -> tuple of channel names in file order), ``"bvh_frame_time_text"`` (the Frame Time exactly
as written), ``"bvh_no_end_site"`` (leaf joints the file gave no End Site), ``"bvh_scale"`` and
``"source"``.

Writing a motion that did not come from BVH: every joint gets three rotation channels in the
order of its ``axes`` when that is a 3-letter string, else ``ZXY`` (the original Biovision
order); the root and any joint whose translations differ from its offset get ``Xposition
Yposition Zposition`` first, and a root with position channels gets ``OFFSET 0 0 0`` (the
channels give its position; three.js's ``BVHLoader`` would add a non-zero OFFSET to them).
Leaf joints without an end site get a short ``End Site`` along their
bone (a quarter of the bone's length), because BVH readers expect one.

End sites are written as ``End Site`` blocks of leaf joints only, as ``End Site <name>`` unless
the name is the default ``<parent>_end`` (Blender's importer, three.js's ``BVHLoader`` and the
``bvh`` package skip a name after ``End Site``; manikin reads it back, so names survive a round
trip). The end sites of a joint with children (the H-Anim humanoid's heel,
``l_calcaneous_post`` on ``l_talocrural``) are left out: those three readers parse such a block,
but Blender then points the joint's bone at the site instead of its child (a heel bone instead
of a foot bone); ``save_bvh(..., inner_sites=True)`` writes them anyway, and a motion read from
BVH writes back the inner end sites its file had. Rest rotations are not
representable in BVH: the full local rotation of every frame is written, so world positions are
preserved exactly while the written rest pose has identity rotations.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ParseError, SkeletonError
from ..motion import Motion
from ..rotations import euler_from_quat, quat_from_euler
from ..skeleton import EndSite, Joint, Skeleton
from ._limits import MAX_SAMPLES, check_motion

__all__ = ["load_bvh", "parse_bvh", "save_bvh", "format_bvh", "DEFAULT_ORDER"]

#: Rotation order written for joints that carry no BVH channel information.
DEFAULT_ORDER = "ZXY"

_CHANNELS = {
    "xposition": "Xposition", "yposition": "Yposition", "zposition": "Zposition",
    "xrotation": "Xrotation", "yrotation": "Yrotation", "zrotation": "Zrotation",
}
_AXIS_INDEX = {"X": 0, "Y": 1, "Z": 2}
_FRAMES_RE = re.compile(r"^\s*frames\s*:?\s*(\S*)\s*$", re.IGNORECASE)
_FRAME_TIME_RE = re.compile(r"^\s*frame\s*time\s*:?\s*(\S*)\s*$", re.IGNORECASE)


def _quat_from_channels(angles, order: str) -> np.ndarray:
    """wxyz of BVH rotation channels (degrees) listed in ``order``: ``R = R1 · R2 · R3``."""
    return quat_from_euler(angles, order.upper(), degrees=True)


def _channels_from_quat(q, order: str, degrees: bool = True) -> np.ndarray:
    """BVH angles of ``q`` in a 3-letter ``order``, exact to rounding near gimbal lock too."""
    return euler_from_quat(q, order.upper(), degrees=degrees, gimbal_tolerance=1e-12)


def _continuous_euler(angles: np.ndarray, order: str) -> np.ndarray:
    """Per frame, pick the equivalent Euler triple closest to the previous frame's (radians).

    ``angles`` ``(T, K, 3)``; the two solutions of a Tait-Bryan triple are ``(a, b, c)`` and
    ``(a + pi, pi - b, c + pi)`` (``(a + pi, -b, c + pi)`` for a symmetric order), each shifted
    by whole turns. At gimbal lock only ``a + k c`` is defined; the previous frame's ``c`` is
    kept there. Removes the 360° wraps and 180° flips a plain decomposition has.
    """
    symmetric = order[0] == order[2]
    angles = angles.copy()
    b = angles[..., 1]
    if symmetric:
        lock_pos, lock_neg = np.abs(b) < 1e-9, np.abs(np.abs(b) - np.pi) < 1e-9
    else:
        parity = 1.0 if order in ("XYZ", "YZX", "ZXY") else -1.0
        up, down = np.abs(b - np.pi / 2) < 1e-9, np.abs(b + np.pi / 2) < 1e-9
        lock_pos, lock_neg = (up, down) if parity > 0 else (down, up)
    # R depends on a + k c only, k = +1 (lock_pos) or -1 (lock_neg)
    k = np.where(lock_pos, 1.0, np.where(lock_neg, -1.0, 0.0))
    locked = (k != 0) & (angles[..., 2] == 0.0)
    out = angles.copy()
    alt = angles.copy()
    alt[..., 0] += np.pi
    alt[..., 1] = -angles[..., 1] if symmetric else np.pi - angles[..., 1]
    alt[..., 2] += np.pi
    two_pi = 2 * np.pi
    prev = out[0]
    for t in range(1, angles.shape[0]):
        if locked[t].any():
            lk = locked[t]
            c = prev[lk, 2]
            angles[t, lk, 0] -= k[t, lk] * c
            angles[t, lk, 2] = c
            alt[t, lk] = angles[t, lk]
        a = angles[t] + two_pi * np.round((prev - angles[t]) / two_pi)
        b = alt[t] + two_pi * np.round((prev - alt[t]) / two_pi)
        use_b = np.sum((b - prev) ** 2, axis=-1) < np.sum((a - prev) ** 2, axis=-1) - 1e-12
        prev = np.where(use_b[..., None], b, a)
        out[t] = prev
    return out


# ---------------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------------
class _Node:
    __slots__ = ("name", "parent", "offset", "channels", "line", "is_end", "children")

    def __init__(self, name, parent, line, is_end):
        self.name = name
        self.parent = parent
        self.offset = None
        self.channels = None
        self.line = line
        self.is_end = is_end
        self.children = 0


def _statements(lines: list[str], start: int, stop: int):
    """Yield ``(line_index, text)`` for each statement; braces become statements of their own."""
    for idx in range(start, stop):
        line = lines[idx]
        if "{" not in line and "}" not in line:
            s = line.strip()
            if s:
                yield idx, s
            continue
        for part in re.split(r"([{}])", line):
            s = part.strip()
            if s:
                yield idx, s


def _numbers(tokens: Sequence[str], what: str, path, idx: int) -> list[float]:
    try:
        vals = [float(t) for t in tokens]
    except ValueError:
        raise ParseError(f"{what}: expected numbers, got {' '.join(tokens)!r}", path,
                         idx + 1) from None
    if not all(math.isfinite(v) for v in vals):
        raise ParseError(f"{what}: values must be finite, got {' '.join(tokens)!r}", path, idx + 1)
    return vals


def _parse_hierarchy(lines: list[str], path):
    n_lines = len(lines)
    # first non-empty line must be HIERARCHY
    idx = 0
    while idx < n_lines and not lines[idx].strip():
        idx += 1
    if idx == n_lines:
        raise ParseError("empty file: expected a BVH file starting with HIERARCHY", path, 1)
    first = lines[idx].strip().lstrip("\ufeff").split()
    if not first or first[0].upper() != "HIERARCHY":
        raise ParseError(f"expected HIERARCHY, got {lines[idx].strip()[:40]!r}: not a BVH file",
                         path, idx + 1)
    nodes: list[_Node] = []
    by_name: dict[str, _Node] = {}
    stack: list[_Node] = []
    awaiting: _Node | None = None  # node whose '{' has not been seen yet
    root_done = False
    motion_line = None
    header = idx
    for idx, text in _statements(lines, header + 1, n_lines):
        tokens = text.split()
        kw = tokens[0].upper()
        if awaiting is not None and kw != "{":
            word = "End Site" if awaiting.is_end else ("JOINT" if awaiting.parent else "ROOT")
            raise ParseError(f"missing '{{' after {word} {awaiting.name!r} "
                             f"(line {awaiting.line + 1}), got {text[:40]!r}", path, idx + 1)
        if kw == "{":
            if awaiting is None:
                raise ParseError("unexpected '{'", path, idx + 1)
            stack.append(awaiting)
            awaiting = None
        elif kw == "}":
            if not stack:
                raise ParseError("unmatched '}'", path, idx + 1)
            node = stack.pop()
            if node.offset is None:
                what = "End Site of " + repr(node.parent.name) if node.is_end else repr(node.name)
                raise ParseError(f"{what} has no OFFSET", path, node.line + 1)
            if not stack:
                root_done = True
        elif kw in ("ROOT", "JOINT"):
            name = text[len(tokens[0]):].strip()
            if not name:
                raise ParseError(f"{tokens[0]} without a name", path, idx + 1)
            if kw == "ROOT":
                if stack or nodes:
                    msg = ("a second ROOT: files with several hierarchies are not supported"
                           if root_done else "ROOT inside a joint (use JOINT)")
                    raise ParseError(msg, path, idx + 1)
                parent = None
            else:
                if root_done:
                    raise ParseError(f"JOINT {name!r} after the root's closing '}}'", path, idx + 1)
                if not stack:
                    raise ParseError(f"JOINT {name!r} before ROOT", path, idx + 1)
                parent = stack[-1]
                if parent.is_end:
                    raise ParseError(f"JOINT {name!r} inside an End Site", path, idx + 1)
            if name in by_name:
                raise ParseError(f"duplicate joint name {name!r} (first at line "
                                 f"{by_name[name].line + 1})", path, idx + 1)
            node = _Node(name, parent, idx, False)
            if parent is not None:
                parent.children += 1
            nodes.append(node)
            by_name[name] = node
            awaiting = node
        elif kw == "END":
            if len(tokens) < 2 or tokens[1].upper() != "SITE":
                raise ParseError(f"unknown keyword {text[:40]!r} (expected 'End Site')", path,
                                 idx + 1)
            if not stack or stack[-1].is_end:
                raise ParseError("End Site outside a joint", path, idx + 1)
            parent = stack[-1]
            given = text.split(None, 2)[2].strip() if len(tokens) > 2 else ""
            node = _Node(given, parent, idx, True)
            parent.children += 1
            nodes.append(node)
            awaiting = node
        elif kw == "OFFSET":
            if not stack:
                raise ParseError("OFFSET outside a joint", path, idx + 1)
            node = stack[-1]
            if node.offset is not None:
                raise ParseError(f"second OFFSET in {node.name or 'End Site'!r}", path, idx + 1)
            if len(tokens) != 4:
                raise ParseError(f"OFFSET: expected 3 numbers, got {len(tokens) - 1}", path,
                                 idx + 1)
            node.offset = _numbers(tokens[1:], "OFFSET", path, idx)
        elif kw == "CHANNELS":
            if not stack:
                raise ParseError("CHANNELS outside a joint", path, idx + 1)
            node = stack[-1]
            if node.is_end:
                raise ParseError("CHANNELS in an End Site", path, idx + 1)
            if node.channels is not None:
                raise ParseError(f"second CHANNELS line in joint {node.name!r}", path, idx + 1)
            try:
                count = int(tokens[1]) if len(tokens) > 1 else -1
            except ValueError:
                count = -1
            if count < 0 or count > 6:
                raise ParseError("CHANNELS: expected a count (0 to 6) then the channel names, got "
                                 f"{text[:60]!r}", path, idx + 1)
            names = tokens[2:]
            if len(names) != count:
                raise ParseError(f"CHANNELS {count}: got {len(names)} channel names", path,
                                 idx + 1)
            chans = []
            for c in names:
                canon = _CHANNELS.get(c.lower())
                if canon is None:
                    raise ParseError(f"unknown channel {c!r} in joint {node.name!r}; valid: "
                                     f"{', '.join(_CHANNELS.values())}", path, idx + 1)
                if canon in chans:
                    raise ParseError(f"channel {canon} listed twice in joint {node.name!r}",
                                     path, idx + 1)
                chans.append(canon)
            node.channels = tuple(chans)
        elif kw == "MOTION":
            if stack or awaiting is not None:
                open_node = awaiting if awaiting is not None else stack[-1]
                label = open_node.name or f"End Site of {open_node.parent.name!r}"
                raise ParseError(f"truncated hierarchy: MOTION reached while {label!r} (line "
                                 f"{open_node.line + 1}) is still open; missing '}}'", path,
                                 idx + 1)
            if not nodes:
                raise ParseError("MOTION before any ROOT", path, idx + 1)
            motion_line = idx
            break
        else:
            raise ParseError(f"unknown keyword {tokens[0]!r} in HIERARCHY", path, idx + 1)
    if motion_line is None:
        last = n_lines
        if not nodes:
            raise ParseError("truncated hierarchy: no ROOT", path, last)
        if stack or awaiting is not None:
            open_node = awaiting if awaiting is not None else stack[-1]
            label = open_node.name or f"End Site of {open_node.parent.name!r}"
            raise ParseError(f"truncated hierarchy: the file ends while {label!r} (line "
                             f"{open_node.line + 1}) is still open", path, last)
        raise ParseError("no MOTION section after the HIERARCHY", path, last)
    return nodes, motion_line


def _locate_bad_number(lines, start, path):
    for idx in range(start, len(lines)):
        for tok in lines[idx].split():
            try:
                v = float(tok)
            except ValueError:
                raise ParseError(f"MOTION data: {tok[:30]!r} is not a number", path,
                                 idx + 1) from None
            if not math.isfinite(v):
                raise ParseError(f"MOTION data: non-finite value {tok!r}", path, idx + 1)
    raise ParseError("MOTION data: a value is not a finite number", path, start + 1)


def _parse_motion(lines, motion_line, n_channels, path):
    n_lines = len(lines)

    def next_line(i):
        i += 1
        while i < n_lines and not lines[i].strip():
            i += 1
        return i

    i = next_line(motion_line)
    if i >= n_lines:
        raise ParseError("truncated file: expected 'Frames: N' after MOTION", path, n_lines)
    m = _FRAMES_RE.match(lines[i])
    if not m:
        raise ParseError(f"expected 'Frames: N', got {lines[i].strip()[:40]!r}", path, i + 1)
    try:
        n_frames = int(m.group(1))
    except ValueError:
        n_frames = -1
    if n_frames < 0:
        raise ParseError(f"Frames: expected a whole number >= 0, got {m.group(1)!r}", path, i + 1)
    frames_line = i
    i = next_line(i)
    if i >= n_lines:
        raise ParseError("truncated file: expected 'Frame Time: seconds'", path, n_lines)
    m = _FRAME_TIME_RE.match(lines[i])
    if not m:
        raise ParseError(f"expected 'Frame Time: seconds', got {lines[i].strip()[:40]!r}", path,
                         i + 1)
    ft_text = m.group(1)
    try:
        frame_time = float(ft_text)
    except ValueError:
        frame_time = float("nan")
    if not (frame_time > 0 and math.isfinite(frame_time)):
        raise ParseError(f"Frame Time: expected a positive number of seconds, got {ft_text!r}",
                         path, i + 1)
    data_start = i + 1
    body = "\n".join(lines[data_start:])
    try:
        values = np.array(body.split(), dtype=np.float64)
    except ValueError:
        _locate_bad_number(lines, data_start, path)
    if not np.all(np.isfinite(values)):
        _locate_bad_number(lines, data_start, path)
    expected = n_frames * n_channels
    if n_channels == 0 and n_frames > MAX_SAMPLES:  # frames made of nothing: bounded
        raise ParseError(f"Frames: {n_frames} frames without channels is more than the "
                         f"{MAX_SAMPLES:,} a file may expand to", path, frames_line + 1)
    if values.size != expected:
        _frame_count_error(lines, data_start, frames_line, n_frames, n_channels, values.size, path)
    return values.reshape(n_frames, n_channels), frame_time, ft_text


def _frame_count_error(lines, data_start, frames_line, n_frames, n_channels, n_values, path):
    rows = 0
    for idx in range(data_start, len(lines)):
        k = len(lines[idx].split())
        if k == 0:
            continue
        if n_channels and k != n_channels:
            raise ParseError(f"MOTION data: expected {n_channels} values per frame (the "
                             f"HIERARCHY's channels), got {k}", path, idx + 1)
        rows += 1
    if n_channels == 0:
        raise ParseError(f"MOTION data: the HIERARCHY has no channels but {n_values} values "
                         "follow", path, data_start + 1)
    raise ParseError(f"Frames: {n_frames}, but the MOTION data has {rows} frames", path,
                     frames_line + 1)


def parse_bvh(text: str, path: str | os.PathLike | None = None, scale: float = 1.0) -> Motion:
    """A ``Motion`` from the text of a BVH file; ``path`` only names the file in errors."""
    path_s = None if path is None else os.fspath(path)
    if not (isinstance(scale, int | float) and scale > 0 and math.isfinite(scale)):
        raise ManikinError(f"scale: expected a positive finite number, got {scale!r}")
    lines = text.splitlines()
    nodes, motion_line = _parse_hierarchy(lines, path_s)

    joints_nodes = [n for n in nodes if not n.is_end]
    n_channels = sum(len(n.channels or ()) for n in joints_nodes)
    data, frame_time, ft_text = _parse_motion(lines, motion_line, n_channels, path_s)
    T = data.shape[0]

    # skeleton
    joints = []
    end_sites = []
    taken = {n.name for n in joints_nodes}
    no_end_site = []
    for node in joints_nodes:
        chans = node.channels or ()
        rot = "".join(c[0] for c in chans if c.endswith("rotation"))
        has_pos = any(c.endswith("position") for c in chans)
        if has_pos:
            kind = "free"
            axes = rot + "".join(a for a in "XYZ" if a not in rot)
        else:
            kind = {3: "ball", 2: "universal", 1: "hinge", 0: "fixed"}[len(rot)]
            axes = rot or None
        offset = tuple(float(v) * scale for v in node.offset)
        joints.append(Joint(node.name, None if node.parent is None else node.parent.name,
                            offset, kind=kind, axes=axes))
        if node.children == 0:
            no_end_site.append(node.name)
    for node in nodes:
        if not node.is_end:
            continue
        base = node.name or f"{node.parent.name}_end"
        name, k = base, 2
        while name in taken:
            name = f"{base}{k}"
            k += 1
        taken.add(name)
        end_sites.append(EndSite(name, node.parent.name, tuple(v * scale for v in node.offset)))
    name = "" if path_s is None else Path(path_s).stem
    try:
        skeleton = Skeleton(tuple(joints), tuple(end_sites), name=name)
    except SkeletonError as exc:  # pragma: no cover - the parser checks names already
        raise ParseError(str(exc), path_s) from None
    J = len(skeleton.names)

    # channels -> rotations / positions
    rotations = np.zeros((T, J, 4))
    rotations[..., 0] = 1.0
    root_positions = np.empty((T, 3))
    root_positions[:] = skeleton.offsets[0]
    any_translations = any(
        node.parent is not None and any(c.endswith("position") for c in (node.channels or ()))
        for node in joints_nodes
    )
    translations = None
    if any_translations:
        translations = np.empty((T, J, 3))
        translations[:] = skeleton.offsets
    groups: dict[str, tuple[list[int], list[list[int]]]] = {}
    column = 0
    for node in joints_nodes:
        j = skeleton.index(node.name)
        rot_cols, rot_letters = [], ""
        if any(c.endswith("position") for c in node.channels or ()):
            # position channels replace the OFFSET as a whole; a missing component is 0 (Blender)
            if j == 0:
                root_positions[:] = 0.0
            else:
                translations[:, j] = 0.0
        for c in node.channels or ():
            if c.endswith("rotation"):
                rot_cols.append(column)
                rot_letters += c[0]
            else:
                axis = _AXIS_INDEX[c[0]]
                values = data[:, column] * scale
                if j == 0:
                    root_positions[:, axis] = values
                else:
                    translations[:, j, axis] = values
            column += 1
        if rot_letters:
            idx_list, col_list = groups.setdefault(rot_letters, ([], []))
            idx_list.append(j)
            col_list.append(rot_cols)
    for order, (idx_list, col_list) in groups.items():
        angles = data[:, np.array(col_list, dtype=np.int64)]  # (T, K, len(order))
        rotations[:, np.array(idx_list, dtype=np.int64)] = _quat_from_channels(angles, order)
    if translations is not None:
        translations[:, 0] = root_positions

    metadata = {
        "bvh_channels": {n.name: tuple(n.channels or ()) for n in joints_nodes},
        "bvh_frame_time_text": ft_text,
        "bvh_no_end_site": tuple(no_end_site),
        "bvh_scale": float(scale),
        "source": path_s,
    }
    return check_motion(Motion(skeleton, rotations, root_positions, translations, frame_time,
                               name=name, metadata=metadata), path_s)


def load_bvh(path: str | os.PathLike, scale: float = 1.0) -> Motion:
    """Read a BVH file into a ``Motion`` (units multiplied by ``scale``; axes unchanged).

    Raises ``ParseError`` naming the file and the 1-based line of the problem.
    """
    p = Path(path)
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    return parse_bvh(text, os.fspath(path), scale)


# ---------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------
def _format_values(values: np.ndarray) -> np.ndarray:
    """Shortest exact text of each value, snapped to 10 decimals when within 1e-12 relative."""
    v = np.asarray(values, dtype=np.float64)
    snapped = np.round(v, 10)
    close = np.abs(snapped - v) <= 1e-12 * np.maximum(1.0, np.abs(v))
    return np.where(close, snapped, v) + 0.0  # + 0.0 turns -0.0 into 0.0


def _num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _channels_for(motion: Motion, j: int, order_default: str) -> list[str]:
    sk = motion.skeleton
    joint = sk.joints[j]
    meta = motion.metadata.get("bvh_channels") if isinstance(motion.metadata, dict) else None
    chans = None
    if meta and joint.name in meta:
        chans = [_CHANNELS.get(str(c).lower()) for c in meta[joint.name]]
        if any(c is None for c in chans) or len(set(chans)) != len(chans):
            chans = None
    if chans is None:
        axes = joint.axes
        order = axes.upper() if isinstance(axes, str) and len(axes) == 3 else order_default
        chans = [f"{a}rotation" for a in order]
        if j == 0 or joint.kind in ("free", "prismatic"):
            chans = ["Xposition", "Yposition", "Zposition"] + chans
    else:
        rot = "".join(c[0] for c in chans if c.endswith("rotation"))
        if len(rot) < 3:
            # keep the channels only if the rotations are exactly about them, else complete them
            full = rot + "".join(a for a in order_default if a not in rot)
            ang = _channels_from_quat(motion.rotations[:, j], full)
            if ang.size and np.max(np.abs(ang[..., len(rot):])) > 1e-9:
                chans = chans + [f"{a}rotation" for a in full[len(rot):]]
    has_pos = {c[0] for c in chans if c.endswith("position")}
    if len(has_pos) < 3:
        # translations (or the root's position) that the listed channels cannot carry
        if j == 0:
            values = motion.root_positions
        elif motion.translations is not None:
            values = motion.translations[:, j]
        else:
            values = None
        if values is not None and values.size:
            off = sk.offsets[j]
            # what the reader puts in a component without a channel: the OFFSET when the joint
            # has no position channel at all, else 0
            fill = off if not has_pos else np.zeros(3)
            scale = max(1.0, float(np.max(np.abs(off))))
            lost = [a for a in "XYZ" if a not in has_pos and np.max(
                np.abs(values[:, _AXIS_INDEX[a]] - fill[_AXIS_INDEX[a]])) > 1e-12 * scale]
            if lost:  # write all three: readers disagree on what a missing component means
                chans = ["Xposition", "Yposition", "Zposition"] + [
                    c for c in chans if c.endswith("rotation")]
    return chans


def format_bvh(motion: Motion | Skeleton, order: str = DEFAULT_ORDER, *,
               inner_sites: bool | None = None) -> str:
    """The text of a BVH file for ``motion`` (see the module docstring for the conventions).

    A ``Skeleton`` is written as one frame of its rest pose. ``inner_sites``: write the end
    sites of joints that have children too (default: only for a motion read from BVH, which
    had them there; see the module docstring).
    """
    if isinstance(motion, Skeleton):  # its rest pose, one frame
        motion = Motion.rest(motion)
    if not isinstance(motion, Motion):
        raise ManikinError(f"save_bvh: expected a Motion or a Skeleton, got "
                           f"{type(motion).__name__}")
    order = order.upper()
    if len(order) != 3 or set(order) != set("XYZ"):
        raise ManikinError(f"order: expected a permutation of 'XYZ' such as 'ZXY', got {order!r}")
    sk = motion.skeleton
    J = len(sk.names)
    T = motion.n_frames
    for n in list(sk.names) + list(sk.end_site_names):
        if any(ch in n for ch in "{}\r\n") or n != n.strip():
            raise ManikinError(f"joint name {n!r} cannot be written to BVH (braces, line breaks "
                               "or surrounding spaces)")
    channels = [_channels_for(motion, j, order) for j in range(J)]

    # columns of the MOTION block
    columns: list[np.ndarray] = []
    rot_groups: dict[str, list[int]] = {}
    for j, chans in enumerate(channels):
        rot = "".join(c[0] for c in chans if c.endswith("rotation"))
        if rot:
            full = rot + "".join(a for a in order if a not in rot)
            rot_groups.setdefault(full, []).append(j)
    euler: dict[int, tuple[str, np.ndarray]] = {}
    for full, js in rot_groups.items():
        q = motion.rotations[:, js]
        ang = _channels_from_quat(q, full, degrees=False)
        if T > 1:
            ang = _continuous_euler(ang, full)
        ang = np.rad2deg(ang)
        for n, j in enumerate(js):
            euler[j] = (full, ang[:, n])
    for j, chans in enumerate(channels):
        for c in chans:
            if c.endswith("rotation"):
                full, ang = euler[j]
                columns.append(ang[:, full.index(c[0])])
            else:
                a = _AXIS_INDEX[c[0]]
                if j == 0:
                    columns.append(motion.root_positions[:, a])
                elif motion.translations is not None:
                    columns.append(motion.translations[:, j, a])
                else:
                    columns.append(np.full(T, sk.offsets[j, a]))

    # hierarchy
    meta = motion.metadata if isinstance(motion.metadata, dict) else {}
    no_end = set(meta.get("bvh_no_end_site", ())) if "bvh_channels" in meta else set()
    if inner_sites is None:
        inner_sites = "bvh_channels" in meta
    # Position channels replace a joint's OFFSET (Blender, manikin), but three.js's BVHLoader
    # adds them to it: a root written with both shows at twice its height there. A root with
    # position channels gets OFFSET 0 (same positions everywhere) unless the motion came from
    # a BVH file, whose OFFSET is reproduced as read.
    zero_root_offset = "bvh_channels" not in meta and any(
        c.endswith("position") for c in channels[0])
    sites_of: dict[int, list[int]] = {}
    for e, p in enumerate(sk.end_site_parents.tolist()):
        sites_of.setdefault(p, []).append(e)
    children: dict[int, list[int]] = {}
    for j in range(1, J):
        children.setdefault(int(sk.parents[j]), []).append(j)
    out: list[str] = ["HIERARCHY"]

    def vec(v) -> str:
        return " ".join(_num(x) for x in _format_values(np.asarray(v)))

    # depth first without recursion: ("open", j, depth) writes the joint's head and schedules
    # its children, then ("close", j, depth) writes its end sites and closing brace
    todo: list[tuple[str, int, int]] = [("open", 0, 0)]
    while todo:
        step, j, depth = todo.pop()
        pad = "\t" * depth
        if step == "open":
            out.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} {sk.names[j]}")
            out.append(pad + "{")
            offset = np.zeros(3) if j == 0 and zero_root_offset else sk.offsets[j]
            out.append(f"{pad}\tOFFSET {vec(offset)}")
            out.append(f"{pad}\tCHANNELS {len(channels[j])} {' '.join(channels[j])}".rstrip())
            todo.append(("close", j, depth))
            todo.extend(("open", c, depth + 1) for c in reversed(children.get(j, [])))
            continue
        sites = sites_of.get(j, []) if (inner_sites or not children.get(j)) else []
        if not sites and not children.get(j) and sk.names[j] not in no_end:
            off = 0.25 * sk.offsets[j]
            out.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET {vec(off)}",
                        f"{pad}\t}}"])
        for e in sites:
            site = sk.end_site_names[e]
            label = "End Site" if site == f"{sk.names[j]}_end" else f"End Site {site}"
            out.extend([f"{pad}\t{label}", f"{pad}\t{{",
                        f"{pad}\t\tOFFSET {vec(sk.end_site_offsets[e])}", f"{pad}\t}}"])
        out.append(pad + "}")

    ft_text = meta.get("bvh_frame_time_text")
    if not (isinstance(ft_text, str) and _float_or_none(ft_text) == motion.frame_time):
        ft_text = repr(float(motion.frame_time))
    out += ["MOTION", f"Frames: {T}", f"Frame Time: {ft_text}"]
    if columns:
        table = _format_values(np.stack(columns, axis=1))
        out.extend(" ".join(map(_num, row)) for row in table.tolist())
    else:
        out.extend("" for _ in range(T))
    return "\n".join(out) + "\n"


def _float_or_none(text: str):
    try:
        return float(text)
    except ValueError:
        return None


def save_bvh(motion: Motion | Skeleton, path: str | os.PathLike,
             order: str = DEFAULT_ORDER, *, inner_sites: bool | None = None) -> None:
    """Write ``motion`` to a BVH file at ``path`` (atomically: a temporary file, then rename).

    Joints read from BVH keep their channels and order (``motion.metadata["bvh_channels"]``);
    others get ``order`` (default ``"ZXY"``) unless their ``axes`` name a 3-letter order.
    """
    from .._files import atomic_write_text

    atomic_write_text(path, format_bvh(motion, order, inner_sites=inner_sites))
