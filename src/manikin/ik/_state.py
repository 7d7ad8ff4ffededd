# ruff: noqa: NPY002  (numba compiles only the legacy np.random API, seeded per call)
"""The packed IK problem with named fields, and the joint-state operations every solver shares.

The problem crosses the Python/numba boundary as a few flat buffers (one argument each):
``pack_static`` writes the chain's (``sf`` floats, ``si`` ints, once per chain),
``target_layout`` the targets' rows (``ti``, once per target signature) and ``target_values``
their values (``tf``, per call); ``pack_problem`` joins what stays fixed between calls into
``pi``/``pf``, and ``output_size`` sizes the per-call buffer (``Output``: the target values,
then the results). Inside the kernels ``unpack_static`` and ``unpack_targets``
give them back as the named tuples ``Static`` and ``Targets`` of views (no copy).

The state is ``Q (J, 4)`` local rotations, ``A (J, 3)`` Euler coordinates of mode-1 joints
(``Q[j] = rest[j] * R(axes[j,0], A[j,0]) * ...``), ``root (3,)`` and the offsets ``off (J, 3)``.
Task rows are scaled: positions by ``weight / scale``, orientations (radians) by ``weight``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from .._kernels.limits import (
    clamp_angle,
    clamp_euler,
    euler_from_motion,
    motion_from_euler,
    project_euler_motion,
    project_swing_twist,
)
from .._kernels.quat import q_axis, q_exp, q_mul, q_rotate, wrap_angle

_AT = 1e-9  # an Euler angle this close to a finite bound sits on it


class Static(NamedTuple):
    """The chain, fixed for every solve of one (skeleton, effectors, options).

    ``modes``: 0 not moved, 1 Euler angles, 2 ball quaternion. ``dof_type``: 0 Euler angle
    ``dof_k`` of ``dof_joint``, 1 ball rotation about world axis ``dof_k``, 2 root translation
    along world axis ``dof_k`` in units of ``scale``. ``anc[j, i]``: moving joint ``j`` moves
    joint ``i``. ``order``: the moved joints from the tips to the base.
    """

    parents: np.ndarray  # (J,) int
    rest: np.ndarray  # (J, 4)
    modes: np.ndarray  # (J,) int
    has_box: np.ndarray  # (J,) int
    axes: np.ndarray  # (J, 3, 3)
    n_axes: np.ndarray  # (J,) int
    lower: np.ndarray  # (J, 3) radians
    upper: np.ndarray  # (J, 3) radians
    swing: np.ndarray  # (J,) cone half-angle
    twist_lower: np.ndarray  # (J,)
    twist_upper: np.ndarray  # (J,)
    twist_axes: np.ndarray  # (J, 3)
    dof_joint: np.ndarray  # (n,) int
    dof_type: np.ndarray  # (n,) int
    dof_k: np.ndarray  # (n,) int
    anc: np.ndarray  # (J, J) int
    eff_joint: np.ndarray  # (E,) int
    eff_offset: np.ndarray  # (E, 3)
    order: np.ndarray  # (K,) int
    scale: np.ndarray  # (1,) the chain's length


class Targets(NamedTuple):
    """The targets of one solve: values (``tf``) and the rows of their tasks (``ti``).

    ``row_*``: first row of each task in the error vector (-1: none); ``pole_joint``/
    ``pole_base``: -1 without a pole.
    """

    tpos: np.ndarray  # (E, 3)
    tori: np.ndarray  # (E, 4) wxyz
    has_pos: np.ndarray  # (E,) int
    has_ori: np.ndarray  # (E,) int
    wpos: np.ndarray  # (E,) position weights
    wori: np.ndarray  # (E,) orientation weights (times the position weight)
    row_pos: np.ndarray  # (E,) int
    row_ori: np.ndarray  # (E,) int
    pole_joint: np.ndarray  # (E,) int
    pole_base: np.ndarray  # (E,) int
    pole_pos: np.ndarray  # (E, 3)
    row_pole: np.ndarray  # (E,) int
    pole_w: np.ndarray  # (E,)
    n_rows: np.ndarray  # (1,) int: rows of the error vector


# ---- packing ---------------------------------------------------------------------------------

def pack_static(skeleton, modes, has_box, dof_joint, dof_type, dof_k, anc, eff_joint,
                eff_offset, order, scale) -> tuple[np.ndarray, np.ndarray]:
    """``(sf, si)``: the chain's arrays in the two buffers ``unpack_static`` reads."""
    sk = skeleton
    J, E = len(sk.names), len(eff_joint)
    si = np.concatenate([
        np.array([J, E, len(dof_joint), len(order)], np.int64), sk.parents.astype(np.int64),
        modes, has_box.astype(np.int64), sk.n_axes.astype(np.int64), dof_joint, dof_type,
        dof_k, anc.astype(np.int64).reshape(-1), eff_joint, order]).astype(np.int64)
    sf = np.concatenate([
        sk.rest_rotations.reshape(-1), sk.axes.reshape(-1), sk.lower.reshape(-1),
        sk.upper.reshape(-1), sk.swing, sk.twist_lower, sk.twist_upper,
        sk.twist_axes.reshape(-1), eff_offset.reshape(-1), [scale]]).astype(np.float64)
    return sf, si


