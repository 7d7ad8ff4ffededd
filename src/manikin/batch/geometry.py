"""Anatomical joint angles measured from a capture's joint positions (the ``stats`` screen).

``geometry_angles(motion, name_map, up)`` finds the capture joints through the name map (the
capture joints mapped to the H-Anim ``l_hip``, ``l_knee``, ``l_talocrural``, ``l_shoulder``,
``l_elbow``, ``l_radiocarpal`` and their right twins, the neck ``vt1``/``vc4`` and the head
``skullbase``), takes their world positions every frame (turned to +Y up with ``up``), and
measures the angles that matter for ergonomics from that geometry alone: no fitting, no rest
pose, no skeleton proportions. Each angle is expressed about an axis of the H-Anim joint whose
limits it is compared with, in that joint's sign convention (``docs/models.md``), so it can be
compared with ``manikin.models.humanoid(loa=1)`` limits as they are.

Frames (right-handed, +X the figure's left, +Y up, +Z the way the figure faces):

- **pelvis**: origin between the hips; X along ``l_hip − r_hip`` made horizontal; Y the world
  up; Z = X × Y. The pelvis is taken level: its tilt is not seen by hip joint centres.
- **thorax**: Y along the trunk line, from between the hips to the thorax top (the joint mapped
  to ``vt1``, else ``vc4``, else the midpoint of the shoulders); X along ``l_shoulder −
  r_shoulder`` made perpendicular to Y; Z = X × Y.

Angles (``MEASURES``), in radians:

- **trunk** (``vl5``, the LOA1 joint that carries the whole thoracolumbar range): the thorax
  frame in the pelvis frame as intrinsic XZY Euler angles (the humanoid spine's order): X
  flexion (+) / extension, Z lateral bend (− to the left), Y axial rotation (+ to the left).
- **hip** (``l_hip``/``r_hip``, XZY): the thigh direction (hip → knee) in the pelvis frame as
  the X and Z angles of an XZY rotation taking the rest direction −Y to it (the Y twist does
  not move the bone, so it is not measured): X flexion (−) / extension, Z abduction (+ left,
  − right). Of the two Euler solutions, the smaller rotation (``_nearer_limits``).
- **shoulder** (``l_shoulder``/``r_shoulder``, XZY, LOA1: the whole shoulder complex, as a
  humerus seen from the thorax includes the clavicle's share): the upper arm (shoulder →
  elbow) in the thorax frame, as the hip.
- **knee** (``l_knee``/``r_knee``, hinge X): the angle between thigh (hip → knee) and shank
  (knee → ankle), + flexion; negative (hyperextension) when the bend is about −X of the
  pelvis (the ankle in front of the thigh's line).
- **elbow** (``l_elbow``/``r_elbow``, hinge X): the angle between upper arm and forearm
  (elbow → wrist), − flexion. Three points cannot tell hyperextension from flexion without the
  hinge axis, so the elbow is never reported past 0.
- **neck** (``skullbase``, LOA1: the whole cervical range): the neck line (thorax top →
  ``skullbase``) in the thorax frame, X flexion (+) / extension, Z lateral bend (− left); 0
  when the neck continues the trunk line.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ManikinError

#: (H-Anim joint whose limits apply, axis letter, slot in the joint's axes, label) per measure
MEASURES = (
    ("vl5", "X", 0, "trunk flexion (+) / extension (-)"),
    ("vl5", "Z", 1, "trunk lateral bend (- left / + right)"),
    ("vl5", "Y", 2, "trunk axial rotation (+ left / - right)"),
    ("l_hip", "X", 0, "left hip flexion (-) / extension (+)"),
    ("l_hip", "Z", 1, "left hip abduction (+) / adduction (-)"),
    ("r_hip", "X", 0, "right hip flexion (-) / extension (+)"),
    ("r_hip", "Z", 1, "right hip abduction (-) / adduction (+)"),
    ("l_knee", "X", 0, "left knee flexion (+) / hyperextension (-)"),
    ("r_knee", "X", 0, "right knee flexion (+) / hyperextension (-)"),
    ("l_shoulder", "X", 0, "left shoulder flexion (-) / extension (+)"),
    ("l_shoulder", "Z", 1, "left shoulder abduction (+) / adduction (-)"),
    ("r_shoulder", "X", 0, "right shoulder flexion (-) / extension (+)"),
    ("r_shoulder", "Z", 1, "right shoulder abduction (-) / adduction (+)"),
    ("l_elbow", "X", 0, "left elbow flexion (-)"),
    ("r_elbow", "X", 0, "right elbow flexion (-)"),
    ("skullbase", "X", 0, "neck flexion (+) / extension (-)"),
    ("skullbase", "Z", 1, "neck lateral bend (- left / + right)"),
)


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < 1e-12):
        raise ManikinError(f"stats: {what} has zero length in some frame; cannot build a frame")
    return v / n


def _frame(x: np.ndarray, y: np.ndarray, keep: str, what: str) -> np.ndarray:
    """``(T, 3, 3)`` rotation whose columns are the frame's X, Y, Z axes in the world; ``keep``
    says which of ``x``/``y`` is kept exactly (the other is made perpendicular to it)."""
    if keep == "y":
        y = _unit(y, what)
        x = _unit(x - np.sum(x * y, -1, keepdims=True) * y, what)
    else:
        x = _unit(x, what)
        y = _unit(y - np.sum(x * y, -1, keepdims=True) * x, what)
    return np.stack([x, y, np.cross(x, y)], axis=-1)


def _local(frame: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors ``(T, 3)`` in world axes → in the frame's axes."""
    return np.einsum("tji,tj->ti", frame, v)


