"""Pole targets for the methods whose kernels have no pole task (vector, Jacobian transpose,
CCD, FABRIK): after the solve, each limb with a pole is swivelled about the axis from its pole
base (the first joint above the pole joint that is not a hinge: the shoulder of a wrist
target) to its effector until the pole joint (the elbow) lies in
the half-plane of the pole. The swivel leaves the effector's position where it is; an effector
with an orientation target keeps its world orientation (its own joint turns back), inside the
limits. The largest share of the swivel (1, 3/4, 1/2, 1/4) that keeps every target as well
met as the solve left it is applied, so a pole never costs a converged solve its convergence.
"""

from __future__ import annotations

import numpy as np

_SHARES = (1.0, 0.75, 0.5, 0.25)


def _task_errors(chain, WQ, WP, tlist):
    """``(positions (E, 3), position errors (E,), orientation errors (E,))`` (NaN: no such
    target), as ``IKResult`` reports them."""
    from ..rotations import quat_apply

    E = len(tlist)
    pos = np.empty((E, 3))
    pe = np.full(E, np.nan)
    oe = np.full(E, np.nan)
    for e, t in enumerate(tlist):
        j = int(chain.eff_joint[e])
        pos[e] = WP[j] + quat_apply(WQ[j], chain.eff_offset[e])
        if t.position is not None:
            pe[e] = np.linalg.norm(t.position - pos[e])
        if t.orientation is not None:
            c = abs(float(np.dot(t.orientation, WQ[j])))
            oe[e] = 2.0 * np.arccos(min(1.0, c))
    return pos, pe, oe


def swivel_to_poles(skeleton, chain, Q, root, translations, tlist, tolerance,
                    orientation_tolerance):
    """Turn each limb of ``tlist`` that has a pole toward it (see the module docstring).

    Q: ``(J, 4)`` local rotations, changed in place; root ``(3,)``; translations: ``(J, 3)`` or
    None. Returns ``(positions (E, 3), position errors (E,), orientation errors (E,))`` of the
    final pose.
    """
    from ..constraints import project_rotations
    from ..kinematics import forward_kinematics
    from ..rotations import quat_conjugate, quat_from_axis_angle, quat_multiply

    def world(q):
        return forward_kinematics(skeleton, q, root, translations)

    WQ, WP = world(Q)
    pos, pe, oe = _task_errors(chain, WQ, WP, tlist)
    for e, t in enumerate(tlist):
        if t.pole is None:
            continue
        m, b = chain.pole_joints(e, t.pole_joint)
        while b >= 0 and skeleton.kinds[b] == "hinge":  # a hinge cannot swivel: the joint above
            b = int(skeleton.parents[b])
        if b < 0 or not chain.moved[b]:
            continue
        u = pos[e] - WP[b]
        nu = np.linalg.norm(u)
        if nu < 1e-12 * chain.scale:
            continue
        u = u / nu
        v = WP[m] - WP[b]
        v = v - (v @ u) * u
        d = np.asarray(t.pole, float) - WP[b]
        d = d - (d @ u) * u
        if np.linalg.norm(v) < 1e-9 * chain.scale or np.linalg.norm(d) < 1e-12 * chain.scale:
            continue  # a straight limb has no bend to turn, a pole on the axis no side
        psi = float(np.arctan2(np.cross(v, d) @ u, v @ d))
        j = int(chain.eff_joint[e])
        keep = t.orientation is not None and j != b and chain.moved[j]
        # what the other targets may lose: nothing beyond the tolerance (or what is left now)
        pos_ok = np.fmax(pe, tolerance) * (1 + 1e-9)
        ori_ok = np.fmax(oe, orientation_tolerance) * (1 + 1e-9)
        pb = int(skeleton.parents[b])
        parent_b = WQ[pb] if pb >= 0 else np.array([1.0, 0.0, 0.0, 0.0])
        for share in _SHARES:
            r = quat_from_axis_angle(u, share * psi)
            q = Q.copy()
            q[b] = quat_multiply(quat_conjugate(parent_b), quat_multiply(r, WQ[b]))
            if keep:  # the effector's joint turns back to its world orientation
                wq2, _ = world(q)
                pj = int(skeleton.parents[j])
                q[j] = quat_multiply(quat_conjugate(wq2[pj]), WQ[j])
            projected = project_rotations(skeleton, q)[0]
            q[b] = projected[b]
            q[j] = projected[j]
            wq2, wp2 = world(q)
            p2, pe2, oe2 = _task_errors(chain, wq2, wp2, tlist)
            if np.all(~(pe2 > pos_ok)) and np.all(~(oe2 > ori_ok)):
                Q[:] = q
                WQ, WP, pos, pe, oe = wq2, wp2, p2, pe2, oe2
                break
    return pos, pe, oe
