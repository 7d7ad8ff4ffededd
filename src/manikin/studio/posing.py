"""Degrees of freedom of one joint as the studio shows them: angles <-> local rotations, limits.

A joint's local rotation is ``rest * R(a_0, angle_0) * R(a_1, angle_1) * ...`` (intrinsic, in the
order of the skeleton's ``axes``; see ``manikin.skeleton``). The studio keeps these angles next to
each pose so that a slider never jumps to another Euler branch; rotations that arrive from
elsewhere (the gizmo, a clip, a saved project) are decomposed into the angles closest to the
previous ones. The decomposition and the limits are ``manikin.constraints``' (one
joint-coordinate engine for the studio, the IK solvers and the limits): angles are clamped on
the circle, as ``constraints.project_rotations`` does.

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
    """``angles (3,)`` with each DOF moved into the joint's per-axis limits on the circle
    (``constraints.clamp_coordinates``); unused slots 0."""
    from ..constraints import clamp_coordinates

    return clamp_coordinates(skeleton, [j], np.asarray(angles, dtype=np.float64)[None])[0]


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
        a[:n] += step
        a = clamp_angles(skeleton, j, a)
    return a


def angles_toward(skeleton: Skeleton, j: int, rotation, previous, limits: bool = True):
    """DOF angles ``(3,)`` that turn joint ``j`` as close to the local ``rotation (4,)`` as its
    per-axis limits allow, continuing from the ``previous`` angles (the gizmo's and a joint
    drag's update). Without ``limits`` it is the exact decomposition. With them, the exact
    decomposition clipped to the limits and a continuous solve from ``previous`` are both
    tried and the one nearest the rotation asked for (then nearest the previous rotation)
    wins: near a gimbal lock the clipped decomposition can land far from both, which showed
    as a shoulder jumping to its limits and back on one update."""
    exact = angles_from_rotations(skeleton, [j], rotation, previous)[0]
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


def angles_from_rotations(skeleton: Skeleton, joints, rotations, previous) -> np.ndarray:
    """DOF angles ``(n, 3)`` of ``joints (n,)`` whose rotations are their local ``rotations
    (n, 4)``, nearest the ``previous (n, 3)`` angles (``constraints.nearest_coordinates``:
    exact for ball joints, the motion projected onto the axes of hinge and universal joints),
    then wrapped into the sliders' span (``wrap_angles``)."""
    from ..constraints import nearest_coordinates

    joints = np.asarray(joints, dtype=np.int64).reshape(-1)
    out = nearest_coordinates(skeleton, joints, rotations, previous)
    return wrap_angles(skeleton, joints, out)