def _xz_of_direction(d: np.ndarray, rest: float) -> tuple[np.ndarray, np.ndarray]:
    """X and Z angles of ``R = Rx(a) Rz(b) Ry(c)`` taking ``rest`` · Y (+1 or −1) to the unit
    ``d``: ``R (0, s, 0) = s (−sin b, cos b cos a, cos b sin a)``."""
    d = d * rest
    a = np.arctan2(d[:, 2], d[:, 1])
    b = np.arcsin(np.clip(-d[:, 0], -1.0, 1.0))
    return a, b


def _excess(x, lo, hi):
    return np.maximum(lo - x, 0) + np.maximum(x - hi, 0)


def _unwrapped(x, lo, hi):
    """``x``, ``x − 2π`` or ``x + 2π``, whichever is nearest the range ``[lo, hi]`` (``x`` on a
    tie): an arm raised past the vertical reads 185° of flexion, not 175° of extension."""
    cands = np.stack([x, x - 2 * np.pi, x + 2 * np.pi])
    k = np.argmin(_excess(cands, lo, hi), axis=0)
    return np.take_along_axis(cands, k[None], 0)[0]


def _nearer_limits(a, b, lo, hi):
    """Of the two XZ solutions ``(a, b)`` and ``(a + π, π − b)`` (each angle taken modulo 2π
    nearest its range), the smaller rotation ``|x| + |z|``; on a tie the one nearer the box.

    The smaller rotation keeps a real exceedance visible (a right arm 70° behind the body is
    extension 70°, not flexion 110° with abduction 170°, which the wide shoulder box allows)
    and still reads an arm raised sideways to 150° as abduction 150°.
    """
    sols = []
    for x, z in ((a, b), (a + np.pi, np.pi - b)):
        x, z = _unwrapped(x, lo[0], hi[0]), _unwrapped(z, lo[1], hi[1])
        sols.append((x, z, np.abs(x) + np.abs(z),
                     _excess(x, lo[0], hi[0]) + _excess(z, lo[1], hi[1])))
    d = sols[1][2] - sols[0][2]
    alt = (d < -1e-9) | ((np.abs(d) <= 1e-9) & (sols[1][3] < sols[0][3] - 1e-12))
    return np.where(alt, sols[1][0], sols[0][0]), np.where(alt, sols[1][1], sols[0][1])


def _elementary(angle: np.ndarray, axis: int) -> np.ndarray:
    """``(T, 3, 3)`` rotations by ``angle`` about the world axis ``axis`` (0 X, 1 Y, 2 Z)."""
    from ..rotations import matrix_from_quat, quat_from_axis_angle

    e = np.zeros(3)
    e[axis] = 1.0
    return matrix_from_quat(quat_from_axis_angle(e, angle))


def _signed_angle(u: np.ndarray, v: np.ndarray, axis: np.ndarray | None) -> np.ndarray:
    """Angle from ``u`` to ``v`` (unit vectors), negative when their cross product points
    against ``axis`` (unsigned for ``axis=None``)."""
    c = np.cross(u, v)
    s = np.linalg.norm(c, axis=-1)
    if axis is not None:
        s = np.where(np.sum(c * axis, -1) < 0, -s, s)
    return np.arctan2(s, np.clip(np.sum(u * v, -1), -1.0, 1.0))


def limits_model():
    """The humanoid whose limits the geometric angles are compared with (LOA1: one joint for
    the whole thoracolumbar spine, the whole neck, the whole shoulder complex)."""
    from ..models import humanoid

    return humanoid(1.75, loa=1)


