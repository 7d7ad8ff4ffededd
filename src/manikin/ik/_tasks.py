"""Task errors, convergence and Jacobians of the packed problem (``_state``): what every
solver asks of the current pose."""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from .._kernels.quat import q_axis, q_log, q_mul, q_rotate
from ._state import apply_step, dof_axis, limits_hit


@nb.njit(cache=True, inline="always")
def effector_pose(e, S, WQ, WP):  # pragma: no cover - compiled
    j = S.eff_joint[e]
    o = S.eff_offset[e]
    v = q_rotate(WQ[j, 0], WQ[j, 1], WQ[j, 2], WQ[j, 3], o[0], o[1], o[2])
    return (WP[j, 0] + v[0], WP[j, 1] + v[1], WP[j, 2] + v[2])


@nb.njit(cache=True, inline="always")
def ori_error(e, S, T, WQ):  # pragma: no cover - compiled
    """World rotation vector taking the effector's orientation to its target."""
    j = S.eff_joint[e]
    t = T.tori[e]
    r = q_mul(t[0], t[1], t[2], t[3], WQ[j, 0], -WQ[j, 1], -WQ[j, 2], -WQ[j, 3])
    return q_log(r[0], r[1], r[2], r[3])


@nb.njit(cache=True, _nrt=False)
def pole_goal(e, m, b, tpos, pole_pos, has_pos, eff_joint, WP):  # pragma: no cover - compiled
    """Where the pole joint ``m`` (above it: ``b``) of effector ``e`` should be: same distance
    from the base-target axis, turned into the half-plane of the pole. (Explicit arrays, not the
    ``S``/``T`` tuples: a call site passing those costs ~0.25 µs even when not taken.)"""
    tp = tpos[e]
    pp = pole_pos[e]
    ux, uy, uz = tp[0] - WP[b, 0], tp[1] - WP[b, 1], tp[2] - WP[b, 2]
    if not has_pos[e]:
        ej = eff_joint[e]
        ux, uy, uz = WP[ej, 0] - WP[b, 0], WP[ej, 1] - WP[b, 1], WP[ej, 2] - WP[b, 2]
    nu = math.sqrt(ux * ux + uy * uy + uz * uz)
    vx, vy, vz = WP[m, 0] - WP[b, 0], WP[m, 1] - WP[b, 1], WP[m, 2] - WP[b, 2]
    if nu < 1e-12:
        return (WP[m, 0], WP[m, 1], WP[m, 2])
    ux, uy, uz = ux / nu, uy / nu, uz / nu
    dx, dy, dz = pp[0] - WP[b, 0], pp[1] - WP[b, 1], pp[2] - WP[b, 2]
    s = dx * ux + dy * uy + dz * uz
    dx, dy, dz = dx - s * ux, dy - s * uy, dz - s * uz
    nd = math.sqrt(dx * dx + dy * dy + dz * dz)
    c = vx * ux + vy * uy + vz * uz
    px, py, pz = vx - c * ux, vy - c * uy, vz - c * uz
    r = math.sqrt(px * px + py * py + pz * pz)
    if nd < 1e-12:
        return (WP[m, 0], WP[m, 1], WP[m, 2])
    return (WP[b, 0] + c * ux + r * dx / nd, WP[b, 1] + c * uy + r * dy / nd,
            WP[b, 2] + c * uz + r * dz / nd)


