# ruff: noqa: NPY002  (numba compiles only the legacy np.random API, seeded per call)
"""The whole of ``solve_ik`` after its checks, in one compiled call: the seed pose checked and
projected, the method's attempt, nudges and random restarts, the final errors."""

from __future__ import annotations

import numba as nb
import numpy as np

from ._state import (
    check_pose,
    init_state,
    perturb,
    random_joint,
    unpack_output,
    unpack_problem,
    unpack_targets,
)
from ._tasks import evaluate, finish, report, score
from .ccd import solve_ccd
from .dls import solve_dls
from .fabrik import solve_fabrik, unpack_tree
from .jacobian_transpose import solve_jacobian_transpose
from .vector import solve_vector

#: ``solve_all``'s code of each method
CODES = {"dls": 0, "jacobian_transpose": 1, "ccd": 2, "vector": 3, "fabrik": 4}


@nb.njit(cache=True)
def run_method(code, S, T, F, off, Q, A, root, fparams, max_iter, pos_err, ori_err):
    # pragma: no cover - compiled
    tol, otol, step, sens = fparams[0], fparams[1], fparams[2], fparams[3]
    if code == 0:
        return solve_dls(S, T, off, Q, A, root, tol, otol, max_iter, step * sens, pos_err,
                         ori_err)
    if code == 1:
        return solve_jacobian_transpose(S, T, off, Q, A, root, tol, otol, max_iter, step, sens,
                                        pos_err, ori_err)
    if code == 2:
        return solve_ccd(S, T, off, Q, A, root, tol, otol, max_iter, step, sens, pos_err,
                         ori_err)
    if code == 3:
        return solve_vector(S, T, off, Q, A, root, tol, otol, max_iter, step, sens, pos_err,
                            ori_err)
    return solve_fabrik(S, T, F, off, Q, A, root, tol, otol, max_iter, step, sens, pos_err,
                        ori_err)


@nb.njit(cache=True, _nrt=True)  # allocates; called from solve_packed, which does not
def solve_all(code, S, tf, ti, fi, off, Q, root, fparams, iparams, pos_err, ori_err, positions,
              on_limit):  # pragma: no cover - compiled
    """The whole of ``solve_ik`` after argument checks, in one call.

    iparams: ``max_iterations, nudges, restarts, seed``. Checks and projects the seed pose; a
    pose that already reaches the targets is reported as it is (0 iterations); else solves; if
    not converged, ``nudges`` times continues from the best pose so far moved by up to 0.25 rad
    per DOF (dls and the Jacobian transpose first run 10 CCD sweeps, which leave saddles), then
    ``restarts`` times from random poses inside the limits; keeps the best. ``on_limit (J,)``:
    1.0 where a moved joint ends on a limit. Returns ``(status, iterations, converged, joints on
    a limit, restarts used)``.
    """
    T = unpack_targets(tf, ti)
    J = Q.shape[0]
    E = pos_err.shape[0]
    F = unpack_tree(fi, J, E)
    status = check_pose(Q, root, off)
    if status < 0:
        return status, 0, False, 0, 0
    m = T.n_rows[0]
    buf = np.empty(10 * J + m + 12)
    A = buf[0:3 * J].reshape((J, 3))
    WQ = buf[3 * J:7 * J].reshape((J, 4))
    WP = buf[7 * J:10 * J].reshape((J, 3))
    ev = buf[10 * J:10 * J + m]
    work = buf[10 * J + m:]
    at_limit = np.zeros(J, np.bool_)
    init_state(S, Q, A, at_limit)
    max_iter, nudges, restarts = iparams[0], iparams[1], iparams[2]
    tol, otol = fparams[0], fparams[1]
    total = 0
    used = 0
    _, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    if conv:  # reached already: every method would stop before its first iteration
        report(S, T, WQ, WP, Q, A, fparams[4], pos_err, ori_err, positions, at_limit, work)
    else:
        it, conv = run_method(code, S, T, F, off, Q, A, root, fparams, max_iter, pos_err,
                              ori_err)
        total = it
        if not conv and nudges + restarts > 0:
            total, conv, used = attempts(code, S, T, F, off, Q, A, root, fparams, iparams,
                                         pos_err, ori_err, total)
        finish(S, T, off, Q, A, root, fparams[4], pos_err, ori_err, positions, at_limit)
    n_limit = 0
    for j in range(J):
        on_limit[j] = at_limit[j]
        n_limit += at_limit[j]
    return 0, total, conv, n_limit, used


