"""What the robot formats share when they pose a figure from joint values (URDF configurations,
MuJoCo ``qpos``): the values checked and the rest local transforms they move."""

from __future__ import annotations

import numpy as np

from ..errors import ShapeError


def joint_values(skeleton, values, n: int, name: str):
    """``values`` as float64 ``(..., n)`` (a ``ShapeError`` naming ``name`` for another shape or
    a non-finite value), and ``skeleton``'s rest local rotations ``(..., J, 4)`` and offsets
    ``(..., J, 3)`` broadcast to its batch, as writable copies for the joints to move."""
    a = np.asarray(values, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != n:
        raise ShapeError(f"{name}: expected (..., {n}) joint values, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: joint values must be finite")
    batch, J = a.shape[:-1], len(skeleton.names)
    rot = np.broadcast_to(skeleton.rest_rotations, (*batch, J, 4)).copy()
    trans = np.broadcast_to(skeleton.offsets, (*batch, J, 3)).copy()
    return a, rot, trans
