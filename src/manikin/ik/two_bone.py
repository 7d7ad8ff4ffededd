"""Analytic two-bone IK: a hip-knee-ankle or shoulder-elbow-wrist chain put on a target in
closed form, batched over frames.

The chain is ``upper -> middle -> end`` (``end``'s parent is the middle joint, a hinge; the
middle joint's parent is the upper joint, any rotating joint). For each frame:

1. the hinge angle that makes the upper-to-end distance equal to the upper-to-target distance
   (law of cosines, exact for offsets off the bending plane), of the two solutions the one inside
   the hinge's range nearest the current angle, clamped to the range when neither is;
2. the smallest rotation of the upper joint that points the chain at the target;
3. the swivel about the upper-to-target axis that turns the middle joint toward ``pole``
   (without a pole the current bend plane is kept);
4. both joints projected onto their limits (``manikin.constraints``); where the limits forbid the
   full swivel, the largest of 3/4, 1/2, 1/4 or none of it that still reaches the target is
   used; with ``end_orientation`` the end joint's local rotation is set so that its world
   rotation is the one given, then projected too.

A target out of reach gives the straightest (or most bent) chain inside the limits pointing at
it, with ``reached`` False. Convention: wxyz quaternions, world positions in the figure's units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constraints import project_rotations
from ..errors import ManikinError, ShapeError
from ..kinematics import forward_kinematics
from ..rotations import quat_apply, quat_from_axis_angle, quat_inverse, quat_multiply

_SWIVEL_FRACTIONS = (1.0, 0.75, 0.5, 0.25, 0.0)


@dataclass(frozen=True, eq=False)
class TwoBoneResult:
    """The outcome of ``two_bone_ik``.

    rotations: ``(..., J, 4)`` local rotations, the input's with the upper, middle (and, with
        ``end_orientation``, end) joints replaced.
    reached: ``(...,)`` bool, the end joint is within ``tolerance`` of its target.
    error: ``(...,)`` distance from the end joint to its target (figure units).
    joints: ``(upper, middle, end)`` names.
    """

    rotations: np.ndarray
    reached: np.ndarray
    error: np.ndarray
    joints: tuple[str, str, str]


def limb_joints(skeleton, end: str) -> tuple[int, int, int]:
    """``(upper, middle, end)`` indices of the two-bone chain ending at joint ``end``; the middle
    joint must be a one-axis hinge."""
    e = skeleton.index(end)
    m = int(skeleton.parents[e])
    u = int(skeleton.parents[m]) if m >= 0 else -1
    if m < 0 or u < 0:
        raise ManikinError(f"two_bone_ik: {end!r} needs a parent and a grandparent joint")
    if skeleton.kinds[m] != "hinge":
        raise ManikinError(f"two_bone_ik: the middle joint {skeleton.names[m]!r} of {end!r} is a "
                           f"{skeleton.kinds[m]} joint, not a hinge")
    return u, m, e


def _points(value, batch, name: str) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError(f"{name}: expected a numeric array of shape (..., 3)") from None
    if a.shape[-1:] != (3,):
        raise ShapeError(f"{name}: expected (..., 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: values must be finite")
    try:
        return np.broadcast_to(a, batch + (3,))
    except ValueError:
        raise ShapeError(f"{name}: shape {a.shape} does not match the batch {batch}") from None


def _unit(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, 1e-300), n[..., 0]


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation ``(..., 4)`` taking unit vectors ``a`` to ``b``."""
    c = np.sum(a * b, axis=-1)
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=-1)
    # opposite vectors: any axis perpendicular to a
    alt = np.cross(a, np.array([1.0, 0.0, 0.0]))
    alt2 = np.cross(a, np.array([0.0, 1.0, 0.0]))
    alt = np.where((np.linalg.norm(alt, axis=-1) > 1e-6)[..., None], alt, alt2)
    axis = np.where((s > 1e-12)[..., None], axis, alt)
    return quat_from_axis_angle(_unit(axis)[0], np.arctan2(s, c))


