"""Retarget a capture onto a target skeleton by segment directions (see docs/retargeting.md).

1. Map both skeletons to anatomical roles (``mapping``, ``targets``).
2. Bring the capture into the target's world: metres (``scale``), the target's up axis.
3. Rest-pose compensation: the target's rest frame is turned onto the capture's rest frame
   (pelvis up, hip line), then each segment's rest direction onto the capture's (a T-pose capture
   on an A-pose target, a robot with bent elbows at rest).
4. Each target segment (upper arm, shank, ... and the spine and neck, resampled along the
   capture's spine by arc length) takes the capture's world rotation change since rest for its
   twist, swung so that it points exactly along the captured segment; the joint chain above it
   is solved for that rotation inside the joint limits (``chains``). The target keeps its own
   bone lengths.
5. Root motion: the hips centre follows the capture's, its displacement scaled by the
   leg-length ratio, its height above the floor too.
6. Contacts: feet that the capture plants (slow and near its floor) are pinned on the target
   and the legs corrected by analytic two-bone IK (``contacts``); ``keep=("hands",)`` does the
   same for the wrists at the capture's world positions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ManikinError
from ..rotations import quat_apply, quat_conjugate, quat_multiply
from .chains import Chain, is_ancestor, local_rotations, quat_between, solve_chain

#: (low, high, metres per unit, label): plausible figure sizes (largest rest-pose extent) per unit
UNIT_RANGES = (
    (0.8, 2.6, 1.0, "metres"),
    (80.0, 260.0, 0.01, "centimetres"),
    (800.0, 2600.0, 0.001, "millimetres"),
    (35.0, 80.0, 0.0254, "inches"),
    (14.0, 35.0, 0.0254 / 0.45, "CMU units (inches / 0.45)"),
)

#: limb segments (proximal role, distal role), per side
LIMB_SEGMENTS = (("clavicle", "shoulder"), ("shoulder", "elbow"), ("elbow", "wrist"),
                 ("wrist", "hand_tip"), ("hip", "knee"), ("knee", "ankle"), ("ankle", "toe"),
                 ("toe", "toe_tip"))
#: metres (for a 0.85 m leg) of a planted foot's drift that the root motion takes up
ROOT_DRIFT = 0.025
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_ID = np.array([1.0, 0.0, 0.0, 0.0])


def estimate_units(size: float) -> tuple[float, str]:
    """``(metres per file unit, label)`` for a figure whose rest pose spans ``size`` file units.

    Raises ``ManikinError`` when no unit makes it a plausible human (0.8 to 2.6 m).
    """
    for lo, hi, f, label in UNIT_RANGES:
        if lo <= size <= hi:
            return f, label
    raise ManikinError(f"cannot tell the units of a figure {size:.4g} units across; pass the "
                       "metres per file unit with --scale (e.g. 0.01 for centimetres)")


@dataclass(frozen=True, eq=False)
class RetargetResult:
    """What ``retarget`` returns.

    motion: the clip on the target skeleton (metres, the target's world and up axis).
    skeleton: the target skeleton (personalised with ``proportions="capture"``).
    source_map: the capture's ``RigMap``; target_names: role → target point name.
    pairs: ``[(role, target point name, capture point name)]`` of every mapped role.
    reference: ``(T, R, 3)`` where each mapped role should be: the capture about its hips
        centre scaled by ``ratio``, at the target's hips (metres; order of ``pairs``).
    positions: ``(T, R, 3)`` where the target's role points are.
    capture: ``(T, N, 3)`` the capture's points in the target's world (metres).
    contacts: ``{"l": (T,) bool, "r": ...}`` frames where the capture plants each foot.
    planted: ``{"l": (T,) role index or -1}`` which foot point is planted.
    ratio: target / capture leg length. scale: metres per capture unit; units: how chosen.
    up: the capture's up axis (``"+Y"``...). floor: the capture's floor height (metres).
    configuration: ``(T, n)`` hinge/prismatic joint values in ``configuration_names`` order
        (the robot's joint trajectories); joint_names: those names.
    """

    motion: object
    skeleton: object
    source_map: object
    target_names: dict
    pairs: tuple
    reference: np.ndarray
    positions: np.ndarray
    capture: np.ndarray
    contacts: dict
    planted: dict
    ratio: float
    scale: float
    units: str
    up: str
    floor: float
    configuration: np.ndarray
    joint_names: tuple
    target_label: str = ""
    notes: tuple = field(default=())
    heights: dict = field(default_factory=dict)
    up_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))

    def map_table(self) -> list[tuple[str, str, str]]:
        """``[(role, capture name, target name)]`` (for ``--show-map``; see ``map_table``)."""
        return _map_rows(self.source_map, self.target_names)


def _map_rows(smap, target_names) -> list[tuple[str, str, str]]:
    return [(role, name, target_names[role]) for role, name in smap.table()
            if role in target_names]


def map_table(skeleton, target="adult", *, name_map=None, stature=None):
    """What ``retarget`` would map, without retargeting: ``(capture RigMap, target label,
    [(role, capture name, target name)])`` in the order of ``RigMap.table`` (for ``manikin
    batch fit --show-map``). Raises ``ManikinError`` as ``retarget`` does for a rig that is not
    humanoid."""
    from .targets import target_rig

    smap = source_map(skeleton, name_map)
    trig = target_rig(target, stature=stature)
    return smap, trig.label, _map_rows(smap, trig.names)


def source_map(skeleton, name_map=None):
    """The capture's ``RigMap``: automatic, or from a preset / JSON name map / dict."""
    from .mapping import auto_map, map_from_names

    if name_map is None:
        return auto_map(skeleton)
    from ..batch.namemap import load_name_map

    nm = load_name_map(name_map)
    return map_from_names(skeleton, nm.joints, nm.name)


def _up_vector(up) -> np.ndarray:
    s = str(up).upper().strip()
    sign = -1.0 if s.startswith("-") else 1.0
    s = s.lstrip("+-")
    if s not in _AXES:
        raise ManikinError(f"up must be one of X, Y, Z (optionally signed), got {up!r}")
    return sign * np.array(_AXES[s])


def _nearest_axis(v: np.ndarray) -> tuple[np.ndarray, str]:
    k = int(np.argmax(np.abs(v)))
    s = 1.0 if v[k] > 0 else -1.0
    out = np.zeros(3)
    out[k] = s
    return out, ("+" if s > 0 else "-") + "XYZ"[k]


def _frame(up: np.ndarray, left: np.ndarray) -> np.ndarray:
    """Rotation matrix with columns (left, up, forward) from an up and a left direction."""
    e_up = up / np.linalg.norm(up)
    e_left = left - np.dot(left, e_up) * e_up
    n = np.linalg.norm(e_left)
    if n < 1e-9:
        raise ManikinError("the rest pose has its hips in line with its spine; cannot find "
                           "its facing")
    e_left /= n
    return np.stack([e_left, e_up, np.cross(e_left, e_up)], axis=1)


def _quat_from_matrix(m: np.ndarray) -> np.ndarray:
    from ..rotations import quat_from_matrix

    return quat_from_matrix(m)


def _point_positions(wr, wp, point) -> np.ndarray:
    j, off = point
    if not np.any(off):
        return wp[..., j, :]
    return wp[..., j, :] + quat_apply(wr[..., j, :], off)


@dataclass
class _Segment:
    a: tuple          # target (joint, offset)
    b: tuple
    src: np.ndarray   # (T, 3) capture direction in the target world, or None
    src_rest: np.ndarray  # (3,) at rest, or None
    twist: int        # capture joint whose rotation change gives the twist
    role: str
    B: int = -1


def retarget(motion, target="adult", *, name_map=None, scale: float | None = None,
             up: str | None = None, stature: float | None = None,
             proportions: str = "target", keep=(), contacts: bool = True,
             limits: bool | None = None) -> RetargetResult:
    """Retarget ``motion`` (any humanoid capture) onto ``target``.

    target: ``"adult"`` / ``"child"`` (the H-Anim LOA2 figures), a model name, a ``Skeleton``
        (an H-Anim figure, a URDF robot, an MJCF humanoid, another character) or a file path
        (``.urdf``, ``.xml`` MJCF, ``.bvh``...). See ``targets.target_rig``.
    name_map: the capture's map (a preset such as ``"cmu"``, a JSON path, a dict); default
        automatic. scale: metres per capture unit (default estimated from its size). up: the
        capture's up axis (``"Y"``, ``"Z"``, ``"-Z"``...; default from the motion).
    stature: of an H-Anim figure (default: the capture's own for ``"adult"``, 1.15 m for
        ``"child"``). proportions: ``"target"`` (the figure's own bone lengths) or
        ``"capture"`` (the H-Anim figure rebuilt with the capture's bone lengths).
    keep: ``("hands",)`` to hold the wrists at the capture's world positions.
    contacts: pin the feet the capture plants. limits: hold the target's joint limits;
        default: yes for robots and other skeletons, no for the H-Anim figures (their limits
        are ranges about a rest pose with bent knees and a curved spine, which a capture's
        straight legs and spine leave; ``docs/retargeting.md`` has the numbers both ways).
    """
    from ..kinematics import forward_kinematics
    from .targets import target_rig

    keep = tuple(keep or ())
    for k in keep:
        if k not in ("hands", "feet"):
            raise ManikinError(f"keep: expected 'hands' (or 'feet'), got {k!r}")
    if proportions not in ("target", "capture"):
        raise ManikinError(f"proportions: expected 'target' or 'capture', got {proportions!r}")
    sk = motion.skeleton
    smap = source_map(sk, name_map)
    roles_s = smap.roles
    rest_file = sk.rest_points()
    if scale is not None:
        if not (scale > 0 and math.isfinite(scale)):
            raise ManikinError(f"scale must be a positive number of metres per unit, got {scale}")
        units, units_label = float(scale), "given"
    else:
        size = float(np.max(rest_file.max(axis=0) - rest_file.min(axis=0)))
        units, units_label = estimate_units(size)
        units_label = f"estimated: {units_label}"
    P_file = motion.positions(end_sites=True)
    S_world, _ = motion.world()
    if up is None:
        d = np.mean(P_file[:, roles_s["neck_base"]] - P_file[:, roles_s["pelvis"]], axis=0)
        up_s, up_label = _nearest_axis(d)
    else:
        up_s = _up_vector(up)
        up_label = str(up).upper()
    # ---- target
    if stature is None and isinstance(target, str) and target == "adult":
        stature = _capture_stature(rest_file * units, smap)
    trig = target_rig(target, stature=stature)
    up_t = trig.up
    g = quat_between(up_s, up_t)
    P = quat_apply(g, P_file) * units  # (T, N, 3) capture in the target world, metres
    rest_s = quat_apply(g, rest_file) * units
    S0 = forward_kinematics(sk, sk.rest_rotations, sk.offsets[0])[0]
    # capture world rotation change since rest, in the target world: g S(t) S0⁻¹ g⁻¹
    dS = quat_multiply(quat_multiply(g, quat_multiply(S_world, quat_conjugate(S0))),
                       quat_conjugate(g))
    if proportions == "capture":
        if not trig.humanoid:
            raise ManikinError("proportions='capture' needs an H-Anim figure as the target")
        trig = _personalised(trig, smap, rest_s)
    tsk = trig.skeleton
    if limits is None:
        limits = not trig.humanoid
    T = P.shape[0]
    wr0, wp0 = forward_kinematics(tsk, tsk.rest_rotations, tsk.offsets[0])
    tp = {r: _point_positions(wr0, wp0, p) for r, p in trig.points.items()}

    def src_joint(i):  # the capture joint that carries point i
        return i if i < len(sk.names) else int(sk.end_site_parents[i - len(sk.names)])

    def src_driver(i):  # the capture joint whose rotation turns the segment ending at point i
        return int(sk.parents[i]) if i < len(sk.names) else src_joint(i)

    # ---- rest alignment (target rest frame onto the capture's)
    F_s = _frame(rest_s[roles_s["neck_base"]] - rest_s[roles_s["pelvis"]],
                 rest_s[roles_s["l_hip"]] - rest_s[roles_s["r_hip"]])
    F_t = _frame(tp["neck_base"] - tp["pelvis"], tp["l_hip"] - tp["r_hip"])
    R_rest = _quat_from_matrix(F_s @ F_t.T)
    # ---- segments
    segs = _axial_segments(trig, wr0, wp0, smap, rest_s, P, src_driver)
    for side in "lr":
        for a, b in LIMB_SEGMENTS:
            ra, rb = f"{side}_{a}", f"{side}_{b}"
            if ra in roles_s and rb in roles_s and ra in trig.points and rb in trig.points:
                ia, ib = roles_s[ra], roles_s[rb]
                if min(np.linalg.norm(rest_s[ib] - rest_s[ia]),
                       np.linalg.norm(tp[rb] - tp[ra])) < 1e-6:
                    continue  # a zero-length bone on either side points nowhere
                segs.append(_Segment(trig.points[ra], trig.points[rb], P[:, ib] - P[:, ia],
                                     rest_s[ib] - rest_s[ia], src_driver(ib), rb))
    driven = {}
    frozen = set()  # joints inside a segment's span: held at rest so the segment stays rigid
    for s in segs:
        ja, (jb, off_b) = s.a[0], s.b
        s.B = ja
        k = jb if np.any(off_b) else int(tsk.parents[jb])
        while k >= 0 and k != ja:
            frozen.add(k)
            k = int(tsk.parents[k])
        driven.setdefault(s.B, s)
    pelvis_joint = trig.points["pelvis"][0]
    if pelvis_joint not in driven:  # the spine starts on the pelvis: aim the hip line instead
        il, ir = roles_s["l_hip"], roles_s["r_hip"]
        driven[pelvis_joint] = _Segment(trig.points["r_hip"], trig.points["l_hip"],
                                        P[:, il] - P[:, ir], rest_s[il] - rest_s[ir],
                                        src_joint(roles_s["pelvis"]), "pelvis", pelvis_joint)
    chains = _chains(tsk, driven, frozen)
    # ---- wanted world rotations of every driven body
    wanted = {}
    for B, s in driven.items():
        d_t0 = _point_positions(wr0, wp0, s.b) - _point_positions(wr0, wp0, s.a)
        d_t0 = d_t0 / max(np.linalg.norm(d_t0), 1e-12)
        u = quat_apply(quat_conjugate(wr0[B]), d_t0)
        chains[B].direction = u
        base_rest = quat_multiply(R_rest, wr0[B])
        if s.src_rest is not None and np.linalg.norm(s.src_rest) > 1e-9:
            M = quat_between(quat_apply(R_rest, d_t0), s.src_rest)
            base_rest = quat_multiply(M, base_rest)
        base = quat_multiply(dS[:, s.twist], base_rest)
        if s.src is not None:
            n = np.linalg.norm(s.src, axis=-1, keepdims=True)
            cur = quat_apply(base, u)
            want = np.where(n > 1e-9, s.src / np.maximum(n, 1e-300), cur)
            base = quat_multiply(quat_between(cur, want), base)
        wanted[B] = base
    _plane_twist(tsk, chains, driven, wanted, limits)
    L = np.broadcast_to(tsk.rest_rotations, (T, len(tsk.names), 4)).copy()
    solver = _Solver(tsk, chains, L, limits)
    solver.by_role = {s.role: B for B, s in driven.items()}
    solver.wanted = wanted
    solver.dt = motion.frame_time
    for B in sorted(chains):
        solver.solve(B, wanted[B])
    wr, wp = forward_kinematics(tsk, L, np.zeros(3))
    # ---- root motion
    leg_s = _leg_length(rest_s, roles_s)
    leg_t = _leg_length_points(tp)
    ratio = leg_t / leg_s
    foot_roles = [r for r in ("ankle", "toe", "toe_tip", "heel")]
    fr_s = [f"{s}_{r}" for s in "lr" for r in foot_roles if f"{s}_{r}" in roles_s]
    fr_t = [f"{s}_{r}" for s in "lr" for r in foot_roles if f"{s}_{r}" in tp]
    # each capture foot point's standing height: its low percentile over the clip (a rig's
    # rest pose may hold the feet otherwise than it stands on them)
    ground = {r: float(np.percentile(P[:, roles_s[r]] @ up_t, 5)) for r in fr_s}
    floor_s = min(ground.values())
    rh_s = {r: g - floor_s for r, g in ground.items()}
    floor_rest_s = float(min(rest_s[roles_s[r]] @ up_t for r in fr_s))
    h_rest_t = {r: float(tp[r] @ up_t) for r in fr_t}
    floor_rest_t = min(h_rest_t.values())
    rh_t = {r: h - floor_rest_t for r, h in h_rest_t.items()}
    H_s = 0.5 * (P[:, roles_s["l_hip"]] + P[:, roles_s["r_hip"]])
    hc_rest_s = float(0.5 * (rest_s[roles_s["l_hip"]] + rest_s[roles_s["r_hip"]]) @ up_t
                      - floor_rest_s)
    hc_rest_t = float(0.5 * (tp["l_hip"] + tp["r_hip"]) @ up_t - floor_rest_t)
    horiz = H_s - (H_s @ up_t)[:, None] * up_t
    H_t = horiz[:1] + ratio * (horiz - horiz[:1])
    height = hc_rest_t + ratio * ((H_s @ up_t) - floor_s - hc_rest_s)
    H_t = H_t + height[:, None] * up_t
    c_t = 0.5 * (_point_positions(wr, wp, trig.points["l_hip"])
                 + _point_positions(wr, wp, trig.points["r_hip"]))
    root = H_t - c_t
    # ---- contacts
    from .contacts import detect_contacts, pin_limb

    dt = motion.frame_time
    contact, planted = {}, {}
    foot_pts = {}
    for side in "lr":
        pts = [r for r in (f"{side}_ankle", f"{side}_toe") if r in roles_s and r in tp]
        c, which = detect_contacts(P[:, [roles_s[r] for r in pts]], [rh_s[r] for r in pts],
                                   floor_s, up_t, dt, leg_s)
        contact[side], planted[side], foot_pts[side] = c, which, pts
    dz, dh = _ground_offset(trig, wr, wp, root, P, roles_s, planted, foot_pts, rh_t, rh_s,
                            floor_s, ratio, up_t, dt)
    dz = dz[:, None] * up_t
    # the root takes up a stance foot's drift of a few centimetres (legs that copy the
    # capture's directions); a larger one (legs held by joint limits) is the IK's
    cap = ROOT_DRIFT * leg_t / 0.85
    dh = dh * np.minimum(1.0, cap / np.maximum(np.linalg.norm(dh, axis=-1), 1e-300))[:, None]
    root, H_t = root + dz + (dh if contacts else 0.0), H_t + dz
    for side in "lr":
        c, which, pts = contact[side], planted[side], foot_pts[side]
        if contacts and c.any() and all(f"{side}_{r}" in trig.points for r in
                                        ("hip", "knee", "ankle")):
            wr, wp = pin_limb(solver, trig, side, "foot", pts, c, which, wr, wp, root,
                              rh_t, floor_rest_t, ratio, P, roles_s, floor_s, rh_s, up_t)
    if "hands" in keep:
        for side in "lr":
            if all(f"{side}_{r}" in trig.points for r in ("shoulder", "elbow", "wrist")):
                wr, wp = pin_limb(solver, trig, side, "hand", None, None, None, wr, wp, root,
                                  None, None, ratio, P, roles_s, None, None, up_t)
    from ..motion import Motion

    rotations = solver.L
    wp = wp + root[:, None, :]
    roles, seen = [], []
    order = [r for r in trig.points if r != "chest"] + ["chest"] * ("chest" in trig.points)
    for r in order:  # one role per target point (H-Anim's vt1 is chest and neck base)
        if r in roles_s and not any(trig.points[r][0] == trig.points[o][0] and np.allclose(
                trig.points[r][1], trig.points[o][1]) for o in seen):
            roles.append(r)
            seen.append(r)
    positions = np.stack([_point_positions(wr, wp, trig.points[r]) for r in roles], axis=1)
    idx = [roles_s[r] for r in roles]
    reference = H_t[:, None, :] + ratio * (P[:, idx] - H_s[:, None, :])
    from ..io.urdf import configuration_names

    conf, jnames = _configuration(tsk, rotations), tuple(configuration_names(tsk))
    out = Motion(tsk, rotations, root + tsk.offsets[0] * 0, None, motion.frame_time,
                 motion.name, {"source": f"retarget of {motion.name or 'a capture'} onto "
                                         f"{trig.label}"})
    pairs = tuple((r, trig.names[r], smap.names[roles_s[r]]) for r in roles)
    return RetargetResult(out, tsk, smap, dict(trig.names), pairs, reference, positions, P,
                          contact, planted, float(ratio), units, units_label, up_label, floor_s,
                          conf, jnames, trig.label, smap.notes,
                          {r: {"target": rh_t[r], "capture": rh_s[r]} for r in rh_t if r in rh_s},
                          up_t)


def _ground_offset(trig, wr, wp, root, P, roles_s, planted, foot_pts, rh_t, rh_s, floor_s,
                   ratio, up, dt) -> tuple[np.ndarray, np.ndarray]:
    """Corrections of the root, ``(T,)`` vertical and ``(T, 3)`` horizontal, that bring the
    planted feet where ``contacts.pin_limb`` will pin them: at their expected height (the
    capture's scaled height above its floor, on the target's standing height) and, over each
    run of contact frames, moving only as the capture's own foot does (scaled). Interpolated
    between contacts and smoothed over 0.1 s: the legs, not the IK, carry the body, so the IK
    is left with what two feet disagree on (a near-straight leg turns a centimetre into
    degrees: to shorten by 1 cm a knee bent 7° must bend to 19°)."""
    from .contacts import _runs

    T = root.shape[0]
    total, count = np.zeros(T), np.zeros(T)
    htotal = np.zeros((T, 3))
    for side in "lr":
        for q, role in enumerate(foot_pts[side]):
            mask = planted[side] == q
            if not mask.any():
                continue
            X = _point_positions(wr, wp, trig.points[role]) + root
            nat = X @ up
            hq = P[:, roles_s[role]] @ up - floor_s - rh_s[role]
            E = rh_t[role] + ratio * np.maximum(hq, 0.0)
            total[mask] += (E - nat)[mask]
            count[mask] += 1
            S = ratio * P[:, roles_s[role]]
            D = X - nat[:, None] * up - (S - (S @ up)[:, None] * up)  # drift beyond the capture's
            for a0, b0 in _runs(mask):
                htotal[a0:b0] += D[a0:b0].mean(axis=0) - D[a0:b0]
    return _fill_smooth(total, count, dt), _fill_smooth(htotal, count, dt)


def _fill_smooth(total, count, dt) -> np.ndarray:
    """``total / count`` where ``count > 0``, interpolated elsewhere, moving-averaged over
    0.1 s (``(T,)`` or ``(T, 3)``)."""
    T = count.shape[0]
    have = count > 0
    if not have.any():
        return np.zeros_like(total)
    t = np.arange(T)
    mean = total[have] / (count[have] if total.ndim == 1 else count[have, None])
    cols = [mean] if total.ndim == 1 else list(mean.T)
    n = max(1, int(round(0.1 / dt)))
    out = []
    for col in cols:
        off = np.interp(t, t[have], col)
        if n > 1 and T > n:
            off = np.convolve(np.pad(off, (n // 2, n - 1 - n // 2), mode="edge"),
                              np.ones(n) / n, "valid")
        out.append(off)
    return out[0] if total.ndim == 1 else np.stack(out, axis=1)


def _configuration(skeleton, rotations) -> np.ndarray:
    idx = [i for i, k in enumerate(skeleton.kinds) if k in ("hinge", "prismatic")]
    out = np.zeros((rotations.shape[0], len(idx)))
    for k, i in enumerate(idx):
        if skeleton.kinds[i] != "hinge":
            continue
        m = quat_multiply(quat_conjugate(skeleton.rest_rotations[i]), rotations[:, i])
        a = 2.0 * np.arctan2(m[:, 1:] @ skeleton.axes[i, 0], m[:, 0])
        out[:, k] = (a + np.pi) % (2 * np.pi) - np.pi
    return out


def _capture_stature(rest, smap) -> float:
    """Stature (m) of the H-Anim figure whose legs, spine and arms are as long as the capture's
    (clipped to 0.5-2.5 m)."""
    from ..models import humanoid

    model = humanoid(1.75, loa=2)
    from .mapping import hanim_map

    hm = hanim_map(model)
    mp = model.rest_points()
    r = smap.roles
    pairs = [("pelvis", "neck_base")] + [(f"{s}_{a}", f"{s}_{b}") for s in "lr" for a, b in
                                         (("hip", "knee"), ("knee", "ankle"),
                                          ("shoulder", "elbow"), ("elbow", "wrist"))]
    cap = sum(np.linalg.norm(rest[r[a]] - rest[r[b]]) for a, b in pairs if a in r and b in r)
    mod = sum(np.linalg.norm(mp[hm.roles[a]] - mp[hm.roles[b]]) for a, b in pairs
              if a in r and b in r)
    return float(np.clip(1.75 * cap / mod, 0.5, 2.5))


def _leg_length(rest, roles) -> float:
    out = []
    for s in "lr":
        out.append(np.linalg.norm(rest[roles[f"{s}_hip"]] - rest[roles[f"{s}_knee"]])
                   + np.linalg.norm(rest[roles[f"{s}_knee"]] - rest[roles[f"{s}_ankle"]]))
    return float(np.mean(out))


def _leg_length_points(tp) -> float:
    return float(np.mean([np.linalg.norm(tp[f"{s}_hip"] - tp[f"{s}_knee"])
                          + np.linalg.norm(tp[f"{s}_knee"] - tp[f"{s}_ankle"]) for s in "lr"]))


def _axial_correspondence(trig, wr0, wp0, smap, rest_s):
    """The target's axial points (pelvis to head top, one per place) and, for each, where on
    the capture's spine and neck it sits: ``(i, w)``, the polyline segment and weight at the
    same fraction of arc length between shared anchors (pelvis, neck base, head, head top),
    or ``None``; with ``at(c, points)`` evaluating such a place."""
    roles_s = smap.roles
    src_ax = list(smap.axial)
    src_role_at = {r: src_ax.index(i) for r, i in roles_s.items()
                   if r in ("pelvis", "neck_base", "head", "head_top") and i in src_ax}
    tgt_pts = []
    for p in trig.axial_points:  # of two points in one place keep the deeper: no segment
        pos = _point_positions(wr0, wp0, p)
        if tgt_pts and np.linalg.norm(pos - _point_positions(wr0, wp0, tgt_pts[-1])) < 1e-6:
            tgt_pts[-1] = p
        else:
            tgt_pts.append(p)
    tgt_role_at = {}
    for r in ("pelvis", "neck_base", "head", "head_top"):
        if r in trig.points:
            pos = _point_positions(wr0, wp0, trig.points[r])
            for k, p in enumerate(tgt_pts):
                if np.linalg.norm(_point_positions(wr0, wp0, p) - pos) < 1e-6:
                    tgt_role_at.setdefault(r, k)
    anchors = sorted((tgt_role_at[r], src_role_at[r]) for r in tgt_role_at if r in src_role_at)
    s_pts = rest_s[src_ax]
    s_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(s_pts, axis=0), axis=1))])
    t_pos = np.array([_point_positions(wr0, wp0, p) for p in tgt_pts])
    t_cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(t_pos, axis=0), axis=1))])
    # the capture point of every target axial point: (i, w) on the capture polyline
    corr = [None] * len(tgt_pts)
    for (ta, sa), (tb, sb) in zip(anchors, anchors[1:], strict=False):
        for k in range(ta, tb + 1):
            frac = (t_cum[k] - t_cum[ta]) / max(t_cum[tb] - t_cum[ta], 1e-12)
            s = s_cum[sa] + frac * (s_cum[sb] - s_cum[sa])
            i = int(np.clip(np.searchsorted(s_cum, s, side="right") - 1, sa, max(sb - 1, sa)))
            seg = s_cum[i + 1] - s_cum[i] if i + 1 < len(s_cum) else 0.0
            w = 0.0 if seg <= 1e-12 else float(np.clip((s - s_cum[i]) / seg, 0.0, 1.0))
            corr[k] = (i, w)

    def at(c, pts):
        i, w = c
        j = min(i + 1, len(src_ax) - 1)
        return (1 - w) * pts[..., src_ax[i], :] + w * pts[..., src_ax[j], :]

    return tgt_pts, corr, at, src_ax


