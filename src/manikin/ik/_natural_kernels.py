"""Compiled loop of the natural whole-body solve (``ik/natural.py``).

It works on the same packed problem as the other solvers (``S``, ``T``, the state ``Q``, ``A``,
``root``; see ``_state``) and reuses their forward kinematics, task errors, Jacobian and
limit-respecting step. Per iteration, with ``W = diag(1 / stiffness)`` over the DOFs and a
posture step ``z`` (toward the reference coordinates and an upright root):

    Δ = z + W Jᵀ (J W Jᵀ + λ² I)⁻¹ (e − J z)

the weighted minimum-norm step that reaches the tasks (soft joints move first, stiff ones
little) plus the posture step projected into the null space of the tasks. ``λ² = μ (E + ε)``
follows the error as in ``solve_dls``; the posture step fades while the tasks are far from met
(``_POSTURE_ERROR``); a step is kept when it lowers the task error ``E``, or the posture cost
``P`` without raising ``E`` more than 0.1 %; otherwise it is retried with 10× the damping
(and a quarter of the posture step). DOFs pushed into a bound are dropped and the step
recomputed.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._kernels.fk import fk_single as fk
from ..constraints import clamp_angle, project_euler_motion, qaxis, qmul, qrot, wrap_angle
from ._state import (
    apply_step,
    check_pose,
    init_state,
    locked,
    project_joint,
    set_from_coords,
    unpack_static,
    unpack_targets,
)
from ._tasks import cap_step, converged, errors, finish, jacobian
from .dls import cholesky_solve

_SWIVEL_FRACTIONS = (1.0, 0.5, 0.0)
_NATURAL_POLE_BEND = math.radians(45.0)
_POSTURE_ERROR = 5e-5  # E₀: the posture step is scaled by E₀ / (E₀ + E), E = 0.5 |e|² (scaled
# rows: 1 % of the chain's length in one position): full once the tasks are nearly met, off
# while they are far (an unreachable target: the pure weighted least squares stretches to it)


@nb.njit(cache=True)
def posture_cost(S, A, WQ, ref, stiff, upright):  # pragma: no cover - compiled
    """``0.5 Σ k_d (a_d − ref_d)²`` over the DOFs with a reference, plus the root's tilt."""
    dof_joint, dof_type, dof_k = S.dof_joint, S.dof_type, S.dof_k
    c = 0.0
    for d in range(dof_joint.shape[0]):
        if dof_type[d] == 0 and not math.isnan(ref[d]):
            r = A[dof_joint[d], dof_k[d]] - ref[d]
            c += stiff[d] * r * r
    if upright > 0.0:
        t = tilt(WQ)
        c += upright * (t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    return 0.5 * c


@nb.njit(cache=True)
def tilt(WQ):  # pragma: no cover - compiled
    """World rotation vector taking the root's up axis (its local +Y) to the world's +Y."""
    w, x, y, z = WQ[0, 0], WQ[0, 1], WQ[0, 2], WQ[0, 3]
    # the root's local +Y in the world
    ux = 2.0 * (x * y - w * z)
    uy = 1.0 - 2.0 * (x * x + z * z)
    uz = 2.0 * (y * z + w * x)
    # axis u × Y = (-uz, 0, ux), angle acos(uy)
    ax, az = -uz, ux
    s = math.sqrt(ax * ax + az * az)
    ang = math.atan2(s, uy)
    if s < 1e-12:
        return (0.0, 0.0, 0.0)
    return (ang * ax / s, 0.0, ang * az / s)


@nb.njit(cache=True)
def posture_step(S, A, WQ, ref, gain, upright, active, z):  # pragma: no cover - compiled
    """``z``: each DOF's move toward its reference (a share ``gain`` of the way) and the root's
    turn toward upright (share ``upright``)."""
    dof_joint, dof_type, dof_k = S.dof_joint, S.dof_type, S.dof_k
    t = tilt(WQ) if upright > 0.0 else (0.0, 0.0, 0.0)
    for d in range(dof_joint.shape[0]):
        z[d] = 0.0
        if not active[d]:
            continue
        ty = dof_type[d]
        if ty == 0:
            if not math.isnan(ref[d]):
                z[d] = gain * (ref[d] - A[dof_joint[d], dof_k[d]])
        elif ty == 1 and dof_joint[d] == 0 and upright > 0.0:
            z[d] = upright * t[dof_k[d]]


@nb.njit(cache=True)
def task_span(S, T, first, last):  # pragma: no cover - compiled
    """The first and last row of the task Jacobian (``_tasks.jacobian``) each DOF can move:
    the rows of the effectors below its joint (their positions, their orientations unless the
    DOF translates) and of the poles below it; ``first[d] = -1`` where it moves none."""
    anc, eff_joint = S.anc, S.eff_joint
    for d in range(S.dof_joint.shape[0]):
        j = S.dof_joint[d]
        lo = 1 << 30
        hi = -1
        for e in range(eff_joint.shape[0]):
            if anc[j, eff_joint[e]]:
                if T.has_pos[e]:
                    lo = min(lo, T.row_pos[e])
                    hi = max(hi, T.row_pos[e] + 2)
                if T.has_ori[e] and S.dof_type[d] != 2:
                    lo = min(lo, T.row_ori[e])
                    hi = max(hi, T.row_ori[e] + 2)
            m = T.pole_joint[e]
            if m >= 0 and anc[j, m]:
                lo = min(lo, T.row_pole[e])
                hi = max(hi, T.row_pole[e] + 2)
        first[d] = lo if hi >= 0 else -1
        last[d] = hi


@nb.njit(cache=True)
def weighted_step(Jm, ev, z, winv, lam2, active, delta, M, y, r, JT, first, last, links):
    # pragma: no cover - compiled
    """``delta = z + W Jᵀ (J W Jᵀ + λ² I)⁻¹ (e − J z)`` over the active DOFs. ``J W Jᵀ`` is
    summed DOF by DOF over the rows each DOF moves (``first``, ``last``: ``task_span``; ``JT
    (n, m)``: scratch, the Jacobian's transpose), so the zero blocks of a tree's Jacobian (a
    leg's DOF and an arm's task) cost nothing; and where no active DOF moves rows on both
    sides of a row boundary (``links (m + 1,)``: scratch), the system splits there and each
    block is solved on its own (a placed pelvis leaves the legs, and the trunk with the arms
    and head, as separate systems)."""
    m, n = Jm.shape
    for a in range(m):
        r[a] = ev[a]
        links[a] = 0
        for b in range(a + 1):
            M[a, b] = 0.0
        for d in range(n):
            JT[d, a] = Jm[a, d]
    links[m] = 0
    for d in range(n):
        lo, hi = first[d], last[d]
        if not active[d] or lo < 0:
            continue
        links[lo + 1] += 1  # the rows from its first to its last are coupled
        links[hi + 1] -= 1
        col = JT[d]
        zd = z[d]
        w = winv[d]
        for a in range(lo, hi + 1):
            va = w * col[a]
            r[a] -= col[a] * zd
            Ma = M[a]
            for b in range(lo, a + 1):
                Ma[b] += va * col[b]
    start = 0
    coupled = 0
    for a in range(m):
        M[a, a] += lam2
        coupled += links[a + 1]
        if coupled == 0:  # no DOF moves both row a and row a + 1: a block ends at a
            cholesky_solve(M[start:a + 1, start:a + 1], r[start:a + 1], a + 1 - start,
                           y[start:a + 1])  # y = M⁻¹ r (M's lower triangle overwritten)
            start = a + 1
    for d in range(n):
        lo, hi = first[d], last[d]
        if not active[d]:
            delta[d] = 0.0
            continue
        s = 0.0
        col = JT[d]
        for a in range(lo, hi + 1):
            s += col[a] * y[a]
        delta[d] = z[d] + winv[d] * s


@nb.njit(cache=True, inline="always")
def drop_locked(S, A, active, delta):  # pragma: no cover - compiled
    """Deactivate each active DOF that ``delta`` pushes past a bound it sits on (``locked``);
    True if any was (the step is then recomputed without them). Shared loop of the damped
    least-squares solvers (``dls.solve_dls`` has the same one inline)."""
    again = False
    for d in range(delta.shape[0]):
        if active[d] and locked(d, S, A, delta[d]):
            active[d] = False
            again = True
    return again


@nb.njit(cache=True, inline="always")
def take(state, trial):  # pragma: no cover - compiled
    """Accept a trial step: ``state`` and ``trial`` are ``(Q, A, root, WQ, WP, errors, position
    errors, orientation errors)``; the trial's values are copied into the state's arrays."""
    state[0][:] = trial[0]
    state[1][:] = trial[1]
    state[2][:] = trial[2]
    state[3][:] = trial[3]
    state[4][:] = trial[4]
    state[5][:] = trial[5]
    state[6][:] = trial[6]
    state[7][:] = trial[7]


@nb.njit(cache=True)
def solve_natural(S, T, off, Q, A, root, tol, otol, max_iter, step, winv, ref, gain, upright,
                  pos_err, ori_err):  # pragma: no cover - compiled
    """The natural solve from the state ``Q``, ``A``, ``root`` (already projected by
    ``_state.init_state``). ``winv (n,)``: 1 / stiffness per DOF; ``ref (n,)``: reference
    coordinate per DOF (NaN: none); ``gain``: share of the way to the reference per iteration;
    ``upright``: the same for the root's tilt (0: none). Runs until the tasks are within
    tolerance and the posture has settled, or ``max_iter``. Returns ``(iterations, converged)``."""
    J = Q.shape[0]
    n = S.dof_joint.shape[0]
    m = T.n_rows[0]
    E_ = pos_err.shape[0]
    WQ = np.empty((J, 4))
    WP = np.empty((J, 3))
    WQ2 = np.empty((J, 4))
    WP2 = np.empty((J, 3))
    Q2 = np.empty((J, 4))
    A2 = np.empty((J, 3))
    root2 = np.empty(3)
    omega = np.empty((J, 3))
    ev = np.empty(m)
    ev2 = np.empty(m)
    pe2 = np.empty(E_)
    oe2 = np.empty(E_)
    Jm = np.empty((m, n))
    M = np.empty((m, m))
    y = np.empty(m)
    r = np.empty(m)
    JT = np.empty((n, m))
    first = np.empty(n, np.int64)
    last = np.empty(n, np.int64)
    task_span(S, T, first, last)
    links = np.empty(m + 1, np.int64)
    z = np.empty(n)
    delta = np.empty(n)
    work = np.empty(6)
    active = np.ones(n, np.bool_)
    stiff = np.empty(n)
    for d in range(n):
        stiff[d] = 1.0 / winv[d] if winv[d] > 0.0 else 0.0
    fk(S.parents, off, Q, root, WQ, WP)
    E = errors(S, T, WQ, WP, ev, pos_err, ori_err)
    P = posture_cost(S, A, WQ, ref, stiff, upright)
    mu = 1e-3
    it = 0
    conv = converged(T, pos_err, ori_err, tol, otol)
    fails = 0
    settle = 1e-3 * step
    stall = 0
    pscale = 1.0  # halved when a step fails, so that a posture step cannot block the tasks
    # a posture step may raise the task error by a hair: a hundredth of the tolerance in one
    # row (from a pose that meets its targets exactly, no step could lower the error)
    slack = 0.5 * (0.01 * tol / S.scale[0]) ** 2 + 1e-14
    while it < max_iter:
        it += 1
        jacobian(S, T, WQ, WP, A, Jm)
        lam2 = mu * (E + 1e-9)
        for d in range(n):
            active[d] = winv[d] > 0.0
        share = pscale * _POSTURE_ERROR / (_POSTURE_ERROR + E)
        for _ in range(3):
            posture_step(S, A, WQ, ref, gain * share, upright * share, active, z)
            weighted_step(Jm, ev, z, winv, lam2, active, delta, M, y, r, JT, first, last, links)
            if not drop_locked(S, A, active, delta):
                break
        big = cap_step(delta, step)
        Q2[:] = Q
        A2[:] = A
        root2[:] = root
        apply_step(S, WQ, Q2, A2, root2, delta, omega, work)
        fk(S.parents, off, Q2, root2, WQ2, WP2)
        E2 = errors(S, T, WQ2, WP2, ev2, pe2, oe2)
        P2 = posture_cost(S, A2, WQ2, ref, stiff, upright)
        # the tasks first: accept a step that lowers their error, or one that lowers the posture
        # cost without raising the task error by more than a hair
        if E2 < E or (P2 < P and E2 <= E * (1.0 + 1e-3) + slack):
            take((Q, A, root, WQ, WP, ev, pos_err, ori_err), (Q2, A2, root2, WQ2, WP2, ev2, pe2,
                                                              oe2))
            # out of reach, creeping along a flat valley: stop when the tasks stall
            stall = stall + 1 if (E - E2 < 1e-5 * E and E > _POSTURE_ERROR) else 0
            E = E2
            P = P2
            mu = max(mu * 0.3, 1e-6)
            pscale = min(1.0, 2.0 * pscale)
            conv = converged(T, pos_err, ori_err, tol, otol)
            fails = 0
            if (conv and big < settle) or stall >= 4:
                break
        else:
            mu *= 10.0
            pscale *= 0.25
            fails += 1
            if fails >= 8:
                break
    return it, conv


@nb.njit(cache=True)
def natural_all(sf, si, tf, ti, off, Q, A, root, fparams, iparams, winv, prior, limbs,
                limb_info, limb_dir, pins, pos_err, ori_err, positions, at_limit):
    # pragma: no cover - compiled
    """The natural solve after argument checks, in one call. ``fparams``: ``tolerance,
    orientation tolerance, step, posture gain, upright gain, limit margin, prior weight, heading
    threshold``; ``iparams``: ``max iterations, 1 to place the root`` and the placement's
    indices (``place_root``). The posture
    reference of each Euler DOF is its start value moved a share ``prior weight`` toward
    ``prior (n,)`` (NaN: the start value; inf: no posture term). Returns ``(status,
    iterations, converged)``; status < 0: a bad pose (as ``_state.check_pose``).

    Before the solve: the pins ``pins (P, 2)`` (target index, joint) take the start pose's
    world position and orientation of their joint; the root is placed (``place_root``); the
    two-bone limbs ``limbs (L, 3)`` (upper, middle, end joint) are solved toward their
    targets (``limb_info (L, 4)``: target index, 0 arm / 1 leg, 1 the target's pole / 2 a
    natural one, the trunk joint; ``limb_dir (L, 3)``: the natural elbow direction in the
    trunk's frame), after the posture reference is taken from the start pose."""
    S = unpack_static(sf, si)
    T = unpack_targets(tf, ti)
    status = check_pose(Q, root, off)
    if status < 0:
        return status, 0, False
    J = Q.shape[0]
    for j in range(J):
        nq = math.sqrt(Q[j, 0] ** 2 + Q[j, 1] ** 2 + Q[j, 2] ** 2 + Q[j, 3] ** 2)
        for c in range(4):
            Q[j, c] /= nq
    WQ = np.empty((J, 4))
    WP = np.empty((J, 3))
    if pins.shape[0]:
        fk(S.parents, off, Q, root, WQ, WP)
        for i in range(pins.shape[0]):
            e, j = pins[i, 0], pins[i, 1]
            for c in range(3):
                T.tpos[e, c] = WP[j, c]
            for c in range(4):
                T.tori[e, c] = WQ[j, c]
    if iparams[1]:
        place_root(S, T, off, Q, root, iparams, fparams[7], WQ, WP)
    L = limbs.shape[0]
    limb_targets = np.empty((L, 3))
    limb_poles = np.empty((L, 3))
    limb_use = np.empty(L)
    limb_turns = np.empty((L, 4))
    if L:
        fk(S.parents, off, Q, root, WQ, WP)
        limb_goals(T, Q, WQ, WP, limbs, limb_info, limb_dir, limb_targets, limb_poles,
                   limb_use, limb_turns)
    init_state(S, Q, A, at_limit)
    n = S.dof_joint.shape[0]
    ref = np.full(n, np.nan)
    w = fparams[6]
    for d in range(n):
        if S.dof_type[d] == 0:
            a = A[S.dof_joint[d], S.dof_k[d]]
            if math.isinf(prior[d]):
                continue  # no posture term on this DOF
            ref[d] = a if math.isnan(prior[d]) else a + w * (prior[d] - a)
    if L:
        limbs_first(S, off, Q, A, root, limbs, limb_targets, limb_poles, limb_use, limb_turns,
                    WQ, WP, np.empty(6))
    it, conv = solve_natural(S, T, off, Q, A, root, fparams[0], fparams[1], iparams[0],
                             fparams[2], winv, ref, fparams[3], fparams[4], pos_err, ori_err)
    finish(S, T, off, Q, A, root, fparams[5], pos_err, ori_err, positions, at_limit)
    return 0, it, conv


@nb.njit(cache=True)
def heading(w, x, y, z):  # pragma: no cover - compiled
    """Heading (radians about +Y) of the rotation's forward axis (its local +Z)."""
    f = qrot(w, x, y, z, 0.0, 0.0, 1.0)
    return math.atan2(f[0], f[2])


@nb.njit(cache=True)
def place_root(S, T, off, Q, root, iparams, threshold, WQ, WP):  # pragma: no cover
    """A starting place for a moving root. ``iparams[2:6]``: root target index (−1: none),
    head target index (−1: none), head joint, 1 if the root translates. On its own target if
    it has one; else, far from a head target (a cold start), turned to the head's heading
    (when more than ``threshold`` radians off) and moved under it (when more than 0.1 away)."""
    rt, ht, h, move = iparams[2], iparams[3], iparams[4], iparams[5]
    if rt >= 0:
        if T.has_ori[rt]:
            for c in range(4):
                Q[0, c] = T.tori[rt, c]
        if T.has_pos[rt] and move:
            for c in range(3):
                root[c] = T.tpos[rt, c]
        return
    if ht < 0 or not T.has_pos[ht]:
        return
    fk(S.parents, off, Q, root, WQ, WP)
    if T.has_ori[ht]:
        t = T.tori[ht]
        turn = heading(t[0], t[1], t[2], t[3]) - heading(WQ[h, 0], WQ[h, 1], WQ[h, 2], WQ[h, 3])
        turn = (turn + math.pi) % (2.0 * math.pi) - math.pi
        if abs(turn) > threshold:
            r = qaxis(0.0, 1.0, 0.0, turn)
            q = qmul(r[0], r[1], r[2], r[3], Q[0, 0], Q[0, 1], Q[0, 2], Q[0, 3])
            Q[0, 0], Q[0, 1], Q[0, 2], Q[0, 3] = q[0], q[1], q[2], q[3]
            fk(S.parents, off, Q, root, WQ, WP)
    gx = T.tpos[ht, 0] - WP[h, 0]
    gy = T.tpos[ht, 1] - WP[h, 1]
    gz = T.tpos[ht, 2] - WP[h, 2]
    if move and math.sqrt(gx * gx + gy * gy + gz * gz) > 0.1:
        root[0] += gx
        root[1] += gy
        root[2] += gz


@nb.njit(cache=True)
def limb_goals(T, Q, WQ, WP, limbs, info, direction, targets, poles, use_pole, turns):
    # pragma: no cover - compiled
    """Targets and poles of the two-bone limbs at the state ``WQ``, ``WP`` (``natural_all``):
    the target's pole, or a natural one: elbows along ``direction`` in the trunk's frame from
    the shoulder, knees toward where the foot points (its target orientation, else its own);
    ``turns (L, 4)``: the end joint's target orientation (NaN: none)."""
    for i in range(limbs.shape[0]):
        u, e = limbs[i, 0], limbs[i, 2]
        t, kind, strength, torso = info[i, 0], info[i, 1], info[i, 2], info[i, 3]
        for c in range(3):
            targets[i, c] = T.tpos[t, c]
        for c in range(4):  # a foot's orientation (a wrist's is left to the solve: ...)
            turns[i, c] = T.tori[t, c] if (T.has_ori[t] and kind == 1) else np.nan
        use_pole[i] = strength
        if strength == 1:
            for c in range(3):
                poles[i, c] = T.pole_pos[t, c]
            continue
        if kind == 0:
            v = qrot(WQ[torso, 0], WQ[torso, 1], WQ[torso, 2], WQ[torso, 3], direction[i, 0],
                     direction[i, 1], direction[i, 2])
        elif T.has_ori[t]:
            f = T.tori[t]
            v = qrot(f[0], f[1], f[2], f[3], 0.0, 0.0, 1.0)
        else:
            v = qrot(WQ[e, 0], WQ[e, 1], WQ[e, 2], WQ[e, 3], 0.0, 0.0, 1.0)
        for c in range(3):
            poles[i, c] = WP[u, c] + v[c]


# ---- analytic two-bone limbs (the start of the solve; ``ik/two_bone.py`` is the batched API) --

@nb.njit(cache=True)
def set_joint(j, S, Q, A, qw, qx, qy, qz, work):  # pragma: no cover - compiled
    """Set moved joint ``j``'s local rotation to ``q``, projected onto its limits."""
    rest = S.rest
    if S.modes[j] == 1:
        m = qmul(rest[j, 0], -rest[j, 1], -rest[j, 2], -rest[j, 3], qw, qx, qy, qz)
        n = S.n_axes[j]
        mm, _ = project_euler_motion(m[0], m[1], m[2], m[3], S.axes[j], n, S.lower[j], S.upper[j],
                                     work)
        for k in range(n):
            A[j, k] = work[k]
        set_from_coords(j, S, Q, A)
    else:
        Q[j, 0], Q[j, 1], Q[j, 2], Q[j, 3] = qw, qx, qy, qz
        project_joint(j, S, Q, A, work)


@nb.njit(cache=True)
def rotation_between(ax, ay, az, bx, by, bz):  # pragma: no cover - compiled
    """The smallest rotation taking unit ``a`` to unit ``b``."""
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    c = ax * bx + ay * by + az * bz
    if s < 1e-12:
        if c > 0.0:
            return (1.0, 0.0, 0.0, 0.0)
        # opposite: half a turn about any axis perpendicular to a
        px, py, pz = (0.0, -az, ay) if abs(ax) < 0.9 else (az, 0.0, -ax)
        n = math.sqrt(px * px + py * py + pz * pz)
        return (0.0, px / n, py / n, pz / n)
    return qaxis(cx / s, cy / s, cz / s, math.atan2(s, c))


@nb.njit(cache=True)
def two_bone(S, off, Q, A, WQ, WP, u, m, e, tgt, pole, use_pole, work):
    # pragma: no cover - compiled
    """Bend hinge ``m`` and turn joint ``u`` so that joint ``e`` reaches ``tgt`` (its middle
    joint toward ``pole`` when ``use_pole`` is 1; when it is 2, a natural pole, only a share
    ``min(1, bend / 45°)`` of the turn, so a straight limb does not spin as it starts to bend),
    inside the limits (the algorithm of
    ``ik/two_bone.py``). ``WQ``, ``WP``: forward kinematics of the state (stale afterwards).
    Returns the distance left from ``e`` to ``tgt``."""
    rest, axes, lower, upper = S.rest, S.axes, S.lower, S.upper
    nx, ny, nz = axes[m, 0, 0], axes[m, 0, 1], axes[m, 0, 2]
    rm = rest[m]
    au = qrot(rm[0], -rm[1], -rm[2], -rm[3], -off[m, 0], -off[m, 1], -off[m, 2])
    vx, vy, vz = off[e, 0], off[e, 1], off[e, 2]
    an = au[0] * nx + au[1] * ny + au[2] * nz
    vn = vx * nx + vy * ny + vz * nz
    upx, upy, upz = au[0] - an * nx, au[1] - an * ny, au[2] - an * nz
    vpx, vpy, vpz = vx - vn * nx, vy - vn * ny, vz - vn * nz
    B = upx * vpx + upy * vpy + upz * vpz
    cx, cy, cz = ny * vz - nz * vy, nz * vx - nx * vz, nx * vy - ny * vx
    C = au[0] * cx + au[1] * cy + au[2] * cz
    R = math.sqrt(B * B + C * C)
    phi = math.atan2(C, B)
    L1s = off[m, 0] ** 2 + off[m, 1] ** 2 + off[m, 2] ** 2
    L2s = vx * vx + vy * vy + vz * vz
    ax_, ay_, az_ = WP[u, 0], WP[u, 1], WP[u, 2]
    dx, dy, dz = tgt[0] - ax_, tgt[1] - ay_, tgt[2] - az_
    D = math.sqrt(dx * dx + dy * dy + dz * dz)
    ratio = (0.5 * (L1s + L2s - D * D) - an * vn) / max(R, 1e-300)
    ratio = max(-1.0, min(1.0, ratio))
    dl = math.acos(ratio)
    lo, hi = lower[m, 0], upper[m, 0]
    mid = 0.5 * (lo + hi) if (math.isfinite(lo) and math.isfinite(hi)) else 0.0
    cur = A[m, 0]
    best = 0.0
    best_cost = math.inf
    for c in (phi + dl, phi - dl):
        c = mid + wrap_angle(c - mid)
        cl = clamp_angle(c, lo, hi)
        cost = 1e3 * abs(wrap_angle(cl - c)) + abs(cl - cur)
        if cost < best_cost:
            best_cost = cost
            best = cl
    A[m, 0] = best
    set_from_coords(m, S, Q, A)
    # point the chain at the target
    pl = qrot(Q[m, 0], Q[m, 1], Q[m, 2], Q[m, 3], vx, vy, vz)
    plx, ply, plz = off[m, 0] + pl[0], off[m, 1] + pl[1], off[m, 2] + pl[2]
    wu = (WQ[u, 0], WQ[u, 1], WQ[u, 2], WQ[u, 3])
    now = qrot(wu[0], wu[1], wu[2], wu[3], plx, ply, plz)
    nn = math.sqrt(now[0] ** 2 + now[1] ** 2 + now[2] ** 2)
    if D < 1e-12 or nn < 1e-12:
        return D
    dx, dy, dz = dx / D, dy / D, dz / D
    r1 = rotation_between(now[0] / nn, now[1] / nn, now[2] / nn, dx, dy, dz)
    wu = qmul(r1[0], r1[1], r1[2], r1[3], wu[0], wu[1], wu[2], wu[3])
    psi = 0.0
    if use_pole > 0:
        # the side the middle joint bends to (along the hinge: defined for a straight limb too,
        # so the swivel is continuous as a limb straightens)
        sign = 1.0 if (best > 0.0 or (best == 0.0 and mid >= 0.0)) else -1.0
        f = qmul(wu[0], wu[1], wu[2], wu[3], rm[0], rm[1], rm[2], rm[3])
        nw = qrot(f[0], f[1], f[2], f[3], nx, ny, nz)
        kx = sign * (dy * nw[2] - dz * nw[1])
        ky = sign * (dz * nw[0] - dx * nw[2])
        kz = sign * (dx * nw[1] - dy * nw[0])
        px, py, pz = pole[0] - ax_, pole[1] - ay_, pole[2] - az_
        s = px * dx + py * dy + pz * dz
        px, py, pz = px - s * dx, py - s * dy, pz - s * dz
        if px * px + py * py + pz * pz > 1e-24:
            crx, cry, crz = ky * pz - kz * py, kz * px - kx * pz, kx * py - ky * px
            psi = math.atan2(dx * crx + dy * cry + dz * crz, kx * px + ky * py + kz * pz)
            if use_pole == 2:
                psi *= min(1.0, abs(best) / _NATURAL_POLE_BEND)
    p = S.parents[u]
    if p >= 0:
        pw, pxq, pyq, pzq = WQ[p, 0], WQ[p, 1], WQ[p, 2], WQ[p, 3]
    else:
        pw, pxq, pyq, pzq = 1.0, 0.0, 0.0, 0.0
    q0 = (Q[u, 0], Q[u, 1], Q[u, 2], Q[u, 3])
    a0 = (A[u, 0], A[u, 1], A[u, 2])
    best_err = math.inf
    best_f = 0.0
    for i in range(len(_SWIVEL_FRACTIONS)):
        frac = _SWIVEL_FRACTIONS[i] if use_pole > 0 else 0.0
        r = qaxis(dx, dy, dz, frac * psi)
        wf = qmul(r[0], r[1], r[2], r[3], wu[0], wu[1], wu[2], wu[3])
        loc = qmul(pw, -pxq, -pyq, -pzq, wf[0], wf[1], wf[2], wf[3])
        Q[u, 0], Q[u, 1], Q[u, 2], Q[u, 3] = q0[0], q0[1], q0[2], q0[3]
        A[u, 0], A[u, 1], A[u, 2] = a0[0], a0[1], a0[2]
        set_joint(u, S, Q, A, loc[0], loc[1], loc[2], loc[3], work)
        wup = qmul(pw, pxq, pyq, pzq, Q[u, 0], Q[u, 1], Q[u, 2], Q[u, 3])
        end = qrot(wup[0], wup[1], wup[2], wup[3], plx, ply, plz)
        ex, ey, ez = ax_ + end[0] - tgt[0], ay_ + end[1] - tgt[1], az_ + end[2] - tgt[2]
        err = math.sqrt(ex * ex + ey * ey + ez * ez)
        if err < best_err - 1e-9:
            best_err = err
            best_f = frac
        if err <= 1e-6 * math.sqrt(L1s) or use_pole == 0:
            return err
    # none reached: the best swivel share
    r = qaxis(dx, dy, dz, best_f * psi)
    wf = qmul(r[0], r[1], r[2], r[3], wu[0], wu[1], wu[2], wu[3])
    loc = qmul(pw, -pxq, -pyq, -pzq, wf[0], wf[1], wf[2], wf[3])
    set_joint(u, S, Q, A, loc[0], loc[1], loc[2], loc[3], work)
    return best_err


@nb.njit(cache=True)
def limbs_first(S, off, Q, A, root, limbs, targets, poles, use_pole, turns, WQ, WP, work):
    # pragma: no cover - compiled
    """Two-bone solve of each limb ``limbs[i] = (upper, middle, end)`` toward ``targets[i]``,
    in order (forward kinematics refreshed between limbs), then its end joint turned to the
    world rotation ``turns[i]`` (unless NaN), inside its limits."""
    for i in range(limbs.shape[0]):
        fk(S.parents, off, Q, root, WQ, WP)
        u, m, e = limbs[i, 0], limbs[i, 1], limbs[i, 2]
        two_bone(S, off, Q, A, WQ, WP, u, m, e, targets[i], poles[i], use_pole[i], work)
        t = turns[i]
        if math.isnan(t[0]) or S.modes[e] == 0:
            continue
        # the end's parent's world rotation after the two-bone turn (WQ is stale below u)
        p = S.parents[u]
        wu = qmul(WQ[p, 0], WQ[p, 1], WQ[p, 2], WQ[p, 3], Q[u, 0], Q[u, 1], Q[u, 2], Q[u, 3])
        wm = qmul(wu[0], wu[1], wu[2], wu[3], Q[m, 0], Q[m, 1], Q[m, 2], Q[m, 3])
        loc = qmul(wm[0], -wm[1], -wm[2], -wm[3], t[0], t[1], t[2], t[3])
        set_joint(e, S, Q, A, loc[0], loc[1], loc[2], loc[3], work)
