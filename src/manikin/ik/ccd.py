"""Cyclic coordinate descent with position and orientation error (Welman 1993).

See ``solve_ccd`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from .._kernels.quat import q_rotate
from ._state import dof_axis, step_dof
from ._tasks import column, effector_pose, errors, evaluate, settle

DEFAULTS = {"max_iterations": 1000, "step": 1.0, "sensitivity": 1.0, "nudges": 3}


@nb.njit(cache=True, inline="always")
def ccd_terms(e, S, T, WQ, WP, j, wx, wy, wz):  # pragma: no cover - compiled
    """Welman's (1993) CCD terms k1, k2, k3 of effector ``e`` for a turn about ``w`` at
    joint ``j``: the objective is ``k1 (1 - cos φ) + k2 cos φ + k3 sin φ``."""
    inv = 1.0 / S.scale[0]
    k1 = 0.0
    k2 = 0.0
    k3 = 0.0
    if T.has_pos[e]:
        p = effector_pose(e, S, WQ, WP)
        t = T.tpos[e]
        hx, hy, hz = (p[0] - WP[j, 0]) * inv, (p[1] - WP[j, 1]) * inv, (p[2] - WP[j, 2]) * inv
        dx, dy, dz = (t[0] - WP[j, 0]) * inv, (t[1] - WP[j, 1]) * inv, (t[2] - WP[j, 2]) * inv
        w = T.wpos[e]
        k1 += w * (dx * wx + dy * wy + dz * wz) * (hx * wx + hy * wy + hz * wz)
        k2 += w * (dx * hx + dy * hy + dz * hz)
        k3 += w * (wx * (hy * dz - hz * dy) + wy * (hz * dx - hx * dz) + wz * (hx * dy - hy * dx))
    if T.has_ori[e]:
        ej = S.eff_joint[e]
        q = WQ[ej]
        t = T.tori[e]
        w = T.wori[e]
        for c in range(3):
            ux, uy, uz = (1.0 if c == 0 else 0.0), (1.0 if c == 1 else 0.0), (1.0 if c == 2
                                                                              else 0.0)
            h = q_rotate(q[0], q[1], q[2], q[3], ux, uy, uz)
            d = q_rotate(t[0], t[1], t[2], t[3], ux, uy, uz)
            k1 += w * (d[0] * wx + d[1] * wy + d[2] * wz) * (h[0] * wx + h[1] * wy + h[2] * wz)
            k2 += w * (d[0] * h[0] + d[1] * h[1] + d[2] * h[2])
            k3 += w * (wx * (h[1] * d[2] - h[2] * d[1]) + wy * (h[2] * d[0] - h[0] * d[2])
                       + wz * (h[0] * d[1] - h[1] * d[0]))
    return k1, k2, k3


@nb.njit(cache=True, _nrt=False)
def ccd_sweep(S, T, off, Q, A, root, WQ, WP, step, sensitivity, ev, col, work, pos_err,
              ori_err):  # pragma: no cover - compiled
    """One CCD pass over every DOF from the tips to the base (Welman's angle per axis)."""
    n = S.dof_joint.shape[0]
    m = T.n_rows[0]
    E_n = T.row_pos.shape[0]
    anc = S.anc
    for dd in range(n - 1, -1, -1):
        j = S.dof_joint[dd]
        if S.dof_type[dd] == 2:  # root translation: move by the mean position error
            column(dd, S, T, WQ, WP, A, col)
            errors(S, T, WQ, WP, ev, pos_err, ori_err)
            num = 0.0
            den = 1e-300
            for r in range(m):
                num += col[r] * ev[r]
                den += col[r] * col[r]
            if den > 1e-18:
                step_dof(dd, S, WQ, Q, A, root, sensitivity * num / den, work)
                fk_single(S.parents, off, Q, root, WQ, WP)
            continue
        w = dof_axis(dd, S, WQ, A)
        k1 = 0.0
        k2 = 0.0
        k3 = 0.0
        for e in range(E_n):
            if anc[j, S.eff_joint[e]]:
                a, b, c = ccd_terms(e, S, T, WQ, WP, j, w[0], w[1], w[2])
                k1 += a
                k2 += b
                k3 += c
        turn(dd, S, off, Q, A, root, WQ, WP, k1, k2, k3, step, sensitivity, work)


@nb.njit(cache=True, inline="always")
def turn(d, S, off, Q, A, root, WQ, WP, k1, k2, k3, step, sensitivity, work):
    # pragma: no cover - compiled
    """Turn DOF ``d`` by the angle that maximises ``k1 (1 - cos φ) + k2 cos φ + k3 sin φ``
    (Welman), times ``sensitivity``, at most ``step``; the FK ``WQ, WP`` follows."""
    if abs(k3) < 1e-300 and k2 - k1 >= 0.0:
        return
    phi = math.atan2(k3, k2 - k1) * sensitivity
    phi = max(-step, min(step, phi))
    step_dof(d, S, WQ, Q, A, root, phi, work)
    fk_single(S.parents, off, Q, root, WQ, WP)


@nb.njit(cache=True, _nrt=True)  # returns views: see _state.unpack_problem
def sweep_buffers(J, m):  # pragma: no cover - compiled
    """``(WQ (J, 4), WP (J, 3), ev (m,), col (m,), work (6,))``: the FK, error vector, a
    Jacobian column and scratch of the CCD family's solvers, in one allocation."""
    buf = np.empty(7 * J + 2 * m + 6)
    return (buf[0:4 * J].reshape((J, 4)), buf[4 * J:7 * J].reshape((J, 3)),
            buf[7 * J:7 * J + m], buf[7 * J + m:7 * J + 2 * m], buf[7 * J + 2 * m:])


@nb.njit(cache=True)
def solve_ccd(S, T, off, Q, A, root, tol, otol, max_iter, step, sensitivity, pos_err,
              ori_err):  # pragma: no cover - compiled
    """Cyclic coordinate descent with position and orientation error (Welman 1993): each DOF
    from the tips to the base turns by the angle that maximises the summed objective of the
    effectors it moves, scaled by ``sensitivity``, at once; several effectors share joints."""
    WQ, WP, ev, col, work = sweep_buffers(Q.shape[0], T.n_rows[0])
    E, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    it = 0
    stall = 0
    while not conv and it < max_iter:
        it += 1
        ccd_sweep(S, T, off, Q, A, root, WQ, WP, step, sensitivity, ev, col, work, pos_err,
                  ori_err)
        E, conv, stall = settle(S, T, WQ, WP, ev, pos_err, ori_err, tol, otol, E, stall)
        if stall >= 10:
            break
    return it, conv
