"""Jacobians of effectors with respect to a chain's degrees of freedom.

The DOF are those the IK solvers move (``Chain.dof_names``):

- ``<joint>.<axis>`` for hinge, universal and Euler-box ball joints: the joint's intrinsic angle
  about that axis (relative to the rest rotation), in radians;
- ``<joint>.wx|wy|wz`` for the other ball joints: a rotation of the joint's frame about the world
  x / y / z axis, its parent held (``local ← exp(W_parent⁻¹ ω) local``), in radians;
- ``<root>.tx|ty|tz`` for the root translation (``move_root=True``), in figure units.

Column ``d`` of the positional Jacobian is ``ω_d × (p_effector - p_joint)`` (``e_d`` for a
translation); of the rotational Jacobian ``ω_d`` (0 for a translation), with ``ω_d`` the DOF's
world axis.
"""

from __future__ import annotations

import numpy as np

from .._kernels.fk import fk_single
from ..constraints import coordinates_from_rotations
from ._state import unpack_targets
from ._tasks import jacobian as _jacobian
from .chain import get_chain
from .solve import _pose_arrays


def jacobian(skeleton, pose, effector: str, base: str | None = None, frozen=(),
             max_chain_length: int | None = None, move_root=False):
    """``(J_position (3, n), J_rotation (3, n), dof_names)`` of ``effector`` at ``pose``.

    effector: a joint or end-site name. The chain options are those of ``solve_ik``.
    The pose is used as given (no limits applied).
    """
    chain = get_chain(skeleton, (effector,), base, frozen, max_chain_length, move_root)
    Q, root, off, _ = _pose_arrays(skeleton, pose)
    Q /= np.linalg.norm(Q, axis=1, keepdims=True)
    A = coordinates_from_rotations(skeleton, Q)
    S = chain.static._replace(scale=np.ones(1))  # unscaled rows
    # one effector with position and orientation rows, unit weights
    tf = np.zeros(13)
    tf[3] = 1.0
    tf[7] = tf[8] = 1.0
    ti = np.array([1, 1, 0, 3, -1, -1, -1, 6], np.int64)
    T = unpack_targets(tf, ti)
    J = Q.shape[0]
    WQ = np.empty((J, 4))
    WP = np.empty((J, 3))
    fk_single(S.parents, off, Q, root, WQ, WP)
    Jm = np.empty((6, chain.n_dof))
    _jacobian(S, T, WQ, WP, A, Jm)
    return Jm[:3].copy(), Jm[3:].copy(), chain.dof_names