def target_layout(chain, sig) -> np.ndarray:
    """``ti``: the task rows of targets with signature ``sig`` (per effector: has a position,
    has an orientation, has a pole, pole joint name), cached on the chain."""
    ti = chain._layouts.get(sig)
    if ti is not None:
        return ti
    E = len(sig)
    has_pos = np.array([s[0] for s in sig], np.bool_)
    has_ori = np.array([s[1] for s in sig], np.bool_)
    row_pos = np.full(E, -1, np.int64)
    row_ori = np.full(E, -1, np.int64)
    row_pole = np.full(E, -1, np.int64)
    pole_joint = np.full(E, -1, np.int64)
    pole_base = np.full(E, -1, np.int64)
    r = 0
    for e, s in enumerate(sig):
        if s[0]:
            row_pos[e] = r
            r += 3
        if s[1]:
            row_ori[e] = r
            r += 3
    for e, s in enumerate(sig):
        if s[2]:
            pole_joint[e], pole_base[e] = chain.pole_joints(e, s[3])
            row_pole[e] = r
            r += 3
    ti = np.concatenate([has_pos, has_ori, row_pos, row_ori, pole_joint, pole_base,
                         row_pole, [r]]).astype(np.int64)
    chain._layouts[sig] = ti
    return ti


def signature(t) -> tuple:
    """What of a ``Target`` decides its task rows (``target_layout``)."""
    return (t.position is not None, t.orientation is not None, t.pole is not None, t.pole_joint)


def target_values(targets, E: int, tf: np.ndarray | None = None) -> np.ndarray:
    """``tf``: the values of ``E`` targets (an iterable of ``Target``) for ``unpack_targets``,
    written into the first ``13 E`` floats of ``tf`` (zeros) when given."""
    if tf is None:
        tf = np.zeros(13 * E)
    for e, t in enumerate(targets):
        if t.position is not None:
            tf[3 * e:3 * e + 3] = t.position
        if t.orientation is not None:
            tf[3 * E + 4 * e:3 * E + 4 * e + 4] = t.orientation
        w = t.weight
        tf[7 * E + e] = w
        tf[8 * E + e] = t.orientation_weight * w
        if t.pole is not None:
            tf[9 * E + 3 * e:9 * E + 3 * e + 3] = t.pole
            tf[12 * E + e] = 0.1 * w
    return tf


