"""Degrees of freedom of one joint as the studio shows them: angles <-> local rotations, limits.

A joint's local rotation is ``rest * R(a_0, angle_0) * R(a_1, angle_1) * ...`` (intrinsic, in the
order of the skeleton's ``axes``; see ``manikin.skeleton``). The studio keeps these angles next to
each pose so that a slider never jumps to another Euler branch; rotations that arrive from
elsewhere (the gizmo, a clip, a saved project) are decomposed into the angles closest to the
previous ones.

Pure functions over one joint; radians throughout (degrees only in the panel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..rotations.quaternion import (
    quat_from_axis_angle,
    quat_inverse,
    quat_multiply,
    quat_normalize,
    rotvec_from_quat,
)
from ..skeleton import Skeleton, cached

_LETTERS = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}


@dataclass(frozen=True)
class Dof:
    """One rotational degree of freedom: ``label`` (e.g. ``"X"``), ``axis (3,)``, limits."""

    index: int
    label: str
    axis: tuple[float, float, float]
    lower: float
    upper: float


def joint_dofs(skeleton: Skeleton, j: int) -> tuple[Dof, ...]:
    """The rotational DOF of joint ``j`` in the order the angles compose (made once per
    skeleton: a whole-pose decomposition asks for every joint's at each live update)."""
    return cached(skeleton, "studio.posing.dofs",
                  lambda: tuple(_joint_dofs(skeleton, k) for k in range(len(skeleton.names))))[j]


def _joint_dofs(skeleton: Skeleton, j: int) -> tuple[Dof, ...]:
    n = int(skeleton.n_axes[j])
    if skeleton.kinds[j] in ("fixed", "prismatic"):
        return ()
    out = []
    for k in range(n):
        axis = tuple(float(x) for x in skeleton.axes[j, k])
        label = _LETTERS.get(axis, f"axis{k}")
        out.append(Dof(k, label, axis, float(skeleton.lower[j, k]), float(skeleton.upper[j, k])))
    return tuple(out)


def rotation_from_angles(skeleton: Skeleton, j: int, angles) -> np.ndarray:
    """Local wxyz rotation ``(4,)`` of joint ``j`` for its DOF ``angles`` (radians)."""
    q = np.asarray(skeleton.rest_rotations[j], dtype=np.float64)
    for dof in joint_dofs(skeleton, j):
        q = quat_multiply(q, quat_from_axis_angle(np.array(dof.axis), float(angles[dof.index])))
    return quat_normalize(q)


def clamp_angles(skeleton: Skeleton, j: int, angles) -> np.ndarray:
    """``angles (3,)`` with each DOF clipped to the joint's per-axis limits."""
    a = np.array(angles, dtype=np.float64)
    n = int(skeleton.n_axes[j])
    if n:
        a[:n] = np.clip(a[:n], skeleton.lower[j, :n], skeleton.upper[j, :n])
    a[n:] = 0.0
    return a


def _closest_turn(angle: float, previous: float) -> float:
    """``angle + 2πk`` closest to ``previous``."""
    return angle + 2.0 * math.pi * round((previous - angle) / (2.0 * math.pi))


def wrap_angles(skeleton: Skeleton, joints, angles) -> np.ndarray:
    """``angles (n, 3)`` of ``joints (n,)`` wrapped into [-π, π] (the sliders' span) for DOFs
    without limits (a BVH's Hips); the rotation is the same. Limited DOFs keep the turn nearest
    their previous angle, so that clamping to the limits stays on the near side."""
    a = np.array(angles, dtype=np.float64)
    joints = np.asarray(joints, dtype=np.int64)
    lo = np.asarray(skeleton.lower, dtype=np.float64)[joints]
    hi = np.asarray(skeleton.upper, dtype=np.float64)[joints]
    wide = np.isfinite(lo) | np.isfinite(hi)
    wrapped = (a + math.pi) % (2.0 * math.pi) - math.pi
    wrapped = np.where(np.isclose(wrapped, -math.pi) & (a > 0), math.pi, wrapped)
    return np.where(wide, a, wrapped)


def angles_from_rotation(skeleton: Skeleton, j: int, rotation, previous=None) -> np.ndarray:
    """DOF angles ``(3,)`` of joint ``j`` whose rotation is closest to ``rotation (4,)``.

    Exact for ball joints (any rotation has Euler angles); for hinge and universal joints the
    motion is projected onto the joint's axes (the off-axis part is dropped). Among equivalent
    solutions the one nearest ``previous`` (angles, default zeros) is returned.
    """
    from ..rotations.euler import euler_from_quat

    dofs = joint_dofs(skeleton, j)
    prev = np.zeros(3) if previous is None else np.asarray(previous, dtype=np.float64)
    out = np.zeros(3)
    if not dofs:
        return out
    motion = quat_multiply(quat_inverse(skeleton.rest_rotations[j]), np.asarray(rotation, float))
    motion = quat_normalize(motion)
    if len(dofs) == 1:
        axis = np.array(dofs[0].axis)
        angle = 2.0 * math.atan2(float(np.dot(motion[1:], axis)), float(motion[0]))
        out[0] = _closest_turn(angle, prev[0])
        return wrap_angles(skeleton, [j], out[None])[0]
    letters = "".join(d.label for d in dofs)
    if len(letters) != len(dofs):  # cannot happen: multi-axis joints use axis letters
        raise ValueError(f"joint {skeleton.names[j]!r}: axes {letters!r} are not axis letters")
    seq = letters if len(dofs) == 3 else letters + ({"X", "Y", "Z"} - set(letters)).pop()
    a = euler_from_quat(motion, seq)
    candidates = [a]
    if len(dofs) == 3:  # Tait-Bryan: the other branch (a + π, π - b, c + π)
        candidates.append(np.array([a[0] + math.pi, math.pi - a[1], a[2] + math.pi]))
    best, best_cost = None, math.inf
    for c in candidates:
        c = np.array([_closest_turn(float(c[k]), prev[k]) for k in range(3)])
        c[len(dofs):] = 0.0
        cost = float(np.sum((c - prev) ** 2))
        if cost < best_cost:
            best, best_cost = c, cost
    return wrap_angles(skeleton, [j], best[None])[0]


def _turn_between(a, b) -> np.ndarray:
    """Rotation vector ``(3,)`` (radians) of ``inverse(a) * b``: the turn from ``a`` to ``b``
    in ``a``'s frame, the short way."""
    return rotvec_from_quat(quat_multiply(quat_inverse(a), b))


def _local_angles(skeleton: Skeleton, j: int, rotation, start, iterations: int = 12,
                  damping: float = 0.1) -> np.ndarray:
    """Angles moved continuously from ``start`` toward ``rotation`` inside the per-axis
    limits: damped least squares on the joint's own angle -> rotation map, so near a gimbal
    lock the angles do not leap (an Euler decomposition there swings two angles by up to π)."""
    n = len(joint_dofs(skeleton, j))
    lo = np.asarray(skeleton.lower[j, :n], dtype=np.float64)
    hi = np.asarray(skeleton.upper[j, :n], dtype=np.float64)
    a = np.array(start, dtype=np.float64)
    h = 1e-6
    for _ in range(iterations):
        q = rotation_from_angles(skeleton, j, a)
        e = _turn_between(q, rotation)
        if float(np.linalg.norm(e)) < 1e-10:
            break
        jac = np.empty((3, n))
        for k in range(n):
            b = a.copy()
            b[k] += h
            jac[:, k] = _turn_between(q, rotation_from_angles(skeleton, j, b)) / h
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(3), e)
        a[:n] = np.clip(a[:n] + step, lo, hi)
    return a


