"""Planted feet: found on the capture, pinned on the target by analytic two-bone IK.

``detect_contacts`` marks the frames where a foot point (ankle, then toe) of the capture is
near its floor and slow. ``pin_limb`` holds the target's planted point still for each run of
contact frames (its mean place, moved only as the capture's own foot moves, scaled, at the
capture's scaled height above the floor in each frame, never below the target's own standing
height), fading the correction in and out over a few
frames, and bends the limb
to reach it: the knee (or elbow) angle from the triangle's law of cosines about its hinge
axis, then the thigh turned onto the line to the goal, the joint chains above re-solved inside
their limits and the foot (or hand) brought back to its wanted orientation.
"""

from __future__ import annotations

import numpy as np

from ..rotations import quat_apply, quat_conjugate, quat_multiply
from .chains import is_ancestor, quat_between, quat_exp_axis

#: contact thresholds for a leg of 0.85 m (scaled with the capture's leg length)
CONTACT_HEIGHT = 0.05  # metres above the point's standing height
CONTACT_SPEED = 0.40  # metres per second, horizontal
BLEND_SECONDS = 0.06  # ramp in and out of a pinned run


def _runs(mask: np.ndarray):
    """``[(start, stop)]`` of the runs of True in a 1-d bool array."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def detect_contacts(points, rest_heights, floor, up, dt, leg):
    """Contact frames of one foot.

    points: ``(T, k, 3)`` the foot's points (ankle first, then toe), metres, target world.
    rest_heights: their heights above the floor when standing. floor: the capture's floor.
    Returns ``(contact (T,) bool, which (T,) int)``: the index of the planted point (the
    ankle when both are down) or −1.
    """
    T, k = points.shape[:2]
    s = leg / 0.85
    h = points @ up - floor - np.asarray(rest_heights)[None, :]
    horiz = points - (points @ up)[..., None] * up
    if T > 1:
        v = np.linalg.norm(np.gradient(horiz, dt, axis=0), axis=-1)
    else:
        v = np.zeros((T, k))
    down = (h < CONTACT_HEIGHT * s) & (v < CONTACT_SPEED * s)
    shortest = max(3, int(round(0.03 / dt)))
    for q in range(k):
        for a, b in _runs(down[:, q]):
            if b - a < shortest:
                down[a:b, q] = False
    which = np.full(T, -1, np.int64)
    for q in range(k - 1, -1, -1):
        which[down[:, q]] = q
    return which >= 0, which


def _hinge_of(solver, B):
    ch = solver.chains[B]
    if len(ch.moving) == 1 and solver.sk.kinds[ch.moving[0]] == "hinge":
        return ch.moving[0]
    return None


def _bend(solver, knee_joint, F, h, k, a, goal, lo, hi):
    """Turn the lower segment about the knee so that |hip → ankle| = |hip → goal|; returns the
    new ankle positions ``(n, 3)``."""
    sk = solver.sk
    u, s = k - h, a - k
    if knee_joint is not None:
        W = solver.world(knee_joint, F)
        m = quat_apply(W, sk.axes[knee_joint, 0])
    else:
        m = np.cross(u, s)
        n = np.linalg.norm(m, axis=-1, keepdims=True)
        m = np.where(n > 1e-9, m / np.maximum(n, 1e-300), np.array([1.0, 0.0, 0.0]))
    D2 = np.sum((goal - h) ** 2, -1)
    K = 0.5 * (D2 - np.sum(u * u, -1) - np.sum(s * s, -1))
    ms = np.sum(m * s, -1)
    A = np.sum(u * m, -1) * ms
    Bc = np.sum(u * (s - ms[:, None] * m), -1)
    C = np.sum(u * np.cross(m, s), -1)
    R = np.hypot(Bc, C)
    x = np.clip((K - A) / np.maximum(R, 1e-12), -1.0, 1.0)
    base = np.arctan2(C, Bc)
    d = np.arccos(x)
    r1 = (base + d + np.pi) % (2 * np.pi) - np.pi
    r2 = (base - d + np.pi) % (2 * np.pi) - np.pi
    delta = np.where(np.abs(r1) < np.abs(r2), r1, r2)
    if knee_joint is not None:
        rest = sk.rest_rotations[knee_joint]
        axis = sk.axes[knee_joint, 0]
        mot = quat_multiply(quat_conjugate(rest), solver.L[F, knee_joint])
        cur = 2.0 * np.arctan2(mot[:, 1:] @ axis, mot[:, 0])
        new = np.clip(cur + delta, lo, hi)
        delta = new - cur
        solver.L[F, knee_joint] = quat_multiply(rest, quat_exp_axis(axis, new))
    else:
        Bk = solver.knee_body
        Wk = solver.world(Bk, F)
        rot = np.concatenate([np.cos(0.5 * delta)[:, None], np.sin(0.5 * delta)[:, None] * m],
                             -1)
        Wp = solver.world(int(sk.parents[Bk]), F)
        solver.L[F, Bk] = quat_multiply(quat_conjugate(Wp), quat_multiply(rot, Wk))
    rot = np.concatenate([np.cos(0.5 * delta)[:, None], np.sin(0.5 * delta)[:, None] * m], -1)
    return k + quat_apply(rot, s)


def pin_limb(solver, trig, side, kind, pts, contact, which, wr, wp, root, rh_t, floor_t,
             ratio, P, roles_s, floor_s, rh_s, up):
    """Pin a foot on its contact runs (``kind="foot"``) or a wrist at the capture's world
    position in every frame (``kind="hand"``); returns the updated ``(wr, wp)`` (root at 0)."""
    from ..kinematics import forward_kinematics
    from .solve import _point_positions

    sk = solver.sk
    T = wp.shape[0]
    names = ("hip", "knee", "ankle") if kind == "foot" else ("shoulder", "elbow", "wrist")
    p_top, p_mid, p_end = (trig.points[f"{side}_{n}"] for n in names)
    B_upper = solver.by_role.get(f"{side}_{names[1]}")
    B_lower = solver.by_role.get(f"{side}_{names[2]}")
    if B_upper is None or B_lower is None:
        return wr, wp
    X_end = _point_positions(wr, wp, p_end) + root
    if kind == "foot":
        w = np.zeros(T)
        goal = X_end.copy()
        ramp = max(1, int(round(BLEND_SECONDS / solver.dt)))
        pin_at = np.zeros((T, 3))
        for q, role in enumerate(pts):
            point = trig.points[role]
            Xq = _point_positions(wr, wp, point) + root
            hq = P[:, roles_s[role]] @ up - floor_s - rh_s[role]
            E = rh_t[role] + ratio * np.maximum(hq, 0.0)
            S = ratio * P[:, roles_s[role]]
            Sh = S - (S @ up)[:, None] * up  # the capture's own (scaled) foot drift
            for a, b in _runs(which == q):
                Y = (Xq[a:b] - Sh[a:b]).mean(axis=0) + Sh[a:b]
                Y = Y - (Y @ up)[:, None] * up + E[a:b, None] * up  # at the expected height
                pin_at[a:b] = Y - Xq[a:b]
                w[a:b] = 1.0
                for r in range(1, ramp + 1):  # fade the run's first and last correction out
                    f = 1.0 - r / (ramp + 1)
                    for i, edge in ((a - r, a), (b - 1 + r, b - 1)):
                        if 0 <= i < T and which[i] == -1 and w[i] < f:
                            w[i] = f
                            pin_at[i] = pin_at[edge]
        goal = X_end + w[:, None] * pin_at
        F = np.flatnonzero(w > 0)
    else:
        goal = P[:, roles_s[f"{side}_wrist"]]
        F = np.arange(T)
    if F.size == 0:
        return wr, wp
    knee = _hinge_of(solver, B_lower)
    solver.knee_body = B_lower
    lo = hi = None
    if knee is not None:
        lo, hi = sk.lower[knee, 0], sk.upper[knee, 0]
        if not solver.limits:
            lo, hi = -np.inf, np.inf
    below = sorted(B for B, ch in solver.chains.items()
                   if B != B_lower and is_ancestor(sk.parents, B_lower, B))
    g = goal[F] - root[F]
    for _ in range(2):
        h = _point_positions(wr[F], wp[F], p_top)
        k = _point_positions(wr[F], wp[F], p_mid)
        a = _point_positions(wr[F], wp[F], p_end)
        a_new = _bend(solver, knee, F, h, k, a, g, lo, hi)
        turn = quat_between(a_new - h, g - h)
        W_up = solver.world(B_upper, F)
        solver.solve(B_upper, quat_multiply(turn, W_up), F)
        for B in below:
            solver.solve(B, solver.wanted[B][F], F)
        wrF, wpF = forward_kinematics(sk, solver.L[F], np.zeros(3))
        wr[F], wp[F] = wrF, wpF
    return wr, wp