def _axial_segments(trig, wr0, wp0, smap, rest_s, P, src_driver) -> list:
    """Segments between consecutive target axial points, each aimed along the capture's spine
    and neck at the corresponding places (``_axial_correspondence``)."""
    tgt_pts, corr, at, src_ax = _axial_correspondence(trig, wr0, wp0, smap, rest_s)
    segs = []
    last_twist = src_driver(src_ax[1]) if len(src_ax) > 1 else 0
    for k in range(len(tgt_pts) - 1):
        ca, cb = corr[k], corr[k + 1]
        if ca is not None and cb is not None:
            i_mid = ca[0] if cb[0] == ca[0] else max(ca[0], min(cb[0], len(src_ax) - 2))
            twist = src_driver(src_ax[min(i_mid + 1, len(src_ax) - 1)])
            d = at(cb, P) - at(ca, P)
            d0 = at(cb, rest_s) - at(ca, rest_s)
            last_twist = twist
            segs.append(_Segment(tgt_pts[k], tgt_pts[k + 1], d, d0, twist, f"axial{k}"))
        else:  # beyond the capture's axis: turn with the last axial joint of the capture
            segs.append(_Segment(tgt_pts[k], tgt_pts[k + 1], None, None, last_twist,
                                 f"axial{k}"))
    return segs


