"""Compiled (numba) kernels, the one home of the compiled maths. Private: call them through the
public functions.

- ``quat.py``: scalar quaternion helpers (Hamilton product, rotate, exp / log, normalise,
  ``wrap_angle``), inlined into every other kernel;
- ``fk.py``: forward kinematics, one per-pose pass and the batched / threaded loops;
- ``limits.py``: joint-limit projection and joint coordinates (numpy API in ``constraints.py``);
- ``interp.py``: evaluation of the rotation interpolators (numpy API in ``animation/``).

Importing this package does not import numba; importing one of its modules does.
"""

#: Below this angle (radians) ``q_exp`` / ``q_log`` use their Taylor series (three terms: the
#: truncation error is below 1e-19 here, far under float64 rounding, and the series keeps the
#: maps exact near 0 where ``sin(θ/2) / θ`` would lose digits). The one small-angle epsilon.
SMALL_ANGLE = 1e-3
