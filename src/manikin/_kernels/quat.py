"""Scalar quaternion helpers for every compiled kernel (wxyz, Hamilton product, unit input).

Each takes and returns plain floats (tuples), so numba inlines them into the loops that call
them; ``q_mul(a, b)`` applies ``b`` first. The one small-angle threshold is
``manikin._kernels.SMALL_ANGLE``.
"""

from __future__ import annotations

import math

import numba as nb

from . import SMALL_ANGLE

_TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, nogil=True, inline="always")
def q_mul(aw, ax, ay, az, bw, bx, by, bz):  # pragma: no cover - compiled
    """Hamilton product ``a b``."""
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


@nb.njit(cache=True, nogil=True, inline="always")
def q_rotate(qw, qx, qy, qz, vx, vy, vz):  # pragma: no cover - compiled
    """``q v q⁻¹`` for unit ``q``: ``v + w t + u × t`` with ``t = 2 u × v``."""
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (vx + qw * tx + (qy * tz - qz * ty),
            vy + qw * ty + (qz * tx - qx * tz),
            vz + qw * tz + (qx * ty - qy * tx))


@nb.njit(cache=True, nogil=True, inline="always")
def q_axis(x, y, z, angle):  # pragma: no cover - compiled
    """Rotation by ``angle`` (radians) about the unit axis ``(x, y, z)``."""
    s = math.sin(0.5 * angle)
    return (math.cos(0.5 * angle), s * x, s * y, s * z)


@nb.njit(cache=True, nogil=True, inline="always")
def q_exp(x, y, z):  # pragma: no cover - compiled
    """Unit quaternion of the rotation vector ``(x, y, z)`` (the exponential map)."""
    theta = math.sqrt(x * x + y * y + z * z)
    if theta < SMALL_ANGLE:
        t2 = theta * theta
        s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0
    else:
        s = math.sin(0.5 * theta) / theta
    return (math.cos(0.5 * theta), s * x, s * y, s * z)


@nb.njit(cache=True, nogil=True, inline="always")
def q_log(w, x, y, z):  # pragma: no cover - compiled
    """Rotation vector of unit ``q``, the shortest one (``q`` and ``-q`` alike, angle in
    ``[0, π]``)."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    theta = 2.0 * math.atan2(s, w)
    if theta < SMALL_ANGLE:
        t2 = theta * theta
        k = 2.0 + t2 / 12.0 + 7.0 * t2 * t2 / 2880.0
    else:
        k = theta / s
    return (k * x, k * y, k * z)


@nb.njit(cache=True, nogil=True, inline="always")
def q_log_sphere(w, x, y, z):  # pragma: no cover - compiled
    """Rotation vector of unit ``q`` on the 3-sphere: angle ``2 atan2(|v|, w)`` in ``[0, 2π]``
    (``-q`` gives the long way round); for ``w >= 0`` the same as ``q_log``."""
    if w >= 0.0:
        return q_log(w, x, y, z)
    s = math.sqrt(x * x + y * y + z * z)
    if s == 0.0:
        return (0.0, 0.0, 0.0)
    k = 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


@nb.njit(cache=True, nogil=True, inline="always")
def q_normalize(w, x, y, z):  # pragma: no cover - compiled
    """``q / |q|`` (no check: the caller rules out zero)."""
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


@nb.njit(cache=True, nogil=True, inline="always")
def wrap_angle(a):  # pragma: no cover - compiled
    """``a`` wrapped into ``(-π, π]`` (returned unchanged when already inside)."""
    if -math.pi < a <= math.pi:
        return a
    a = a - _TWO_PI * math.floor((a + math.pi) / _TWO_PI)
    if a <= -math.pi:
        a += _TWO_PI
    return a