@nb.njit(cache=True, _nrt=False)
def errors(S, T, WQ, WP, ev, pos_err, ori_err):  # pragma: no cover - compiled
    """Fill the scaled error vector ``ev``; per-effector errors; returns ``0.5 |ev|²``."""
    inv = 1.0 / S.scale[0]
    eff_joint, eff_offset = S.eff_joint, S.eff_offset
    E = eff_joint.shape[0]
    tpos, has_pos, has_ori, wpos, wori = T.tpos, T.has_pos, T.has_ori, T.wpos, T.wori
    row_pos, row_ori = T.row_pos, T.row_ori
    pole_joint = T.pole_joint
    total = 0.0
    for e in range(E):
        pos_err[e] = 0.0
        ori_err[e] = 0.0
        if has_pos[e]:
            # effector_pose, written out (the same arithmetic)
            j = eff_joint[e]
            v = q_rotate(WQ[j, 0], WQ[j, 1], WQ[j, 2], WQ[j, 3], eff_offset[e, 0], eff_offset[e, 1],
                     eff_offset[e, 2])
            p = (WP[j, 0] + v[0], WP[j, 1] + v[1], WP[j, 2] + v[2])
            dx, dy, dz = tpos[e, 0] - p[0], tpos[e, 1] - p[1], tpos[e, 2] - p[2]
            pos_err[e] = math.sqrt(dx * dx + dy * dy + dz * dz)
            r = row_pos[e]
            w = wpos[e] * inv
            ev[r] = w * dx
            ev[r + 1] = w * dy
            ev[r + 2] = w * dz
        if has_ori[e]:
            o = ori_error(e, S, T, WQ)
            ori_err[e] = math.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
            r = row_ori[e]
            w = wori[e]
            ev[r] = w * o[0]
            ev[r + 1] = w * o[1]
            ev[r + 2] = w * o[2]
        if pole_joint[e] >= 0:
            m = pole_joint[e]
            g = pole_goal(e, m, T.pole_base[e], tpos, T.pole_pos, has_pos, eff_joint, WP)
            r = T.row_pole[e]
            w = T.pole_w[e] * inv
            ev[r] = w * (g[0] - WP[m, 0])
            ev[r + 1] = w * (g[1] - WP[m, 1])
            ev[r + 2] = w * (g[2] - WP[m, 2])
    for r in range(ev.shape[0]):
        total += ev[r] * ev[r]
    return 0.5 * total


@nb.njit(cache=True, inline="always")
def converged(T, pos_err, ori_err, tol, otol):  # pragma: no cover - compiled
    for e in range(pos_err.shape[0]):
        if T.has_pos[e] and pos_err[e] > tol:
            return False
        if T.has_ori[e] and ori_err[e] > otol:
            return False
    return True


@nb.njit(cache=True, inline="always")
def score(T, pos_err, ori_err, tol, otol):  # pragma: no cover - compiled
    """How far from converged: the largest error relative to its tolerance."""
    s = 0.0
    for e in range(pos_err.shape[0]):
        if T.has_pos[e]:
            s = max(s, pos_err[e] / tol)
        if T.has_ori[e]:
            s = max(s, ori_err[e] / otol)
    return s


@nb.njit(cache=True, _nrt=False)
def column(d, S, T, WQ, WP, A, col):  # pragma: no cover - compiled
    """Jacobian column of DOF ``d`` (scaled rows) into ``col``."""
    inv = 1.0 / S.scale[0]
    anc = S.anc
    j = S.dof_joint[d]
    t = S.dof_type[d]
    w = dof_axis(d, S, WQ, A)
    for r in range(col.shape[0]):
        col[r] = 0.0
    E = S.eff_joint.shape[0]
    for e in range(E):
        ej = S.eff_joint[e]
        if not anc[j, ej]:
            continue
        if T.has_pos[e]:
            r = T.row_pos[e]
            if t == 2:
                s = T.wpos[e]  # translation in units of the scale: d(p/L)/ds = axis
                col[r] = s * w[0]
                col[r + 1] = s * w[1]
                col[r + 2] = s * w[2]
            else:
                p = effector_pose(e, S, WQ, WP)
                lx, ly, lz = p[0] - WP[j, 0], p[1] - WP[j, 1], p[2] - WP[j, 2]
                s = T.wpos[e] * inv
                col[r] = s * (w[1] * lz - w[2] * ly)
                col[r + 1] = s * (w[2] * lx - w[0] * lz)
                col[r + 2] = s * (w[0] * ly - w[1] * lx)
        if T.has_ori[e] and t != 2:
            r = T.row_ori[e]
            s = T.wori[e]
            col[r] = s * w[0]
            col[r + 1] = s * w[1]
            col[r + 2] = s * w[2]
    for e in range(E):
        m = T.pole_joint[e]
        if m < 0 or not anc[j, m]:
            continue
        r = T.row_pole[e]
        if t == 2:
            s = T.pole_w[e]
            col[r] = s * w[0]
            col[r + 1] = s * w[1]
            col[r + 2] = s * w[2]
        else:
            lx, ly, lz = WP[m, 0] - WP[j, 0], WP[m, 1] - WP[j, 1], WP[m, 2] - WP[j, 2]
            s = T.pole_w[e] * inv
            col[r] = s * (w[1] * lz - w[2] * ly)
            col[r + 1] = s * (w[2] * lx - w[0] * lz)
            col[r + 2] = s * (w[0] * ly - w[1] * lx)


