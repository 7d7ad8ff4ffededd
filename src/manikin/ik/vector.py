"""The paper's simple vector method: each DOF, from the effector to the base, turns at once by
the rotation the force vector makes about it.

See ``solve_vector`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from ._state import step_dof
from ._tasks import column, errors, evaluate, settle
from .ccd import sweep_buffers

DEFAULTS = {"max_iterations": 1000, "step": 0.5, "sensitivity": 1.0, "nudges": 3}


@nb.njit(cache=True, _nrt=False)
def clamp_errors(T, ev, out, pmax, omax):  # pragma: no cover - compiled
    """``ev`` with each effector's position block clamped to ``pmax`` (chain lengths, times its
    weight) and orientation block to ``omax`` radians (Buss & Kim's error clamping)."""
    for r in range(ev.shape[0]):
        out[r] = ev[r]
    for e in range(T.row_pos.shape[0]):
        for r, lim in ((T.row_pos[e], pmax * T.wpos[e]), (T.row_ori[e], omax * T.wori[e])):
            if r < 0:
                continue
            nn = math.sqrt(ev[r] ** 2 + ev[r + 1] ** 2 + ev[r + 2] ** 2)
            if nn > lim:
                k = lim / nn
                out[r] = ev[r] * k
                out[r + 1] = ev[r + 1] * k
                out[r + 2] = ev[r + 2] * k


@nb.njit(cache=True)
def solve_vector(S, T, off, Q, A, root, tol, otol, max_iter, step, sensitivity, pos_err,
                 ori_err):  # pragma: no cover - compiled
    """The paper's simple method: walk the DOFs from the effectors to the base; each turns at
    once by the rotation the force vector (effector → target, and the orientation error) makes
    about its axis, ``Δθ = s (c·f) / (c·c)`` with ``c`` the motion the DOF gives the effector
    and ``s`` the sensitivity; repeat until within tolerance."""
    n = S.dof_joint.shape[0]
    m = T.n_rows[0]
    WQ, WP, ev, col, work = sweep_buffers(Q.shape[0], m)
    evc = np.empty(m)
    E, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    it = 0
    stall = 0
    while not conv and it < max_iter:
        it += 1
        for dd in range(n - 1, -1, -1):
            column(dd, S, T, WQ, WP, A, col)
            clamp_errors(T, ev, evc, 0.2, 0.5)
            num = 0.0
            den = 1e-300
            for r in range(m):
                num += col[r] * evc[r]
                den += col[r] * col[r]
            if den < 1e-18:
                continue
            amount = sensitivity * num / den
            amount = max(-step, min(step, amount))
            step_dof(dd, S, WQ, Q, A, root, amount, work)
            fk_single(S.parents, off, Q, root, WQ, WP)
            errors(S, T, WQ, WP, ev, pos_err, ori_err)
        E, conv, stall = settle(S, T, WQ, WP, ev, pos_err, ori_err, tol, otol, E, stall)
        if stall >= 10:
            break
    return it, conv