def _chains(skeleton, driven: dict, frozen: set) -> dict:
    """The ``Chain`` of every driven body: joints up to the next driven body, moving those
    whose driven descendants all lie below it."""
    parents = skeleton.parents
    J = len(parents)
    anc = []
    for j in range(J):
        a, k = set(), j
        while k >= 0:
            a.add(k)
            k = int(parents[k])
        anc.append(a)
    below = {j: [B for B in driven if j in anc[B]] for j in range(J)}
    out = {}
    for B in driven:
        path = [B]
        x = int(parents[B])
        while x >= 0 and x not in driven:
            path.insert(0, x)
            x = int(parents[x])
        moving = []
        for y in path:
            kind = skeleton.kinds[y]
            if kind in ("fixed", "prismatic") or (kind == "free" and y != B) or y in frozen:
                continue
            if y == B or all(B2 in driven and (B2 == B or B in anc[B2]) for B2 in below[y]):
                moving.append(y)
        out[B] = Chain(x, B, path, moving, np.array([0.0, 1.0, 0.0]))
    return out


def _rest_between(skeleton, chain) -> np.ndarray:
    """Rest rotation ``(4,)`` of a chain's body ``B`` in the frame of its body ``A``."""
    q = _ID
    for x in chain.path:
        q = quat_multiply(q, skeleton.rest_rotations[x])
    return q