def pack_problem(chain, ti, fi, code: int, off, fparams, iparams) -> tuple[np.ndarray, np.ndarray]:
    """``(pi, pf)``: everything of one solve but the pose and the target values, for
    ``_attempts.solve_packed``. ``ti``: ``target_layout``; ``fi``: the FABRIK tree (or
    ``fabrik.NO_TREE``); ``off (J, 3)``: the offsets; ``fparams``: tolerance, orientation
    tolerance, step, sensitivity, limit margin; ``iparams``: max iterations, nudges, restarts,
    seed."""
    si, sf = chain.static_i, chain.static_f
    pi = np.concatenate([np.array([code, len(si), len(ti), len(fi), len(sf)], np.int64),
                         np.asarray(iparams, np.int64), si, ti, fi])
    pf = np.concatenate([np.asarray(fparams, np.float64), sf, np.asarray(off).reshape(-1)])
    return pi, pf


def output_size(J: int, E: int) -> int:
    """Floats of a solve's buffer (``unpack_output``)."""
    return 13 * E + 4 * J + 3 + 5 * E + J


class Output(NamedTuple):
    """The per-call buffer of a solve, as views: the target values in, the results out."""

    tf: np.ndarray  # (13 E,) target values (``target_values``)
    rotations: np.ndarray  # (J, 4) the solved local rotations
    root_position: np.ndarray  # (3,)
    position_errors: np.ndarray  # (E,)
    orientation_errors: np.ndarray  # (E,)
    positions: np.ndarray  # (E, 3) effector positions
    at_limit: np.ndarray  # (J,) 1.0 where a moved joint sits on a limit


# The kernels that return arrays (views) say ``_nrt=True``: numba compiles a kernel that does not
# say it with the flag of its first caller, and one first compiled for a ``_nrt=False`` caller
# (``_attempts.solve_packed``) would return its views without a reference for NRT callers.
@nb.njit(cache=True, _nrt=True)
def unpack_problem(pi, pf):  # pragma: no cover - compiled
    """``(code, S, ti, F-buffer, off, fparams, iparams)`` from ``pack_problem``'s buffers."""
    code, n_si, n_ti, n_fi, n_sf = pi[0], pi[1], pi[2], pi[3], pi[4]
    iparams = pi[5:9]
    o = 9
    si = pi[o:o + n_si]
    o += n_si
    ti = pi[o:o + n_ti]
    o += n_ti
    fi = pi[o:o + n_fi]
    J = si[0]
    fparams = pf[0:5]
    sf = pf[5:5 + n_sf]
    off = pf[5 + n_sf:5 + n_sf + 3 * J].reshape((J, 3))
    return code, unpack_static(sf, si), ti, fi, off, fparams, iparams


@nb.njit(cache=True, _nrt=True)
def unpack_output(out, J, E):  # pragma: no cover - compiled
    """``Output`` views of a buffer of ``output_size(J, E)`` floats."""
    o = 13 * E
    Q = out[o:o + 4 * J].reshape((J, 4))
    o += 4 * J
    root = out[o:o + 3]
    o += 3
    pos_err = out[o:o + E]
    o += E
    ori_err = out[o:o + E]
    o += E
    positions = out[o:o + 3 * E].reshape((E, 3))
    o += 3 * E
    return Output(out[0:13 * E], Q, root, pos_err, ori_err, positions, out[o:o + J])