@nb.njit(cache=True, _nrt=False)
def jacobian(S, T, WQ, WP, A, Jm):  # pragma: no cover - compiled
    """The scaled Jacobian ``Jm (rows, n)`` of every task at the current state. The DOF axes
    come from one running frame per joint (few sines), the effector positions from
    ``effector_pose``."""
    n = Jm.shape[1]
    E = S.eff_joint.shape[0]
    inv = 1.0 / S.scale[0]
    anc = S.anc
    parents, rest, axes, n_axes = S.parents, S.rest, S.axes, S.n_axes
    eff_joint = S.eff_joint
    dof_joint, dof_type, dof_k = S.dof_joint, S.dof_type, S.dof_k
    has_pos, has_ori, wpos, wori = T.has_pos, T.has_ori, T.wpos, T.wori
    row_pos, row_ori = T.row_pos, T.row_ori
    pole_joint, row_pole, pole_w = T.pole_joint, T.row_pole, T.pole_w
    Jm[:, :] = 0.0
    fw, fx, fy, fz = 1.0, 0.0, 0.0, 0.0
    for d in range(n):
        j = dof_joint[d]
        t = dof_type[d]
        k = dof_k[d]
        if t != 0:
            wx = 1.0 if k == 0 else 0.0
            wy = 1.0 if k == 1 else 0.0
            wz = 1.0 if k == 2 else 0.0
        else:
            if k == 0:
                pj = parents[j]
                if pj >= 0:
                    fw, fx, fy, fz = q_mul(WQ[pj, 0], WQ[pj, 1], WQ[pj, 2], WQ[pj, 3],
                                           rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3])
                else:
                    fw, fx, fy, fz = rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3]
            wx, wy, wz = q_rotate(fw, fx, fy, fz, axes[j, k, 0], axes[j, k, 1], axes[j, k, 2])
            if k + 1 < n_axes[j]:
                q = q_axis(axes[j, k, 0], axes[j, k, 1], axes[j, k, 2], A[j, k])
                fw, fx, fy, fz = q_mul(fw, fx, fy, fz, q[0], q[1], q[2], q[3])
        for e in range(E):
            if not anc[j, eff_joint[e]]:
                continue
            if has_pos[e]:
                r = row_pos[e]
                if t == 2:
                    s = wpos[e]
                    Jm[r, d] = s * wx
                    Jm[r + 1, d] = s * wy
                    Jm[r + 2, d] = s * wz
                else:
                    p = effector_pose(e, S, WQ, WP)
                    lx, ly, lz = p[0] - WP[j, 0], p[1] - WP[j, 1], p[2] - WP[j, 2]
                    s = wpos[e] * inv
                    Jm[r, d] = s * (wy * lz - wz * ly)
                    Jm[r + 1, d] = s * (wz * lx - wx * lz)
                    Jm[r + 2, d] = s * (wx * ly - wy * lx)
            if has_ori[e] and t != 2:
                r = row_ori[e]
                s = wori[e]
                Jm[r, d] = s * wx
                Jm[r + 1, d] = s * wy
                Jm[r + 2, d] = s * wz
            m = pole_joint[e]
            if m >= 0 and anc[j, m]:
                r = row_pole[e]
                if t == 2:
                    s = pole_w[e]
                    Jm[r, d] = s * wx
                    Jm[r + 1, d] = s * wy
                    Jm[r + 2, d] = s * wz
                else:
                    lx, ly, lz = WP[m, 0] - WP[j, 0], WP[m, 1] - WP[j, 1], WP[m, 2] - WP[j, 2]
                    s = pole_w[e] * inv
                    Jm[r, d] = s * (wy * lz - wz * ly)
                    Jm[r + 1, d] = s * (wz * lx - wx * lz)
                    Jm[r + 2, d] = s * (wx * ly - wy * lx)


