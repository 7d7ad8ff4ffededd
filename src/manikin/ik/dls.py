"""Damped least squares (Levenberg-Marquardt with error-adaptive damping): the fast default.

See ``solve_dls`` for the algorithm and ``docs/ik.md`` for the choices.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._kernels.fk import fk_single
from ._state import apply_step, locked
from ._tasks import converged, errors, jacobian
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
    E = pos_err.shape[0]
    k = min(m, n)
    # one allocation for all the work arrays
    buf = np.empty(24 * J + 3 + 2 * m + 2 * E + m * n + k * k + k + 2 * n + 6)
    o = 0
    WQ = buf[o:o + 4 * J].reshape((J, 4))
    o += 4 * J
    WP = buf[o:o + 3 * J].reshape((J, 3))
    o += 3 * J
    WQ2 = buf[o:o + 4 * J].reshape((J, 4))
    o += 4 * J
    WP2 = buf[o:o + 3 * J].reshape((J, 3))
    o += 3 * J
    Q2 = buf[o:o + 4 * J].reshape((J, 4))
    o += 4 * J
    A2 = buf[o:o + 3 * J].reshape((J, 3))
    o += 3 * J
    omega = buf[o:o + 3 * J].reshape((J, 3))
    o += 3 * J
    root2 = buf[o:o + 3]
    o += 3
    ev = buf[o:o + m]
    o += m
    ev2 = buf[o:o + m]
    o += m
    pe2 = buf[o:o + E]
    o += E
    oe2 = buf[o:o + E]
    o += E
    Jm = buf[o:o + m * n].reshape((m, n))
    o += m * n
    M = buf[o:o + k * k].reshape((k, k))
    o += k * k
    y = buf[o:o + k]
    o += k
    tmp = buf[o:o + n]
    o += n
    delta = buf[o:o + n]
    o += n
    work = buf[o:o + 6]
    active = np.ones(n, np.bool_)
    fk_single(S.parents, off, Q, root, WQ, WP)
    E = errors(S, T, WQ, WP, ev, pos_err, ori_err)
    mu = 1.0
    it = 0
    escapes = 2
    stall = 0
    conv = converged(T, pos_err, ori_err, tol, otol)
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
        big = 0.0
        for d in range(n):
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
            gain = E - E2
            Q[:] = Q2
            A[:] = A2
            root[:] = root2
            WQ, WQ2 = WQ2, WQ
            WP, WP2 = WP2, WP
            ev, ev2 = ev2, ev
            pos_err[:] = pe2
            ori_err[:] = oe2
            stall = stall + 1 if gain < 1e-7 * E + 1e-30 else 0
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
                ccd_sweep(S, T, off, Q, A, root, WQ, WP, 1.0, 1.0, ev2, ev, work, pos_err,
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