@nb.njit(cache=True, _nrt=True)
def unpack_static(sf, si):  # pragma: no cover - compiled
    """``Static`` as views of the buffers ``pack_static`` wrote."""
    J, E, n, K = si[0], si[1], si[2], si[3]
    o = 4
    parents = si[o:o + J]
    o += J
    modes = si[o:o + J]
    o += J
    has_box = si[o:o + J]
    o += J
    n_axes = si[o:o + J]
    o += J
    dof_joint = si[o:o + n]
    o += n
    dof_type = si[o:o + n]
    o += n
    dof_k = si[o:o + n]
    o += n
    anc = si[o:o + J * J].reshape((J, J))
    o += J * J
    eff_joint = si[o:o + E]
    o += E
    order = si[o:o + K]
    f = 0
    rest = sf[f:f + 4 * J].reshape((J, 4))
    f += 4 * J
    axes = sf[f:f + 9 * J].reshape((J, 3, 3))
    f += 9 * J
    lower = sf[f:f + 3 * J].reshape((J, 3))
    f += 3 * J
    upper = sf[f:f + 3 * J].reshape((J, 3))
    f += 3 * J
    swing = sf[f:f + J]
    f += J
    twist_lower = sf[f:f + J]
    f += J
    twist_upper = sf[f:f + J]
    f += J
    twist_axes = sf[f:f + 3 * J].reshape((J, 3))
    f += 3 * J
    eff_offset = sf[f:f + 3 * E].reshape((E, 3))
    f += 3 * E
    scale = sf[f:f + 1]
    return Static(parents, rest, modes, has_box, axes, n_axes, lower, upper, swing,
                  twist_lower, twist_upper, twist_axes, dof_joint, dof_type, dof_k, anc,
                  eff_joint, eff_offset, order, scale)


@nb.njit(cache=True, _nrt=True)
def unpack_targets(tf, ti):  # pragma: no cover - compiled
    """``Targets`` as views of ``tf`` (``target_values``) and ``ti`` (``target_layout``)."""
    E = (ti.shape[0] - 1) // 7
    tpos = tf[0:3 * E].reshape((E, 3))
    tori = tf[3 * E:7 * E].reshape((E, 4))
    wpos = tf[7 * E:8 * E]
    wori = tf[8 * E:9 * E]
    pole_pos = tf[9 * E:12 * E].reshape((E, 3))
    pole_w = tf[12 * E:13 * E]
    return Targets(tpos, tori, ti[0:E], ti[E:2 * E], wpos, wori, ti[2 * E:3 * E],
                   ti[3 * E:4 * E], ti[4 * E:5 * E], ti[5 * E:6 * E], pole_pos,
                   ti[6 * E:7 * E], pole_w, ti[7 * E:7 * E + 1])


# ---- joint state ---------------------------------------------------------------------------

@nb.njit(cache=True, inline="always")
def set_from_coords(j, S, Q, A):  # pragma: no cover - compiled
    rest = S.rest
    m = motion_from_euler(A[j], S.axes[j], S.n_axes[j])
    r = q_mul(rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3], m[0], m[1], m[2], m[3])
    Q[j, 0] = r[0]
    Q[j, 1] = r[1]
    Q[j, 2] = r[2]
    Q[j, 3] = r[3]


@nb.njit(cache=True, inline="always")
def clamp_coords(j, S, Q, A):  # pragma: no cover - compiled
    """Clamp the Euler angles ``A[j]`` of mode-1 joint ``j`` into its limits (on the circle)
    and set ``Q[j]`` from them; True if one sits on a bound."""
    hit = clamp_euler(A[j], S.lower[j], S.upper[j], S.n_axes[j])
    set_from_coords(j, S, Q, A)
    return hit


@nb.njit(cache=True, _nrt=False)
def project_joint(j, S, Q, A, work):  # pragma: no cover - compiled
    """Bring joint ``j`` of the state inside its limits; returns True if it sits on one."""
    rest, modes, has_box = S.rest, S.modes, S.has_box
    axes, n_axes, lower, upper = S.axes, S.n_axes, S.lower, S.upper
    mode = modes[j]
    if mode == 1:
        return clamp_coords(j, S, Q, A)
    if mode == 2:
        rw, rx, ry, rz = rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3]
        q = Q[j]
        nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        m = q_mul(rw, -rx, -ry, -rz, q[0] / nq, q[1] / nq, q[2] / nq, q[3] / nq)
        hit = False
        if has_box[j]:
            m, hit = project_euler_motion(m[0], m[1], m[2], m[3], axes[j], n_axes[j], lower[j],
                                          upper[j], work)
        ta = S.twist_axes
        m, hit2 = project_swing_twist(m[0], m[1], m[2], m[3], ta[j, 0], ta[j, 1], ta[j, 2],
                                      S.swing[j], S.twist_lower[j], S.twist_upper[j])
        r = q_mul(rw, rx, ry, rz, m[0], m[1], m[2], m[3])
        Q[j, 0] = r[0]
        Q[j, 1] = r[1]
        Q[j, 2] = r[2]
        Q[j, 3] = r[3]
        return hit or hit2
    return False