def angles_toward(skeleton: Skeleton, j: int, rotation, previous, limits: bool = True):
    """DOF angles ``(3,)`` that turn joint ``j`` as close to the local ``rotation (4,)`` as its
    per-axis limits allow, continuing from the ``previous`` angles (the gizmo's and a joint
    drag's update). Without ``limits`` it is the exact decomposition. With them, the exact
    decomposition clipped to the limits and a continuous solve from ``previous`` are both
    tried and the one nearest the rotation asked for (then nearest the previous rotation)
    wins: near a gimbal lock the clipped decomposition can land far from both, which showed
    as a shoulder jumping to its limits and back on one update."""
    exact = angles_from_rotation(skeleton, j, rotation, previous)
    if not limits or len(joint_dofs(skeleton, j)) < 2:
        return clamp_angles(skeleton, j, exact) if limits else exact
    q = np.asarray(rotation, dtype=np.float64)
    q_prev = rotation_from_angles(skeleton, j, previous)

    def cost(a):
        r = rotation_from_angles(skeleton, j, a)
        return (float(np.linalg.norm(_turn_between(r, q))) +
                0.5 * float(np.linalg.norm(_turn_between(r, q_prev))))

    clipped = clamp_angles(skeleton, j, exact)
    local = _local_angles(skeleton, j, q, clamp_angles(skeleton, j, previous))
    return clipped if cost(clipped) <= cost(local) + 1e-12 else local


