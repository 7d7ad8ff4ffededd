"""FABRIK, Forward And Backward Reaching Inverse Kinematics (Aristidou & Lasenby 2011), on
chains and trees, with joint limits: the FABRIK positions are mapped back to joint rotations
from the base out and every joint is projected on its limits (see ``solve_fabrik``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from .._kernels.quat import q_rotate
from ._state import dof_axis
from ._tasks import effector_pose, evaluate, settle
from .ccd import ccd_sweep, sweep_buffers, turn

DEFAULTS = {"max_iterations": 300, "step": 3.2, "sensitivity": 1.0, "nudges": 3}


class Tree(NamedTuple):
    """The FABRIK node tree: effector points are nodes ``J + e``; CSR lists of children and, per
    moved joint, of the nodes its rotation aims (the next node at a distance along each branch).
    """

    nodes: np.ndarray  # (K,) the joints on the effectors' paths, in topological order
    parent: np.ndarray  # (J + E,)
    child_start: np.ndarray  # (J + E + 1,)
    children: np.ndarray
    aim_start: np.ndarray  # (J + 1,)
    aims: np.ndarray


#: an empty tree (header zeros): what the other methods pass
NO_TREE = np.zeros(64, np.int64)


def pack_tree(chain):
    """The FABRIK node tree of a chain, packed for ``unpack_tree`` (cached)."""
    F = getattr(chain, "_fabrik", None)
    if F is not None:
        return F
    sk = chain.skeleton
    J = len(sk.names)
    E = len(chain.effectors)
    parents = sk.parents
    moved = chain.moved
    anc = chain.static.anc
    # joints on a path from a moved joint down to an effector's joint
    below_moved = anc.any(axis=0)
    above_eff = np.zeros(J, bool)
    for j in chain.eff_joint:
        k = int(j)
        while k >= 0:
            above_eff[k] = True
            k = int(parents[k])
    in_path = below_moved & above_eff
    nodes = np.flatnonzero(in_path).astype(np.int64)
    parent = np.full(J + E, -1, np.int64)
    for j in nodes:
        p = int(parents[j])
        parent[j] = p if p >= 0 and in_path[p] else -1
    for e, j in enumerate(chain.eff_joint):
        parent[J + e] = int(j)
    kids: list[list[int]] = [[] for _ in range(J + E)]
    for i in range(J + E):
        if parent[i] >= 0:
            kids[int(parent[i])].append(i)
    lengths = np.zeros(J + E)
    lengths[:J] = np.linalg.norm(sk.offsets, axis=1)
    lengths[J:] = np.linalg.norm(chain.eff_offset, axis=1)
    eps = 1e-9 * chain.scale

    def aims(i: int, near: bool = True) -> list[int]:
        """Descendant nodes (all, those at the joint's own position skipped)."""
        out = []
        for c in kids[i]:
            far = not near or lengths[c] > eps
            if far:
                out.append(c)
            out.extend(aims(c, near and not far))
        return out

    child_start = np.zeros(J + E + 1, np.int64)
    children = []
    for i in range(J + E):
        children.extend(kids[i])
        child_start[i + 1] = len(children)
    bt_start = np.zeros(J + 1, np.int64)
    bt = []
    for j in range(J):
        if moved[j]:
            bt.extend(aims(j))
        bt_start[j + 1] = len(bt)
    F = np.concatenate([np.array([len(nodes), len(children), len(bt)], np.int64), nodes, parent,
                        child_start, np.array(children, np.int64).reshape(-1), bt_start,
                        np.array(bt, np.int64).reshape(-1)]).astype(np.int64)
    chain._fabrik = F
    return F


@nb.njit(cache=True, _nrt=True)  # returns views: see _state.unpack_problem
def unpack_tree(fi, J, E):  # pragma: no cover - compiled
    """The ``Tree`` in ``fi`` (``pack_tree``; header: K, number of children, number of aims)."""
    K, C, B = fi[0], fi[1], fi[2]
    N = J + E
    o = 3
    nodes = fi[o:o + K]
    o += K
    parent = fi[o:o + N]
    o += N
    cs = fi[o:o + N + 1]
    o += N + 1
    ch = fi[o:o + C]
    o += C
    bs = fi[o:o + J + 1]
    o += J + 1
    bt = fi[o:o + B]
    return Tree(nodes, parent, cs, ch, bs, bt)


@nb.njit(cache=True)
def solve_fabrik(S, T, F, off, Q, A, root, tol, otol, max_iter, step, sensitivity, pos_err,
                 ori_err):  # pragma: no cover - compiled
    """FABRIK (Aristidou & Lasenby 2011) on chains and trees, with joint limits.

    ``F``: the ``Tree`` of the chain (``pack_tree``).

    Each iteration: a backward pass from the targets (sub-bases at the centroid of what their
    branches ask), a forward pass from the anchored base, then the positions are mapped back to
    rotations joint by joint from the base (each DOF turns by the angle that best aligns its
    branches with the FABRIK positions, plus the orientation error of the effectors below it),
    projecting every joint on its limits.
    """
    J = Q.shape[0]
    E = T.row_pos.shape[0]
    nodes, parent, cs, ch, bs, bt = F
    N = J + E
    WQ, WP, ev, col, work = sweep_buffers(J, T.n_rows[0])
    P = np.empty((N, 3))
    Pb = np.empty((N, 3))
    Pf = np.empty((N, 3))
    L = np.zeros(N)
    goal = np.zeros(N, np.bool_)
    pin = np.zeros(N, np.bool_)
    any_ori = False
    for e in range(E):
        if T.has_ori[e]:
            any_ori = True
    for e in range(E):
        goal[J + e] = T.has_pos[e] != 0
    for ii in range(nodes.shape[0] - 1, -1, -1):
        i = nodes[ii]
        for c in range(cs[i], cs[i + 1]):
            if goal[ch[c]]:
                goal[i] = True
    E0, conv = evaluate(S, T, off, Q, root, WQ, WP, ev, pos_err, ori_err, tol, otol)
    it = 0
    stall = 0
    n = S.dof_joint.shape[0]
    eps = 1e-9 * S.scale[0]
    while not conv and it < max_iter:
        it += 1
        # current node positions and bone lengths
        for ii in range(nodes.shape[0]):
            i = nodes[ii]
            P[i, 0], P[i, 1], P[i, 2] = WP[i, 0], WP[i, 1], WP[i, 2]
        for e in range(E):
            p = effector_pose(e, S, WQ, WP)
            P[J + e, 0], P[J + e, 1], P[J + e, 2] = p[0], p[1], p[2]
        for i in range(N):
            q = parent[i]
            if q >= 0:
                L[i] = math.sqrt((P[i, 0] - P[q, 0]) ** 2 + (P[i, 1] - P[q, 1]) ** 2
                                 + (P[i, 2] - P[q, 2]) ** 2)
        # backward: from the targets toward the base
        for e in range(E):
            i = J + e
            if T.has_pos[e]:
                Pb[i, 0], Pb[i, 1], Pb[i, 2] = T.tpos[e, 0], T.tpos[e, 1], T.tpos[e, 2]
            else:
                Pb[i, 0], Pb[i, 1], Pb[i, 2] = P[i, 0], P[i, 1], P[i, 2]
        # an effector with position and orientation targets also pins its joint
        for e in range(E):
            j = S.eff_joint[e]
            pin[j] = False
        for e in range(E):
            if T.has_pos[e] and T.has_ori[e] and L[J + e] >= eps:
                j = S.eff_joint[e]
                t = T.tori[e]
                o = S.eff_offset[e]
                v = q_rotate(t[0], t[1], t[2], t[3], o[0], o[1], o[2])
                pin[j] = True
                Pb[j, 0] = T.tpos[e, 0] - v[0]
                Pb[j, 1] = T.tpos[e, 1] - v[1]
                Pb[j, 2] = T.tpos[e, 2] - v[2]
        for ii in range(nodes.shape[0] - 1, -1, -1):
            i = nodes[ii]
            if pin[i]:
                continue
            cnt = 0
            ax = 0.0
            ay = 0.0
            az = 0.0
            for c0 in range(cs[i], cs[i + 1]):
                c = ch[c0]
                if not goal[c]:
                    continue
                dx, dy, dz = P[i, 0] - Pb[c, 0], P[i, 1] - Pb[c, 1], P[i, 2] - Pb[c, 2]
                nd = math.sqrt(dx * dx + dy * dy + dz * dz)
                if L[c] < eps or nd < eps:
                    ax += Pb[c, 0]
                    ay += Pb[c, 1]
                    az += Pb[c, 2]
                else:
                    k = L[c] / nd
                    ax += Pb[c, 0] + dx * k
                    ay += Pb[c, 1] + dy * k
                    az += Pb[c, 2] + dz * k
                cnt += 1
            if cnt:
                Pb[i, 0], Pb[i, 1], Pb[i, 2] = ax / cnt, ay / cnt, az / cnt
            else:
                Pb[i, 0], Pb[i, 1], Pb[i, 2] = P[i, 0], P[i, 1], P[i, 2]
        # forward: from the anchored base out
        for ii in range(nodes.shape[0]):
            i = nodes[ii]
            q = parent[i]
            if q < 0:
                Pf[i, 0], Pf[i, 1], Pf[i, 2] = P[i, 0], P[i, 1], P[i, 2]
            for c0 in range(cs[i], cs[i + 1]):
                c = ch[c0]
                if not goal[c]:
                    Pf[c, 0], Pf[c, 1], Pf[c, 2] = P[c, 0], P[c, 1], P[c, 2]
                    continue
                dx, dy, dz = Pb[c, 0] - Pf[i, 0], Pb[c, 1] - Pf[i, 1], Pb[c, 2] - Pf[i, 2]
                nd = math.sqrt(dx * dx + dy * dy + dz * dz)
                if L[c] < eps or nd < eps:
                    Pf[c, 0], Pf[c, 1], Pf[c, 2] = Pf[i, 0], Pf[i, 1], Pf[i, 2]
                else:
                    k = L[c] / nd
                    Pf[c, 0] = Pf[i, 0] + dx * k
                    Pf[c, 1] = Pf[i, 1] + dy * k
                    Pf[c, 2] = Pf[i, 2] + dz * k
        # map back to rotations, from the base out, projecting on the limits
        for d in range(n):
            j = S.dof_joint[d]
            if S.dof_type[d] == 2:
                continue
            w = dof_axis(d, S, WQ, A)
            k1 = 0.0
            k2 = 0.0
            k3 = 0.0
            for b0 in range(bs[j], bs[j + 1]):
                k = bt[b0]
                if not goal[k]:
                    continue
                if k >= J:
                    p = effector_pose(k - J, S, WQ, WP)
                    hx, hy, hz = p[0] - WP[j, 0], p[1] - WP[j, 1], p[2] - WP[j, 2]
                else:
                    hx, hy, hz = WP[k, 0] - WP[j, 0], WP[k, 1] - WP[j, 1], WP[k, 2] - WP[j, 2]
                dx, dy, dz = Pf[k, 0] - WP[j, 0], Pf[k, 1] - WP[j, 1], Pf[k, 2] - WP[j, 2]
                nh = math.sqrt(hx * hx + hy * hy + hz * hz)
                ndd = math.sqrt(dx * dx + dy * dy + dz * dz)
                if nh < eps or ndd < eps:
                    continue
                hx, hy, hz = hx / nh, hy / nh, hz / nh
                dx, dy, dz = dx / ndd, dy / ndd, dz / ndd
                k1 += (dx * w[0] + dy * w[1] + dz * w[2]) * (hx * w[0] + hy * w[1] + hz * w[2])
                k2 += dx * hx + dy * hy + dz * hz
                k3 += (w[0] * (hy * dz - hz * dy) + w[1] * (hz * dx - hx * dz)
                       + w[2] * (hx * dy - hy * dx))
            turn(d, S, off, Q, A, root, WQ, WP, k1, k2, k3, step, sensitivity, work)
        if any_ori:  # orientation targets: a Welman CCD pass after the FABRIK positions
            ccd_sweep(S, T, off, Q, A, root, WQ, WP, step, sensitivity, ev, col, work, pos_err,
                      ori_err)
        E0, conv, stall = settle(S, T, WQ, WP, ev, pos_err, ori_err, tol, otol, E0, stall)
        if stall >= 10:
            break
    return it, conv