@nb.njit(cache=True)
def init_state(S, Q, A, at_limit):  # pragma: no cover - compiled
    """Normalise, read the Euler coordinates of mode-1 joints and project every moved joint."""
    rest, modes, axes, n_axes = S.rest, S.modes, S.axes, S.n_axes
    work = np.empty(6)
    for j in range(Q.shape[0]):
        nq = math.sqrt(Q[j, 0] ** 2 + Q[j, 1] ** 2 + Q[j, 2] ** 2 + Q[j, 3] ** 2)
        for c in range(4):
            Q[j, c] /= nq
        A[j, 0] = 0.0
        A[j, 1] = 0.0
        A[j, 2] = 0.0
        if modes[j] == 1:
            m = q_mul(rest[j, 0], -rest[j, 1], -rest[j, 2], -rest[j, 3],
                     Q[j, 0], Q[j, 1], Q[j, 2], Q[j, 3])
            n = n_axes[j]
            euler_from_motion(m[0], m[1], m[2], m[3], axes[j], n, work)
            if n == 3:
                lo, hi = S.lower[j], S.upper[j]
                d1 = 0.0
                d2 = 0.0
                for k in range(3):
                    d1 += abs(work[k] - clamp_angle(work[k], lo[k], hi[k]))
                    d2 += abs(work[3 + k] - clamp_angle(work[3 + k], lo[k], hi[k]))
                if d2 < d1 - 1e-12:
                    work[0], work[1], work[2] = work[3], work[4], work[5]
            for k in range(n):
                A[j, k] = work[k]
        if modes[j] != 0:
            at_limit[j] = project_joint(j, S, Q, A, work)
        else:
            at_limit[j] = False


@nb.njit(cache=True, _nrt=False)
def limits_hit(S, Q, A, at_limit, margin, work):  # pragma: no cover - compiled
    """Which moved joints are within ``margin`` radians of a limit (``work (12,)`` scratch)."""
    lower, upper, n_axes = S.lower, S.upper, S.n_axes
    for j in range(Q.shape[0]):
        at_limit[j] = False
        if S.modes[j] == 0:
            continue
        if S.modes[j] == 1:
            for k in range(n_axes[j]):
                if hi_lo_near(A[j, k], lower[j, k], upper[j, k], margin):
                    at_limit[j] = True
            continue
        # ball: shrink the limits by the margin; on a limit if that moves the joint
        rest = S.rest
        m = q_mul(rest[j, 0], -rest[j, 1], -rest[j, 2], -rest[j, 3],
                  Q[j, 0], Q[j, 1], Q[j, 2], Q[j, 3])
        lo = work[6:9]
        hi = work[9:12]
        for k in range(3):
            lo[k] = lower[j, k] + margin
            hi[k] = upper[j, k] - margin
        hit = False
        if S.has_box[j]:
            p, _ = project_euler_motion(m[0], m[1], m[2], m[3], S.axes[j], n_axes[j], lo, hi, work)
            hit = abs(p[0] * m[0] + p[1] * m[1] + p[2] * m[2] + p[3] * m[3]) < 1.0 - 1e-14
        ta = S.twist_axes
        p, _ = project_swing_twist(m[0], m[1], m[2], m[3], ta[j, 0], ta[j, 1], ta[j, 2],
                                   S.swing[j] - margin, S.twist_lower[j] + margin,
                                   S.twist_upper[j] - margin)
        if abs(p[0] * m[0] + p[1] * m[1] + p[2] * m[2] + p[3] * m[3]) < 1.0 - 1e-14:
            hit = True
        at_limit[j] = hit