def all_angles(skeleton: Skeleton, rotations, previous=None) -> np.ndarray:
    """DOF angles ``(J, 3)`` of a whole pose's local ``rotations (J, 4)``."""
    J = len(skeleton.names)
    prev = np.zeros((J, 3)) if previous is None else np.asarray(previous, dtype=np.float64)
    return angles_from_rotations(skeleton, np.arange(J), rotations, prev)


def _signature(skeleton: Skeleton, j: int) -> tuple:
    return cached(skeleton, "studio.posing.signatures", lambda: tuple(
        tuple(d.label for d in joint_dofs(skeleton, k))
        + tuple(tuple(d.axis) for d in joint_dofs(skeleton, k)[:1])
        for k in range(len(skeleton.names))))[j]


def angles_from_rotations(skeleton: Skeleton, joints, rotations, previous) -> np.ndarray:
    """``angles_from_rotation`` for several joints at once: ``joints (n,)``, their local
    ``rotations (n, 4)`` and ``previous (n, 3)`` angles -> ``(n, 3)``. Joints with the same DOF
    axes are decomposed together (one batched Euler conversion), with the same results as the
    one-joint function."""
    from ..rotations.euler import euler_from_quat
    from ..rotations.quaternion import quat_inverse as _inv

    joints = np.asarray(joints, dtype=np.int64)
    rotations = np.asarray(rotations, dtype=np.float64).reshape(len(joints), 4)
    prev = np.asarray(previous, dtype=np.float64).reshape(len(joints), 3)
    out = np.zeros((len(joints), 3))
    groups: dict[tuple, list[int]] = {}
    for i, j in enumerate(joints):
        groups.setdefault(_signature(skeleton, int(j)), []).append(i)
    two_pi = 2.0 * math.pi
    for rows in groups.values():
        rows = np.asarray(rows)
        dofs = joint_dofs(skeleton, int(joints[rows[0]]))
        if not dofs:
            continue
        letters = "".join(d.label for d in dofs)
        if len(letters) != len(dofs) and len(dofs) > 1:  # not axis letters: one by one
            for i in rows:
                out[i] = angles_from_rotation(skeleton, int(joints[i]), rotations[i], prev[i])
            continue
        rest = np.asarray(skeleton.rest_rotations)[joints[rows]]
        motion = quat_multiply(_inv(rest), rotations[rows])
        motion = motion / np.linalg.norm(motion, axis=-1, keepdims=True)
        p = prev[rows]
        if len(dofs) == 1:
            axis = np.array(dofs[0].axis)
            angle = 2.0 * np.arctan2(motion[:, 1:] @ axis, motion[:, 0])
            out[rows, 0] = angle + two_pi * np.round((p[:, 0] - angle) / two_pi)
            continue
        seq = letters if len(dofs) == 3 else letters + ({"X", "Y", "Z"} - set(letters)).pop()
        a = np.asarray(euler_from_quat(motion, seq)).reshape(len(rows), 3)
        cands = [a]
        if len(dofs) == 3:
            cands.append(np.stack([a[:, 0] + math.pi, math.pi - a[:, 1], a[:, 2] + math.pi], 1))
        best = None
        best_cost = None
        for c in cands:
            c = c + two_pi * np.round((p - c) / two_pi)
            c[:, len(dofs):] = 0.0
            cost = np.sum((c - p) ** 2, axis=1)
            if best is None:
                best, best_cost = c, cost
            else:
                take = cost < best_cost
                best = np.where(take[:, None], c, best)
                best_cost = np.where(take, cost, best_cost)
        out[rows] = best
    return wrap_angles(skeleton, joints, out)