def geometry_angles(motion, name_map=None, up: str | None = None):
    """``(angles, info)``: ``angles`` maps ``(joint, axis)`` of ``MEASURES`` to ``(T,)`` radians,
    for the measures whose capture joints the name map finds; ``info`` has ``name_map``, ``up``
    and ``points`` (H-Anim name → capture name used)."""
    from .fit import _up_rotation
    from .namemap import choose_map

    sk = motion.skeleton
    names = list(sk.names) + list(sk.end_site_names)
    nm, found = choose_map(names, name_map)
    up = (up or nm.up or "Y").upper()
    R_up = _up_rotation(up)
    by_target = {f[2]: f for f in found}
    world = motion.positions(end_sites=True)

    def have(*targets):
        return all(t in by_target for t in targets)

    def P(target):
        return world[:, by_target[target][0]] @ R_up.T

    model = limits_model()

    def box(joint):
        j = model.index(joint)
        return model.lower[j], model.upper[j]

    out: dict = {}
    used = set()
    if not have("l_hip", "r_hip"):
        raise ManikinError(f"stats: name map {nm.name!r} does not find both hips (l_hip, r_hip) "
                           "in this skeleton; the geometric screen needs them for the pelvis "
                           f"frame. Skeleton joints: {', '.join(names[:40])}")
    used |= {"l_hip", "r_hip"}
    hip_l, hip_r = P("l_hip"), P("r_hip")
    centre = 0.5 * (hip_l + hip_r)
    upv = np.broadcast_to(np.array([0.0, 1.0, 0.0]), centre.shape)
    pelvis = _frame(hip_l - hip_r, upv, "y", "the line between the hips (made horizontal)")
    thorax = None
    if have("l_shoulder", "r_shoulder"):
        sh_l, sh_r = P("l_shoulder"), P("r_shoulder")
        top_name = next((t for t in ("vt1", "vc4") if have(t)), None)
        top = P(top_name) if top_name else 0.5 * (sh_l + sh_r)
        used |= {"l_shoulder", "r_shoulder"} | ({top_name} if top_name else set())
        thorax = _frame(sh_l - sh_r, top - centre, "y", "the trunk line or the shoulder line")
        # trunk: the thorax frame in the pelvis frame, intrinsic XZY (R = Rx Rz Ry)
        R = np.einsum("tji,tjk->tik", pelvis, thorax)
        a, b = _xz_of_direction(R[:, :, 1], 1.0)
        # Ry(c) = Rz(b)ᵀ Rx(a)ᵀ R: its first row is (cos c, 0, sin c)
        Ry = np.swapaxes(_elementary(b, 2), -1, -2) @ np.swapaxes(_elementary(a, 0), -1, -2) @ R
        c = np.arctan2(Ry[:, 0, 2], Ry[:, 0, 0])
        out[("vl5", "X")], out[("vl5", "Z")], out[("vl5", "Y")] = a, b, c
    def limb(frame, root, mid, end, upper, lower, hinge_axis, sign):
        """A leg or an arm: the root joint's X / Z from the upper segment's direction in
        ``frame``, the mid joint's hinge angle (times ``sign``) between the two segments."""
        used.add(mid)
        top = _unit(P(mid) - P(root), f"the {upper}")
        a, b = _xz_of_direction(_local(frame, top), -1.0)
        a, b = _nearer_limits(a, b, *box(root))
        out[(root, "X")], out[(root, "Z")] = a, b
        if have(end):
            used.add(end)
            bottom = _unit(P(end) - P(mid), f"the {lower}")
            out[(mid, "X")] = sign * _signed_angle(top, bottom, hinge_axis)

    for side in ("l", "r"):
        if have(f"{side}_knee"):
            limb(pelvis, f"{side}_hip", f"{side}_knee", f"{side}_talocrural", f"{side} thigh",
                 f"{side} shank", pelvis[:, :, 0], 1.0)
        if thorax is not None and have(f"{side}_elbow"):
            limb(thorax, f"{side}_shoulder", f"{side}_elbow", f"{side}_radiocarpal",
                 f"{side} upper arm", f"{side} forearm", None, -1.0)
    if thorax is not None and have("skullbase"):
        base = next((t for t in ("vt1", "vc4") if have(t)), None)
        if base is not None:
            used |= {"skullbase", base}
            neck = _unit(P("skullbase") - P(base), "the neck")
            a, b = _xz_of_direction(_local(thorax, neck), 1.0)
            out[("skullbase", "X")], out[("skullbase", "Z")] = a, b
    points = {t: by_target[t][1] for t in sorted(used)}
    return out, {"name_map": nm.name, "up": up, "points": points}


def geometry_stats(motion, key: str, name_map=None, up: str | None = None):
    """``(rows, info)``: rows of the stats table (``method`` ``geometry``) for ``motion``."""
    angles, info = geometry_angles(motion, name_map, up)
    model = limits_model()
    T = motion.n_frames
    rows = []
    for joint, axis, slot, label in MEASURES:
        a = angles.get((joint, axis))
        if a is None:
            continue
        j = model.index(joint)
        lo, hi = float(model.lower[j, slot]), float(model.upper[j, slot])
        below = int(np.sum(a < lo - 1e-9)) if math.isfinite(lo) else 0
        above = int(np.sum(a > hi + 1e-9)) if math.isfinite(hi) else 0
        rows.append({
            "clip": key, "joint": joint, "axis": axis, "frames": T,
            "min_deg": math.degrees(float(a.min())), "max_deg": math.degrees(float(a.max())),
            "range_deg": math.degrees(float(a.max() - a.min())),
            "lower_deg": math.degrees(lo) if math.isfinite(lo) else float("nan"),
            "upper_deg": math.degrees(hi) if math.isfinite(hi) else float("nan"),
            "frames_below": below, "frames_above": above, "frames_outside": below + above,
            "fraction_outside": (below + above) / T, "method": "geometry", "measure": label,
        })
    return rows, info