@nb.njit(cache=True, inline="always")
def hi_lo_near(a, lo, hi, margin):  # pragma: no cover - compiled
    if hi - lo >= 2.0 * math.pi:
        return False
    return abs(wrap_angle(a - lo)) <= margin or abs(wrap_angle(a - hi)) <= margin


@nb.njit(cache=True, _nrt=False)
def check_pose(Q, root, off):  # pragma: no cover - compiled
    """0 if the pose is usable; -1 non-finite values; -2 a zero quaternion."""
    for j in range(Q.shape[0]):
        s = 0.0
        for c in range(4):
            v = Q[j, c]
            if not math.isfinite(v):
                return -1
            s += v * v
        if s < 1e-12:
            return -2
        for c in range(3):
            if not math.isfinite(off[j, c]):
                return -1
    for c in range(3):
        if not math.isfinite(root[c]):
            return -1
    return 0


@nb.njit(cache=True, _nrt=False)
def random_joint(j, S, Q, A, work):  # pragma: no cover - compiled
    """A random rotation of moved joint ``j`` inside its limits (numba's seeded generator)."""
    modes, n_axes, lower, upper = S.modes, S.n_axes, S.lower, S.upper
    if modes[j] == 1:
        for k in range(n_axes[j]):
            lo = max(lower[j, k], -math.pi)
            hi = min(upper[j, k], math.pi)
            if lo > hi:  # a range beyond ±π: sample its own span
                lo, hi = lower[j, k], upper[j, k]
            A[j, k] = lo + (hi - lo) * np.random.random()
        project_joint(j, S, Q, A, work)
    elif modes[j] == 2:
        rest, ta = S.rest, S.twist_axes
        tx, ty, tz = ta[j, 0], ta[j, 1], ta[j, 2]
        dx, dy, dz = np.random.normal(), np.random.normal(), np.random.normal()
        s = dx * tx + dy * ty + dz * tz
        dx, dy, dz = dx - s * tx, dy - s * ty, dz - s * tz
        nd = math.sqrt(dx * dx + dy * dy + dz * dz)
        if nd < 1e-12:
            dx, dy, dz, nd = ty, tz, tx, 1.0
        cone = min(S.swing[j], math.pi)
        tlo = max(S.twist_lower[j], -math.pi)
        thi = min(S.twist_upper[j], math.pi)
        sw = q_axis(dx / nd, dy / nd, dz / nd, cone * np.random.random())
        tw = q_axis(tx, ty, tz, tlo + (thi - tlo) * np.random.random())
        m = q_mul(sw[0], sw[1], sw[2], sw[3], tw[0], tw[1], tw[2], tw[3])
        r = q_mul(rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3], m[0], m[1], m[2], m[3])
        Q[j, 0], Q[j, 1], Q[j, 2], Q[j, 3] = r[0], r[1], r[2], r[3]
        project_joint(j, S, Q, A, work)


@nb.njit(cache=True, inline="always")
def dof_axis(d, S, WQ, A):  # pragma: no cover - compiled
    """World axis of DOF ``d`` at the current state."""
    parents, rest, axes = S.parents, S.rest, S.axes
    j = S.dof_joint[d]
    t = S.dof_type[d]
    k = S.dof_k[d]
    if t != 0:
        if k == 0:
            return (1.0, 0.0, 0.0)
        if k == 1:
            return (0.0, 1.0, 0.0)
        return (0.0, 0.0, 1.0)
    p = parents[j]
    if p >= 0:
        fw, fx, fy, fz = q_mul(WQ[p, 0], WQ[p, 1], WQ[p, 2], WQ[p, 3],
                              rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3])
    else:
        fw, fx, fy, fz = rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3]
    for i in range(k):
        r = q_axis(axes[j, i, 0], axes[j, i, 1], axes[j, i, 2], A[j, i])
        fw, fx, fy, fz = q_mul(fw, fx, fy, fz, r[0], r[1], r[2], r[3])
    return q_rotate(fw, fx, fy, fz, axes[j, k, 0], axes[j, k, 1], axes[j, k, 2])


