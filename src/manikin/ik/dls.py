"""Damped least squares (Levenberg-Marquardt with error-adaptive damping): the fast default.

See ``solve_dls`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ._state import locked
from ._tasks import (
    converged,
    errors,
    evaluate,
    jacobian,
    stalled,
    take_step,
    trial_buffers,
    try_step,
)
from .ccd import ccd_sweep

DEFAULTS = {"max_iterations": 30, "step": 0.5, "sensitivity": 1.0, "nudges": 0}


@nb.njit(cache=True, _nrt=False)
def cholesky_solve(M, b, k, x):  # pragma: no cover - compiled
    """Solve ``M x = b`` for symmetric positive definite ``M[:k, :k]`` (M overwritten)."""
    for i in range(k):
        s = M[i, i]
        for p in range(i):
            s -= M[i, p] * M[i, p]
        if s <= 1e-300:
            s = 1e-300
        d = math.sqrt(s)
        M[i, i] = d
        for r in range(i + 1, k):
            s = M[r, i]
            for p in range(i):
                s -= M[r, p] * M[i, p]
            M[r, i] = s / d
    for i in range(k):
        s = b[i]
        for p in range(i):
            s -= M[i, p] * x[p]
        x[i] = s / M[i, i]
    for i in range(k - 1, -1, -1):
        s = x[i]
        for p in range(i + 1, k):
            s -= M[p, i] * x[p]
        x[i] = s / M[i, i]


@nb.njit(cache=True, _nrt=False)
def dls_direction(Jm, ev, lam2, active, delta, M, y, tmp):  # pragma: no cover - compiled
    """``delta = Jᵀ (J Jᵀ + λ² I)⁻¹ e`` (or the n×n form when it is smaller) over the active
    columns; inactive DOFs get 0."""
    m, n = Jm.shape
    if m <= n:
        for a in range(m):
            for b in range(a + 1):
                s = 0.0
                for d in range(n):
                    if active[d]:
                        s += Jm[a, d] * Jm[b, d]
                M[a, b] = s
                M[b, a] = s
            M[a, a] += lam2
        cholesky_solve(M, ev, m, y)
        for d in range(n):
            s = 0.0
            if active[d]:
                for a in range(m):
                    s += Jm[a, d] * y[a]
            delta[d] = s
    else:
        for a in range(n):
            for b in range(a + 1):
                s = 0.0
                if active[a] and active[b]:
                    for r in range(m):
                        s += Jm[r, a] * Jm[r, b]
                M[a, b] = s
                M[b, a] = s
            M[a, a] += lam2
            s = 0.0
            if active[a]:
                for r in range(m):
                    s += Jm[r, a] * ev[r]
            tmp[a] = s
        cholesky_solve(M, tmp, n, delta)
        for d in range(n):
            if not active[d]:
                delta[d] = 0.0


@nb.njit(cache=True)
def solve_dls(S, T, off, Q, A, root, tol, otol, max_iter, step, pos_err, ori_err):
    # pragma: no cover - compiled
    """Levenberg-Marquardt damped least squares. Damping ``λ² = μ (E + 1e-9)`` follows the
    error (Sugihara 2011) and grows ×10 when a step fails to lower it (near singularities and
    limits); DOFs pushed into a bound are dropped and the step recomputed. Returns
    ``(iterations, converged)``."""
    J = Q.shape[0]
    n = S.dof_joint.shape[0]
    m = T.n_rows[0]
    k = min(m, n)
    W = trial_buffers(J, m, pos_err.shape[0], n)
    WQ, WP, ev, delta, work = W.WQ, W.WP, W.ev, W.delta, W.work
    Jm = np.empty((m, n))
    M = np.empty((k, k))
    y = np.empty(k)
    tmp = np.empty(n)
    active = np.ones(n, np.bool_)
    E, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    mu = 1.0
    it = 0
    escapes = 2
    stall = 0
    while not conv and it < max_iter:
        it += 1
        jacobian(S, T, WQ, WP, A, Jm)
        lam2 = mu * (E + 1e-9)
        for d in range(n):
            active[d] = True
        for _ in range(3):
            dls_direction(Jm, ev, lam2, active, delta, M, y, tmp)
            again = False
            for d in range(n):
                if active[d] and locked(d, S, A, delta[d]):
                    active[d] = False
                    again = True
            if not again:
                break
        E2 = try_step(S, T, off, Q, A, root, step, W)
        if E2 < E:
            take_step(Q, A, root, pos_err, ori_err, W)
            stall = stalled(E, E2, stall)
            E = E2
            mu = max(mu * 0.3, 1e-4)
            conv = converged(T, pos_err, ori_err, tol, otol)
        else:
            mu *= 10.0
            stall += 1
        if (stall >= 4 or mu > 1e10) and escapes > 0 and not conv:
            # stuck short of the target (a saddle: a straight arm on its limit, a pinned
            # joint): a few CCD sweeps leave it, then damped least squares resumes
            escapes -= 1
            for _ in range(8):
                ccd_sweep(S, T, off, Q, A, root, WQ, WP, 1.0, 1.0, W.ev2, ev, work, pos_err,
                          ori_err)
                it += 1
            E = errors(S, T, WQ, WP, ev, pos_err, ori_err)
            conv = converged(T, pos_err, ori_err, tol, otol)
            mu = 1.0
            stall = 0
            continue
        if stall >= 12 or mu > 1e14:
            break
    return it, conv