def two_bone_ik(skeleton, rotations, root_positions, end: str, target, pole=None, *,
                end_orientation=None, tolerance: float = 1e-6) -> TwoBoneResult:
    """Put joint ``end`` on ``target`` by turning its grandparent and bending its parent.

    rotations: ``(..., J, 4)`` local rotations; root_positions: ``(..., 3)``.
    end: the end joint (``"l_talocrural"``: hip-knee-ankle; ``"l_radiocarpal"``: shoulder-elbow-
        wrist). Its parent must be a hinge.
    target: ``(..., 3)`` world position for ``end``.
    pole: ``(..., 3)`` world point the middle joint (knee, elbow) should point to, or ``None``
        (keep the current bend plane; from a straight rest pose that bends knees forward and
        elbows backward, along their hinges).
    end_orientation: ``(..., 4)`` world rotation for the end joint (a planted foot), or ``None``
        (the end joint keeps its local rotation).
    tolerance: distance under which ``reached`` is True.
    """
    u, m, e = limb_joints(skeleton, end)
    Q = np.array(rotations, dtype=np.float64)
    J = len(skeleton.names)
    if Q.ndim < 2 or Q.shape[-2:] != (J, 4):
        raise ShapeError(f"rotations: expected (..., {J}, 4), got {Q.shape}")
    batch = Q.shape[:-2]
    root = _points(root_positions, batch, "root_positions")
    tgt = _points(target, batch, "target")
    pol = None if pole is None else _points(pole, batch, "pole")
    WQ, WP = forward_kinematics(skeleton, Q, root)
    off = skeleton.offsets
    rest_m = skeleton.rest_rotations[m]
    axis_m = skeleton.axes[m, 0]
    lo, hi = float(skeleton.lower[m, 0]), float(skeleton.upper[m, 0])
    # 1. hinge angle: u_dir . (rest R(n, θ) v) in the upper joint's frame
    a_u = np.asarray(quat_apply(quat_inverse(rest_m), -off[m]))  # middle -> upper, hinge frame
    v = off[e]
    n = axis_m
    A0 = float(a_u @ n) * float(v @ n)
    u_perp = a_u - float(a_u @ n) * n
    v_perp = v - float(v @ n) * n
    B = float(u_perp @ v_perp)
    C = float(a_u @ np.cross(n, v))
    R = float(np.hypot(B, C))
    phi = float(np.arctan2(C, B))
    L1, L2 = float(np.linalg.norm(off[m])), float(np.linalg.norm(v))
    D = np.linalg.norm(tgt - WP[..., u, :], axis=-1)
    want = 0.5 * (L1 * L1 + L2 * L2 - D * D) - A0
    ratio = np.clip(want / max(R, 1e-300), -1.0, 1.0)
    delta = np.arccos(ratio)
    motion_m = quat_multiply(quat_inverse(rest_m), Q[..., m, :])
    current = 2.0 * np.arctan2(np.sum(motion_m[..., 1:] * n, axis=-1), motion_m[..., 0])
    cands = np.stack([phi + delta, phi - delta], axis=-1)
    # wrap each candidate to the period nearest the range's middle
    mid = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else 0.0
    cands = mid + np.mod(cands - mid + np.pi, 2 * np.pi) - np.pi
    clamped = np.clip(cands, lo, hi)
    miss = np.abs(clamped - cands)
    cost = miss * 1e3 + np.abs(clamped - current[..., None])
    pick = np.argmin(cost, axis=-1)
    theta = np.take_along_axis(clamped, pick[..., None], axis=-1)[..., 0]
    Qm = quat_multiply(rest_m, quat_from_axis_angle(n, theta))
    Q[..., m, :] = Qm
    # 2. point the chain at the target
    Wu = WQ[..., u, :]
    a = WP[..., u, :]
    p_local = off[m] + quat_apply(Qm, v)
    d, _ = _unit(tgt - a)
    now, _ = _unit(quat_apply(Wu, p_local))
    Wu = quat_multiply(_rotation_between(now, d), Wu)
    # 3. swivel toward the pole
    psi = np.zeros(batch)
    if pol is not None:
        k = quat_apply(Wu, off[m])
        k = k - np.sum(k * d, axis=-1, keepdims=True) * d
        # a straight chain: the direction the middle joint moves when it bends
        sign = np.sign(theta) + (theta == 0) * (np.sign(mid) + (mid == 0))
        n_w = quat_apply(quat_multiply(Wu, rest_m), n)
        f = sign[..., None] * np.cross(d, n_w)
        k = np.where((np.linalg.norm(k, axis=-1) > 1e-3 * L1)[..., None], k, f)
        pp = pol - a
        pp = pp - np.sum(pp * d, axis=-1, keepdims=True) * d
        psi = np.arctan2(np.sum(d * np.cross(k, pp), axis=-1), np.sum(k * pp, axis=-1))
        psi = np.where(np.linalg.norm(pp, axis=-1) > 1e-12, psi, 0.0)
    p = int(skeleton.parents[u])
    Wp = WQ[..., p, :] if p >= 0 else np.broadcast_to([1.0, 0.0, 0.0, 0.0], batch + (4,))
    eo = None
    if end_orientation is not None:
        eo = np.asarray(end_orientation, dtype=np.float64)
        if eo.shape[-1:] != (4,) or not np.all(np.isfinite(eo)):
            raise ShapeError(f"end_orientation: expected finite (..., 4), got {eo.shape}")
        eo = np.broadcast_to(eo, batch + (4,))
    # 4. limits (only the joints changed here): where the limits forbid the full swivel, the
    # largest part of it that still reaches the target
    best_Q = best_err = None
    for frac in (_SWIVEL_FRACTIONS if pol is not None else (0.0,)):
        Wf = quat_multiply(quat_from_axis_angle(d, frac * psi), Wu)
        Qf = Q.copy()
        Qf[..., u, :] = quat_multiply(quat_inverse(Wp), Wf)
        if eo is not None:
            Qf[..., e, :] = quat_multiply(quat_inverse(quat_multiply(Wf, Qm)), eo)
        P, _ = project_rotations(skeleton, Qf)
        for j in (u, m, e):
            Qf[..., j, :] = P[..., j, :]
        _, WP2 = forward_kinematics(skeleton, Qf, root)
        err = np.linalg.norm(WP2[..., e, :] - tgt, axis=-1)
        if best_Q is None:
            best_Q, best_err = Qf, err
        else:
            better = (best_err > tolerance) & (err < best_err - 1e-12)
            best_Q = np.where(better[..., None, None], Qf, best_Q)
            best_err = np.where(better, err, best_err)
        if np.all(best_err <= tolerance):
            break
    Q, err = best_Q, best_err
    names = skeleton.names
    return TwoBoneResult(rotations=Q, reached=err <= tolerance, error=err,
                         joints=(names[u], names[m], names[e]))