@nb.njit(cache=True)
def attempts(code, S, T, F, off, Q, A, root, fparams, iparams, pos_err, ori_err, total):
    # pragma: no cover - compiled
    """``solve_all``'s nudges and random restarts after a first attempt short of the targets;
    leaves the best pose in ``Q, A, root``. Returns ``(iterations, converged, restarts)``."""
    J = Q.shape[0]
    E = pos_err.shape[0]
    max_iter, nudges, restarts, seed = iparams[0], iparams[1], iparams[2], iparams[3]
    tol, otol = fparams[0], fparams[1]
    conv = False
    used = 0
    np.random.seed(seed)
    Q0 = Q.copy()
    A0 = A.copy()
    root0 = root.copy()
    bQ = Q.copy()
    bA = A.copy()
    broot = root.copy()
    best = score(T, pos_err, ori_err, tol, otol)
    n = S.dof_joint.shape[0]
    delta = np.empty(n)
    work = np.empty(6)
    pe = np.empty(E)
    oe = np.empty(E)
    ccd_params = np.array([tol, otol, 1.0, 1.0])
    for a in range(nudges + restarts):
        if a < nudges:
            Q[:] = bQ
            A[:] = bA
            root[:] = broot
            for d in range(n):
                delta[d] = 0.5 * np.random.random() - 0.25
            perturb(S, off, Q, A, root, delta)
            if code == 0 or code == 1:
                it, conv = run_method(2, S, T, F, off, Q, A, root, ccd_params, 10, pe, oe)
                total += it
        else:
            used += 1
            Q[:] = Q0
            A[:] = A0
            root[:] = root0
            for j in range(J):
                if S.modes[j] != 0:
                    random_joint(j, S, Q, A, work)
            conv = False
        if not conv:
            it, conv = run_method(code, S, T, F, off, Q, A, root, fparams, max_iter, pe, oe)
            total += it
        sc = score(T, pe, oe, tol, otol)
        if conv or sc < best:
            best = sc
            bQ[:] = Q
            bA[:] = A
            broot[:] = root
        if conv:
            break
    Q[:] = bQ
    A[:] = bA
    root[:] = broot
    return total, conv, used


# ``_nrt=False``: it allocates nothing, so its arguments are unboxed without reference counts
# (cheaper to call from Python), and the views of them that it passes on (the named tuples
# ``Static`` and ``Targets``, 34 arrays) carry none either: no atomic increment and decrement
# of each of them where a function receives them (~1 µs a call each before).
@nb.njit(cache=True, _nrt=False)
def solve_packed(pi, pf, rotations, root_position, out):  # pragma: no cover - compiled
    """``solve_all`` on the buffers of ``_state.pack_problem`` (``pi``, ``pf``) and the
    per-call buffer ``out`` (``_state.Output``: its target values written, the results filled
    in here). ``rotations (J, 4)`` and ``root_position (3,)``: the start pose (only read).
    Five arguments: the cheapest call from Python. Returns ``solve_all``'s tuple."""
    code, S, ti, fi, off, fparams, iparams = unpack_problem(pi, pf)
    J = rotations.shape[0]
    E = S.eff_joint.shape[0]
    o = unpack_output(out, J, E)
    for j in range(J):
        for c in range(4):
            o.rotations[j, c] = rotations[j, c]
    for c in range(3):
        o.root_position[c] = root_position[c]
    return solve_all(code, S, o.tf, ti, fi, off, o.rotations, o.root_position, fparams,
                     iparams, o.position_errors, o.orientation_errors, o.positions, o.at_limit)