@nb.njit(cache=True)
def finish(S, T, off, Q, A, root, margin, pos_err, ori_err, positions, at_limit):
    # pragma: no cover - compiled
    """Final errors (NaN where no such target), effector positions, joints on a limit."""
    J = Q.shape[0]
    m = T.n_rows[0]
    buf = np.empty(7 * J + m + 12)
    WQ = buf[0:4 * J].reshape((J, 4))
    WP = buf[4 * J:7 * J].reshape((J, 3))
    ev = buf[7 * J:7 * J + m]
    fk_single(S.parents, off, Q, root, WQ, WP)
    errors(S, T, WQ, WP, ev, pos_err, ori_err)
    report(S, T, WQ, WP, Q, A, margin, pos_err, ori_err, positions, at_limit, buf[7 * J + m:])


@nb.njit(cache=True, _nrt=False)
def report(S, T, WQ, WP, Q, A, margin, pos_err, ori_err, positions, at_limit, work):
    # pragma: no cover - compiled
    """``finish`` after the FK and ``errors`` of the final pose (``WQ``, ``WP``): NaN errors
    where no such target, effector positions, joints on a limit (``work (12,)`` scratch)."""
    for e in range(pos_err.shape[0]):
        p = effector_pose(e, S, WQ, WP)
        positions[e, 0], positions[e, 1], positions[e, 2] = p[0], p[1], p[2]
        if not T.has_pos[e]:
            pos_err[e] = np.nan
        if not T.has_ori[e]:
            ori_err[e] = np.nan
    limits_hit(S, Q, A, at_limit, margin, work)


# ---- the loop of every solver -----------------------------------------------------------------

@nb.njit(cache=True, _nrt=False)
def evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol):
    # pragma: no cover - compiled
    """FK of the state into ``WQ, WP`` and its errors: returns ``(0.5 |ev|², converged)``."""
    fk_single(S.parents, off, Q, root, WQ, WP)
    E = errors(S, T, WQ, WP, ev, pos_err, ori_err)
    return E, converged(T, pos_err, ori_err, tol, otol)


@nb.njit(cache=True, inline="always")
def stalled(E, E2, stall):  # pragma: no cover - compiled
    """The count of iterations in a row that lowered the error ``E`` to ``E2`` by less than
    1e-7 of it (the solvers stop after a few)."""
    return stall + 1 if E - E2 < 1e-7 * E + 1e-30 else 0


@nb.njit(cache=True, _nrt=False)
def settle(S, T, WQ, WP, ev, pos_err, ori_err, tol, otol, E, stall):
    # pragma: no cover - compiled
    """After a sweep of the CCD family (FK in ``WQ, WP``): ``(error, converged, stall)``."""
    E2 = errors(S, T, WQ, WP, ev, pos_err, ori_err)
    return E2, converged(T, pos_err, ori_err, tol, otol), stalled(E, E2, stall)