@nb.njit(cache=True, inline="always")
def rotate_ball(j, wx, wy, wz, S, WQ, Q):  # pragma: no cover - compiled
    """Turn joint ``j`` by the world rotation vector ``w`` (its parent held): Q ← exp(Wp⁻¹ w) Q."""
    p = S.parents[j]
    if p >= 0:
        v = q_rotate(WQ[p, 0], -WQ[p, 1], -WQ[p, 2], -WQ[p, 3], wx, wy, wz)
    else:
        v = (wx, wy, wz)
    e = q_exp(v[0], v[1], v[2])
    r = q_mul(e[0], e[1], e[2], e[3], Q[j, 0], Q[j, 1], Q[j, 2], Q[j, 3])
    Q[j, 0] = r[0]
    Q[j, 1] = r[1]
    Q[j, 2] = r[2]
    Q[j, 3] = r[3]


@nb.njit(cache=True, _nrt=False)
def apply_step(S, WQ, Q, A, root, delta, omega, work):  # pragma: no cover - compiled
    """State += delta (all DOFs at once, linearised at ``WQ``), then project moved joints."""
    modes = S.modes
    J = Q.shape[0]
    scale = S.scale[0]
    for j in range(J):
        omega[j, 0] = 0.0
        omega[j, 1] = 0.0
        omega[j, 2] = 0.0
    for d in range(delta.shape[0]):
        j = S.dof_joint[d]
        t = S.dof_type[d]
        k = S.dof_k[d]
        if t == 0:
            A[j, k] += delta[d]
        elif t == 1:
            omega[j, k] += delta[d]
        else:
            root[k] += scale * delta[d]
    for j in range(J):
        mode = modes[j]
        if mode == 1:
            clamp_coords(j, S, Q, A)
        elif mode == 2:
            rotate_ball(j, omega[j, 0], omega[j, 1], omega[j, 2], S, WQ, Q)
            project_joint(j, S, Q, A, work)


@nb.njit(cache=True, inline="always")
def step_dof(d, S, WQ, Q, A, root, amount, work):  # pragma: no cover - compiled
    """Move one DOF by ``amount`` and project its joint (the other joints held)."""
    j = S.dof_joint[d]
    t = S.dof_type[d]
    k = S.dof_k[d]
    if t == 0:
        A[j, k] += amount
    elif t == 1:
        w = dof_axis(d, S, WQ, A)
        rotate_ball(j, amount * w[0], amount * w[1], amount * w[2], S, WQ, Q)
    else:
        root[k] += S.scale[0] * amount
        return
    project_joint(j, S, Q, A, work)


@nb.njit(cache=True, inline="always")
def locked(d, S, A, direction):  # pragma: no cover - compiled
    """True if DOF ``d`` is an Euler angle on a bound and ``direction`` pushes past it."""
    if S.dof_type[d] != 0:
        return False
    j = S.dof_joint[d]
    k = S.dof_k[d]
    lo = S.lower[j, k]
    hi = S.upper[j, k]
    if hi - lo >= 2.0 * math.pi:
        return False
    a = A[j, k]
    return (direction < 0.0 and a <= lo + _AT) or (direction > 0.0 and a >= hi - _AT)


@nb.njit(cache=True)
def perturb(S, off, Q, A, root, delta):  # pragma: no cover - compiled
    """Move every DOF by ``delta`` (linearised at the current state) and project."""
    J = Q.shape[0]
    WQ = np.empty((J, 4))
    WP = np.empty((J, 3))
    omega = np.empty((J, 3))
    work = np.empty(6)
    fk_single(S.parents, off, Q, root, WQ, WP)
    apply_step(S, WQ, Q, A, root, delta, omega, work)
