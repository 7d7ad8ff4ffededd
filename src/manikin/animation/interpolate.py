"""Step and linear interpolators: ``Step``, ``Linear`` (Rⁿ), ``RotationStep``, ``Slerp``, ``Nlerp``.

Every interpolator is built once from key ``times (K,)`` (strictly increasing) and key values
``(K, ..., D)`` (the ``...`` batch, e.g. all joints of a figure at once) and called with sample
times of any shape: ``Slerp(times, keys)(t)`` returns ``(*t.shape, ..., 4)``. Outside the key span
the first / last key is held. Rotation keys are wxyz unit quaternions.
"""

from __future__ import annotations

import numpy as np

from . import _quat
from ._base import RotationInterpolator, VectorInterpolator


class Step(VectorInterpolator):
    """Piecewise constant: the value of the latest key at or before ``t``.

    Continuity: none (C⁻¹): jumps at every key, right-continuous (at ``t = times[i]`` the value
    is key ``i``). glTF ``STEP``, Blender "Constant".
    """

    continuity = "C-1 (piecewise constant, jumps at keys)"

    def _evaluate(self, seg, h):
        return np.where(h >= 1.0, self.values[seg + 1], self.values[seg])


class Linear(VectorInterpolator):
    """Linear interpolation (lerp) between consecutive keys.

    Continuity: C0; the velocity is constant on each segment and jumps at the keys.
    """

    continuity = "C0"

    def _evaluate(self, seg, h):
        a = self.values[seg]
        return a + h * (self.values[seg + 1] - a)


class RotationStep(RotationInterpolator):
    """Piecewise constant rotations: the latest key at or before ``t``.

    Continuity: none (C⁻¹): jumps at every key, right-continuous.
    """

    continuity = "C-1 (piecewise constant, jumps at keys)"

    def _evaluate_numpy(self, seg, h):
        return np.where(h >= 1.0, self.values[seg + 1], self.values[seg])


class Slerp(RotationInterpolator):
    """Spherical linear interpolation between consecutive keys, along the shortest path.

    Keys are made sign-consistent first (``q`` and ``-q`` are the same rotation), so each
    segment turns by at most 180°. Between keys ``i`` and ``i + 1``:
    ``q(t) = q_i * exp(h * log(q_i⁻¹ q_{i+1}))`` with ``h = (t - t_i) / (t_{i+1} - t_i)``.

    Continuity: C0; the angular velocity is constant on each segment and jumps at the keys.
    Same method as ``scipy.spatial.transform.Slerp`` (which uses xyzw order).
    """

    continuity = "C0 (constant angular velocity per segment)"

    def _evaluate_numpy(self, seg, h):
        return _quat.mul(self.values[seg], _quat.from_rotvec(h * self._seg_rotvec[seg]))

    def _evaluate_compiled(self, seg, h, out):
        from .._kernels.interp import eval_exp

        eval_exp(self._flat(self.values, 1), self._flat(self._seg_rotvec, 1), seg, h, out)


class Nlerp(RotationInterpolator):
    """Normalised linear interpolation: ``normalize((1 - h) q_i + h q_{i+1})``.

    Cheaper than slerp and follows the same great arc, but not at constant speed (faster in the
    middle of a segment, noticeably so for large steps). Keys are made sign-consistent first.

    Continuity: C0.
    """

    continuity = "C0 (non-constant speed)"

    def _evaluate_numpy(self, seg, h):
        a = self.values[seg]
        return _quat.normalize(a + h * (self.values[seg + 1] - a))