class Trial(NamedTuple):
    """Work arrays of the solvers that try a step before taking it (dls, Jacobian transpose):
    the current pose's FK and error vector, the trial state with its FK and errors, the step
    and ``apply_step``'s scratch."""

    WQ: np.ndarray  # (J, 4) world rotations of the state
    WP: np.ndarray  # (J, 3)
    ev: np.ndarray  # (m,) its error vector
    Q2: np.ndarray  # (J, 4) the trial
    A2: np.ndarray  # (J, 3)
    root2: np.ndarray  # (3,)
    WQ2: np.ndarray  # (J, 4)
    WP2: np.ndarray  # (J, 3)
    ev2: np.ndarray  # (m,)
    pe2: np.ndarray  # (E,)
    oe2: np.ndarray  # (E,)
    delta: np.ndarray  # (n,) the step
    omega: np.ndarray  # (J, 3) scratch
    work: np.ndarray  # (6,) scratch


@nb.njit(cache=True, _nrt=True)  # returns views: see _state.unpack_problem
def trial_buffers(J, m, E, n):  # pragma: no cover - compiled
    """A ``Trial`` in one allocation."""
    buf = np.empty(24 * J + 3 + 2 * m + 2 * E + n + 6)
    WQ = buf[0:4 * J].reshape((J, 4))
    WP = buf[4 * J:7 * J].reshape((J, 3))
    Q2 = buf[7 * J:11 * J].reshape((J, 4))
    A2 = buf[11 * J:14 * J].reshape((J, 3))
    WQ2 = buf[14 * J:18 * J].reshape((J, 4))
    WP2 = buf[18 * J:21 * J].reshape((J, 3))
    omega = buf[21 * J:24 * J].reshape((J, 3))
    o = 24 * J
    root2 = buf[o:o + 3]
    ev = buf[o + 3:o + 3 + m]
    ev2 = buf[o + 3 + m:o + 3 + 2 * m]
    o += 3 + 2 * m
    pe2 = buf[o:o + E]
    oe2 = buf[o + E:o + 2 * E]
    o += 2 * E
    return Trial(WQ, WP, ev, Q2, A2, root2, WQ2, WP2, ev2, pe2, oe2, buf[o:o + n],
                 omega, buf[o + n:o + n + 6])


@nb.njit(cache=True, inline="always")
def cap_step(delta, step):  # pragma: no cover - compiled
    """Scale ``delta`` so that no DOF moves more than ``step``; returns its largest move."""
    big = 0.0
    for d in range(delta.shape[0]):
        big = max(big, abs(delta[d]))
    if big > step:
        for d in range(delta.shape[0]):
            delta[d] *= step / big
        big = step
    return big


@nb.njit(cache=True, _nrt=False)
def try_step(S, T, off, Q, A, root, step, W):  # pragma: no cover - compiled
    """Scale the step ``W.delta`` so that no DOF moves more than ``step``, apply it to a copy
    of the state (linearised at ``W.WQ``): the trial; returns its error (``errors``)."""
    delta = W.delta
    cap_step(delta, step)
    Q2, A2, root2 = W.Q2, W.A2, W.root2
    for j in range(Q.shape[0]):
        for c in range(4):
            Q2[j, c] = Q[j, c]
        for c in range(3):
            A2[j, c] = A[j, c]
    for c in range(3):
        root2[c] = root[c]
    apply_step(S, W.WQ, Q2, A2, root2, delta, W.omega, W.work)
    fk_single(S.parents, off, Q2, root2, W.WQ2, W.WP2)
    return errors(S, T, W.WQ2, W.WP2, W.ev2, W.pe2, W.oe2)


@nb.njit(cache=True, _nrt=False)
def take_step(Q, A, root, pos_err, ori_err, W):  # pragma: no cover - compiled
    """The trial of ``try_step`` becomes the state (with its FK and errors)."""
    for j in range(Q.shape[0]):
        for c in range(4):
            Q[j, c] = W.Q2[j, c]
            W.WQ[j, c] = W.WQ2[j, c]
        for c in range(3):
            A[j, c] = W.A2[j, c]
            W.WP[j, c] = W.WP2[j, c]
    for c in range(3):
        root[c] = W.root2[c]
    for r in range(W.ev.shape[0]):
        W.ev[r] = W.ev2[r]
    for e in range(pos_err.shape[0]):
        pos_err[e] = W.pe2[e]
        ori_err[e] = W.oe2[e]
