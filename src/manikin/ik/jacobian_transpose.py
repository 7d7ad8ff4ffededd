"""Jacobian transpose with Buss's step and a backtracking line search (Welman 1993; Buss 2004).

See ``solve_jacobian_transpose`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from ._state import apply_step, locked
from ._tasks import converged, errors, jacobian

DEFAULTS = {"max_iterations": 2000, "step": 0.5, "sensitivity": 1.0, "nudges": 3}


@nb.njit(cache=True)
def solve_jacobian_transpose(S, T, off, Q, A, root, tol, otol, max_iter, step, sensitivity,
                             pos_err, ori_err):  # pragma: no cover - compiled
    """Jacobian transpose, the whole chain updated after each pass: ``Δθ = α Jᵀ e`` with
    Buss's step ``α = <e, J Jᵀ e> / |J Jᵀ e|²`` times ``sensitivity``, halved until the error
    drops (a backtracking line search). The gradient of DOFs pushing into a bound is dropped."""
    J = Q.shape[0]
    n = S.dof_joint.shape[0]
    m = T.n_rows[0]
    WQ = np.empty((J, 4))
    WP = np.empty((J, 3))
    WQ2 = np.empty((J, 4))
    WP2 = np.empty((J, 3))
    Q2 = np.empty_like(Q)
    A2 = np.empty_like(A)
    root2 = np.empty(3)
    ev = np.empty(m)
    ev2 = np.empty(m)
    pe2 = np.empty_like(pos_err)
    oe2 = np.empty_like(ori_err)
    Jm = np.empty((m, n))
    g = np.empty(n)
    Jg = np.empty(m)
    delta = np.empty(n)
    omega = np.empty((J, 3))
    work = np.empty(6)
    fk_single(S.parents, off, Q, root, WQ, WP)
    E = errors(S, T, WQ, WP, ev, pos_err, ori_err)
    it = 0
    stall = 0
    conv = converged(T, pos_err, ori_err, tol, otol)
    boost = 1.0
    while not conv and it < max_iter:
        it += 1
        jacobian(S, T, WQ, WP, A, Jm)
        for d in range(n):
            s = 0.0
            for r in range(m):
                s += Jm[r, d] * ev[r]
            if locked(d, S, A, s):
                s = 0.0
            g[d] = s
        num = 0.0
        den = 0.0
        for r in range(m):
            s = 0.0
            for d in range(n):
                s += Jm[r, d] * g[d]
            Jg[r] = s
            num += ev[r] * s
            den += s * s
        if den <= 1e-300:
            break
        alpha = sensitivity * boost * num / den
        accepted = False
        for _ in range(12):
            big = 0.0
            for d in range(n):
                delta[d] = alpha * g[d]
                big = max(big, abs(delta[d]))
            if big > step:
                for d in range(n):
                    delta[d] *= step / big
            Q2[:] = Q
            A2[:] = A
            root2[:] = root
            apply_step(S, WQ, Q2, A2, root2, delta, omega, work)
            fk_single(S.parents, off, Q2, root2, WQ2, WP2)
            E2 = errors(S, T, WQ2, WP2, ev2, pe2, oe2)
            if E2 < E:
                accepted = True
                break
            alpha *= 0.5
        if not accepted:
            stall += 1
            boost = 1.0
            if stall >= 3:
                break
            continue
        gain = E - E2
        stall = stall + 1 if gain < 1e-7 * E + 1e-30 else 0
        Q[:] = Q2
        A[:] = A2
        root[:] = root2
        WQ, WQ2 = WQ2, WQ
        WP, WP2 = WP2, WP
        ev, ev2 = ev2, ev
        pos_err[:] = pe2
        ori_err[:] = oe2
        E = E2
        conv = converged(T, pos_err, ori_err, tol, otol)
        if stall >= 20:
            break
    return it, conv