def _plane_twist(skeleton, chains, driven, wanted, limits=False) -> None:
    """Turn each upper limb segment about its own axis so that the hinge of the joint below it
    (a knee, an elbow) lies across the plane of the captured limb: then the hinge alone can
    point the lower segment exactly.

    Where the segment after the lower one cannot turn about the lower one's axis either (the
    H-Anim foot on its universal ankle, which only pitches and rolls), that segment's direction
    depends on the same turn: the turn then minimises both segments' errors together (a rig
    whose knee bends a few degrees sideways, as PyBVH test2's right knee, would otherwise swing
    the foot 70° sideways). As the limb straightens the plane vanishes and the next segment (or,
    without one, the capture's own twist) decides.
    """
    by_role = {s.role: B for B, s in driven.items()}
    for side in "lr":
        for upper, lower, after in (("knee", "ankle", "toe"), ("elbow", "wrist", "hand_tip")):
            Bu, Bl = by_role.get(f"{side}_{upper}"), by_role.get(f"{side}_{lower}")
            if Bu is None or Bl is None:
                continue
            ch = chains[Bl]
            if len(ch.moving) != 1 or skeleton.kinds[ch.moving[0]] != "hinge" or ch.A != Bu:
                continue
            j = ch.moving[0]
            # the hinge axis in Bu's frame
            q = _ID
            for x in ch.path:
                q = quat_multiply(q, skeleton.rest_rotations[x])
                if x == j:
                    break
            k_local = quat_apply(q, skeleton.axes[j, 0])
            su, sl = driven[Bu].src, driven[Bl].src
            if su is None or sl is None:
                continue
            tu = _unit(su)
            terms = [(_unit(sl), quat_apply(_rest_between(skeleton, ch), ch.direction), 0.0)]
            Bf = by_role.get(f"{side}_{after}")
            if Bf is not None and driven[Bf].src is not None and chains[Bf].A == Bl and sum(
                    int(skeleton.n_axes[x]) for x in chains[Bf].moving) < 3:
                q_f = quat_multiply(_rest_between(skeleton, ch), _rest_between(skeleton,
                                                                               chains[Bf]))
                terms.append((_unit(driven[Bf].src), quat_apply(q_f, chains[Bf].direction),
                              _roll_slack(skeleton, chains[Bf], k_local, q_f)))
            k_w = quat_apply(wanted[Bu], k_local)
            if limits:  # held joints cannot take a large turn: the hinge plane only,
                terms = terms[:1]  # blended out as the limb straightens
            phi = _best_turn(k_w, tu, [(t, float(np.dot(k_local, _unit(u))), slack)
                                       for t, u, slack in terms])
            if limits:
                bend = np.arccos(np.clip(np.sum(tu * terms[0][0], -1), -1.0, 1.0))
                phi = phi * np.clip((bend - math.radians(3.0)) / math.radians(5.0), 0.0, 1.0)
            half = 0.5 * phi
            rot = np.concatenate([np.cos(half)[:, None], np.sin(half)[:, None] * tu], axis=-1)
            wanted[Bu] = quat_multiply(rot, wanted[Bu])
            if limits:
                continue
            # what the hinge still cannot reach (a knee bent sideways): the whole limb turns by
            # half of it, so that the upper and lower segments share the error
            k_new = quat_apply(rot, k_w)
            tl, cos_b = terms[0][0], float(np.dot(k_local, _unit(terms[0][1])))
            across = _unit(tl - np.sum(tl * k_new, -1, keepdims=True) * k_new)
            reach = cos_b * k_new + math.sqrt(max(0.0, 1.0 - cos_b * cos_b)) * across
            share = quat_between(reach, tl)
            angle = 2.0 * np.arctan2(np.linalg.norm(share[:, 1:], axis=-1), share[:, 0])
            axis = _unit(share[:, 1:])
            wanted[Bu] = quat_multiply(quat_exp_axis_rows(axis, 0.5 * angle), wanted[Bu])


