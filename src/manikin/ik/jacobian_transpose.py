"""Jacobian transpose with Buss's step and a backtracking line search (Welman 1993; Buss 2004).

See ``solve_jacobian_transpose`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._state import locked
from ._tasks import converged, evaluate, jacobian, stalled, take_step, trial_buffers, try_step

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
    W = trial_buffers(J, m, pos_err.shape[0], n)
    WQ, WP, ev, delta = W.WQ, W.WP, W.ev, W.delta
    Jm = np.empty((m, n))
    g = np.empty(n)
    Jg = np.empty(m)
    E, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    it = 0
    stall = 0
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
            for d in range(n):
                delta[d] = alpha * g[d]
            E2 = try_step(S, T, off, Q, A, root, step, W)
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
        stall = stalled(E, E2, stall)
        take_step(Q, A, root, pos_err, ori_err, W)
        E = E2
        conv = converged(T, pos_err, ori_err, tol, otol)
        if stall >= 20:
            break
    return it, conv
