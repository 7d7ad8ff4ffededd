"""Quaternion helpers for the interpolators in numpy (no argument checks; float64 arrays).

Convention: wxyz, Hamilton product, ``mul(a, b)`` applies ``b`` first. Rotation vectors are
``angle * axis`` (radians). ``log``/``exp`` here work on the 3-sphere (no sign canonicalisation),
so ``rotvec(q)`` may have an angle up to 2π for ``w < 0``: a geodesic on S³ from ``a`` to ``b``
is ``a * exp_rotvec(h * rotvec(conj(a) * b))``, which is the shortest rotation path when
``dot(a, b) >= 0``. ``mul`` and ``from_rotvec`` are the compiled ones of ``rotations``.
"""

from __future__ import annotations

import numpy as np

from .._kernels import SMALL_ANGLE
from ..rotations.quaternion import quat_from_rotvec as from_rotvec
from ..rotations.quaternion import quat_multiply as mul


def conj(q: np.ndarray) -> np.ndarray:
    out = -q
    out[..., 0] = q[..., 0]
    return out


def rotvec(q: np.ndarray) -> np.ndarray:
    """Rotation vector ``(..., 3)`` of unit ``q`` on S³: angle ``2 atan2(|v|, w)`` in [0, 2π]
    (the numpy twin of ``_kernels.quat.q_log_sphere``, the reference the tests compare with)."""
    w = q[..., 0]
    v = q[..., 1:]
    s = np.sqrt(np.sum(v * v, axis=-1))
    theta = 2.0 * np.arctan2(s, w)
    t2 = theta * theta
    k = np.where(theta < SMALL_ANGLE, 2.0 + t2 / 12.0 + 7.0 * t2 * t2 / 2880.0,
                 theta / np.where(s == 0.0, 1.0, s))  # s == 0 (v = 0): any k
    return k[..., None] * v


def slerp(a: np.ndarray, b: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Geodesic on S³ from ``a`` (h = 0, returned exactly) to ``b`` (h = 1).

    ``h`` broadcasts against ``a[..., 0]``; it is given with a trailing axis of length 1.
    """
    return mul(a, from_rotvec(h * rotvec(mul(conj(a), b))))


def hemisphere(q: np.ndarray) -> np.ndarray:
    """Consecutive keys (axis 0) in one hemisphere, as float64: ``rotations.quat_continuous``."""
    from ..rotations import quat_continuous

    return quat_continuous(np.asarray(q, dtype=np.float64))


def normalize(q: np.ndarray) -> np.ndarray:
    return q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