def quat_exp_axis_rows(axis, angle) -> np.ndarray:
    """Rotations ``(T, 4)`` by ``angle (T,)`` about unit ``axis (T, 3)``."""
    half = 0.5 * angle[:, None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _roll_slack(skeleton, chain, k_local, q) -> float:
    """How far (radians) the chain's joint can tilt its segment out of the plane across the
    hinge ``k_local`` (Bu's frame; ``q`` B's rest rotation in it): a universal ankle rolling
    about an axis that is not the foot's own direction sweeps the foot sideways by up to the
    angle between them."""
    best = 0.0
    u = _unit(quat_apply(q, chain.direction))
    for x in chain.moving:
        for a in skeleton.axes[x, :int(skeleton.n_axes[x])]:
            a_w = _unit(quat_apply(q, a))  # rest rotations of H-Anim joints: near identity
            if abs(float(np.dot(a_w, k_local))) < 0.5:
                best = max(best, math.acos(min(1.0, abs(float(np.dot(a_w, u))))))
    return best


def _best_turn(k_w, axis, terms) -> np.ndarray:
    """Angles ``(T,)`` about ``axis (T, 3)`` turning the hinge axis ``k_w (T, 3)`` so that every
    segment ``(direction (T, 3), cos of its angle to the hinge, slack)`` of ``terms`` lies on
    the cone the hinge lets it sweep, to within its slack (radians), in the least-squares sense
    (the smallest turn among equals): a grid of 2° refined to 0.05°."""
    k_par = np.sum(k_w * axis, -1, keepdims=True) * axis
    k_perp = k_w - k_par
    k_cross = np.cross(axis, k_perp)

    def cost(phi):  # phi (T, m)
        c, s = np.cos(phi)[..., None], np.sin(phi)[..., None]
        k = k_par[:, None] + c * k_perp[:, None] + s * k_cross[:, None]
        e = np.zeros(phi.shape)
        for t, cos0, slack in terms:
            a = np.arccos(np.clip(np.sum(k * t[:, None], -1), -1.0, 1.0))
            e += np.maximum(np.abs(a - math.acos(min(max(cos0, -1.0), 1.0))) - slack, 0.0) ** 2
        return e + 1e-6 * phi ** 2

    T = k_w.shape[0]
    rows = np.arange(T)
    grid = np.radians(np.arange(-180.0, 180.0, 2.0))
    c = cost(np.broadcast_to(grid, (T, grid.size)))
    local = (c <= np.roll(c, 1, axis=1)) & (c <= np.roll(c, -1, axis=1))
    order = np.argsort(np.where(local, c, np.inf), axis=1)[:, :2]  # the two best minima
    fine = np.radians(np.arange(-2.0, 2.0001, 0.05))
    best = []
    for m in range(2):
        cand = grid[order[:, m]][:, None] + fine[None, :]
        cc = cost(cand)
        k = np.argmin(cc, axis=1)
        best.append((cand[rows, k], cc[rows, k]))
    (p1, c1), (p2, c2) = best
    p1 = (p1 + np.pi) % (2 * np.pi) - np.pi
    p2 = (p2 + np.pi) % (2 * np.pi) - np.pi
    # equal minima (the two exact solutions of a reachable limb): the smaller turn
    tie = np.abs(c1 - c2) < 1e-5
    return np.where(tie, np.where(np.abs(p1) <= np.abs(p2), p1, p2),
                    np.where(c1 <= c2, p1, p2))


class _Solver:
    """Solves the chains top-down into the local rotations ``L (T, J, 4)``."""

    def __init__(self, skeleton, chains, L, limits):
        self.sk, self.chains, self.L, self.limits = skeleton, chains, L, limits

    def world(self, j, frames=None):
        """World rotation ``(n, 4)`` of joint ``j`` from the current local rotations."""
        sl = slice(None) if frames is None else frames
        path = []
        k = j
        while k >= 0:
            path.append(k)
            k = int(self.sk.parents[k])
        W = self.L[sl, path[-1]]
        for k in reversed(path[:-1]):
            W = quat_multiply(W, self.L[sl, k])
        return W

    def solve(self, B, W_star, frames=None):
        ch = self.chains[B]
        sl = slice(None) if frames is None else frames
        n = W_star.shape[0]
        if self.sk.kinds[B] == "free" and ch.A < 0:
            self.L[sl, B] = W_star
            return W_star
        W_A = self.world(ch.A, frames) if ch.A >= 0 else np.tile(_ID, (n, 1))
        theta, W_B = solve_chain(self.sk, ch, W_A, W_star, limits=self.limits)
        for j, q in local_rotations(self.sk, ch, theta).items():
            self.L[sl, j] = q
        return W_B


def _personalised(trig, smap, rest_s):
    """The target H-Anim figure with the capture's segment lengths and branch offsets."""
    from ..kinematics import forward_kinematics
    from ..skeleton import Skeleton

    tsk = trig.skeleton
    wr0, wp0 = forward_kinematics(tsk, tsk.rest_rotations, tsk.offsets[0])
    roles_s = smap.roles
    J = len(tsk.names)
    # rest alignment as in retarget(): target frame onto capture frame
    tp = {r: _point_positions(wr0, wp0, p) for r, p in trig.points.items()}
    F_s = _frame(rest_s[roles_s["neck_base"]] - rest_s[roles_s["pelvis"]],
                 rest_s[roles_s["l_hip"]] - rest_s[roles_s["r_hip"]])
    F_t = _frame(tp["neck_base"] - tp["pelvis"], tp["l_hip"] - tp["r_hip"])
    R_inv = F_t @ F_s.T  # capture rest frame → target rest frame
    # mapped target joints (by role, points without offsets) and their capture rest positions
    tgt_ax, corr, at, _ = _axial_correspondence(trig, wr0, wp0, smap, rest_s)
    axial_rest = {}  # joint -> where the capture has it at rest (its own frame)
    for (j, off), c in zip(tgt_ax, corr, strict=True):
        if c is not None and not np.any(off):
            axial_rest[j] = at(c, rest_s)
    ax_s = list(smap.axial)
    pelvis_j = trig.points["pelvis"][0]
    if len(tgt_ax) > 1 and len(ax_s) > 1 and tgt_ax[0][0] == pelvis_j and np.linalg.norm(
            rest_s[ax_s[1]] - rest_s[ax_s[0]]) < 1e-6:
        # the capture's spine starts on its pelvis joint (CMU LowerBack): so does the figure's,
        # and the pelvis is free to turn with the capture's hips
        axial_rest[tgt_ax[1][0]] = rest_s[ax_s[0]]
    mapped = {j: p for j, p in axial_rest.items() if j != trig.points["pelvis"][0]}
    for r, (j, off) in trig.points.items():
        if r in roles_s and not np.any(off) and r != "chest":
            mapped[j] = rest_s[roles_s[r]]
    new_pos = wp0.copy()
    parents = tsk.parents
    for j in range(J):
        p = int(parents[j])
        if p < 0:
            continue
        if j in mapped:
            a = p
            while a >= 0 and a not in mapped:
                a = int(parents[a])
            if a >= 0:
                v_s = mapped[j] - mapped[a]
                v_t = wp0[j] - wp0[a]
                # limb segments keep the target's direction; branches take the capture's
                v_new = R_inv @ v_s
                if _is_limb(trig, j):
                    v_new = v_t / max(np.linalg.norm(v_t), 1e-12) * np.linalg.norm(v_s)
                # joints between a and j move in proportion
                k = j
                chain = []
                while int(parents[k]) != a:
                    k = int(parents[k])
                    chain.append(k)
                f = np.linalg.norm(v_new) / max(np.linalg.norm(v_t), 1e-12)
                for k in chain:
                    new_pos[k] = new_pos[a] + f * (wp0[k] - wp0[a])
                new_pos[j] = new_pos[a] + v_new
                continue
        if not any(is_ancestor(parents, j, m) for m in mapped):  # not between mapped joints
            new_pos[j] = new_pos[p] + (wp0[j] - wp0[p])
    joints = []
    for j, jt in enumerate(tsk.joints):
        p = int(parents[j])
        off = new_pos[j] if p < 0 else quat_apply(quat_conjugate(wr0[p]), new_pos[j] - new_pos[p])
        joints.append(replace(jt, offset=tuple(float(x) for x in off)))
    sites = []
    moved = {}  # (joint, old site offset) -> (joint, new offset)
    by_name = {v: r for r, v in trig.names.items()}
    parent_role = {"head_top": "head", "l_toe_tip": "l_toe", "r_toe_tip": "r_toe",
                   "l_hand_tip": "l_wrist", "r_hand_tip": "r_wrist"}
    for k, site in enumerate(tsk.end_sites):
        j = int(tsk.end_site_parents[k])
        off = np.asarray(site.offset, float)
        role = by_name.get(site.name)
        pr = parent_role.get(role)
        base = None  # (target joint, where the capture has it at rest)
        if role in roles_s and pr in roles_s and pr in trig.points:
            base = trig.points[pr][0], rest_s[roles_s[pr]]
        elif role in roles_s and j in axial_rest:  # no head joint (PyMO): the skull's place
            base = j, axial_rest[j]
        if base is not None:
            pj = base[0]
            v_s = rest_s[roles_s[role]] - base[1]
            v_t = wp0[j] + quat_apply(wr0[j], off) - wp0[pj]
            if np.linalg.norm(v_t) > 1e-9 and np.linalg.norm(v_s) > 1e-9:
                # the capture's own direction too: the toe hinge (one axis) and the frozen
                # joints before a tip cannot turn the figure's rest direction onto it
                pos = new_pos[pj] + R_inv @ v_s
                off = quat_apply(quat_conjugate(wr0[j]), pos - new_pos[j])
        sites.append(replace(site, offset=tuple(float(x) for x in off)))
        moved[(j, tuple(np.asarray(site.offset, float)))] = (j, off)
    new = Skeleton(tuple(joints), tuple(sites), tsk.name + "-capture",
                   {**tsk.metadata, "proportions": "capture"})

    def point(p):  # a role point on a moved end site moves with it
        return moved.get((p[0], tuple(np.asarray(p[1], float))), p)

    return replace(trig, skeleton=new, points={r: point(p) for r, p in trig.points.items()},
                   axial_points=tuple(point(p) for p in trig.axial_points))


def _is_limb(trig, j) -> bool:
    for r, (jj, off) in trig.points.items():
        if jj == j and not np.any(off):
            base = r[2:] if r[:2] in ("l_", "r_") else r
            return base in ("elbow", "wrist", "hand_tip", "knee", "ankle", "toe", "toe_tip",
                            "shoulder")
    return False
