"""Joint-limit kernels: projection of a joint's motion onto its limits, joint coordinates.

The numpy API, the limit semantics and the modes are in ``constraints.py``; the IK kernels call
the scalar kernels here directly. Convention: wxyz Hamilton quaternions, radians.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..constraints import MODE_BALL, MODE_EULER, MODE_NONE
from .quat import q_axis, q_exp, q_log, q_mul, q_rotate, wrap_angle

_LIMIT_EPS = 1e-9  # an angle this close to a finite bound sits on it


@nb.njit(cache=True)
def clamp_angle(a, lo, hi):  # pragma: no cover - compiled
    """``a`` projected onto ``[lo, hi]`` on the circle (the nearer bound when outside)."""
    if lo <= a <= hi:
        return a
    if hi - lo >= 2.0 * math.pi:
        return a
    for k in range(1, 4):
        s = 2.0 * math.pi * k
        if lo <= a + s <= hi:
            return a + s
        if lo <= a - s <= hi:
            return a - s
    dlo = abs(wrap_angle(a - lo))
    dhi = abs(wrap_angle(a - hi))
    if math.isinf(lo):
        return hi
    if math.isinf(hi):
        return lo
    return lo if dlo <= dhi else hi


@nb.njit(cache=True, _nrt=False)
def euler_from_motion(mw, mx, my, mz, axes, n, out):  # pragma: no cover - compiled
    """Intrinsic angles of motion ``m`` about the rows of ``axes`` (``n`` of them) into ``out``.

    For ``n == 3`` both Euler solutions are written: ``out[0:3]`` and ``out[3:6]``.
    """
    if n == 1:
        ax, ay, az = axes[0, 0], axes[0, 1], axes[0, 2]
        p = mx * ax + my * ay + mz * az
        out[0] = wrap_angle(2.0 * math.atan2(p, mw))
        return
    b0x, b0y, b0z = axes[0, 0], axes[0, 1], axes[0, 2]
    b1x, b1y, b1z = axes[1, 0], axes[1, 1], axes[1, 2]
    b2x = b0y * b1z - b0z * b1y
    b2y = b0z * b1x - b0x * b1z
    b2z = b0x * b1y - b0y * b1x
    # M' = Bᵀ M B with B = [b0 b1 b2]; decompose M' = Rx(a) Ry(b) Rz(c)
    c0 = q_rotate(mw, mx, my, mz, b0x, b0y, b0z)
    c1 = q_rotate(mw, mx, my, mz, b1x, b1y, b1z)
    c2 = q_rotate(mw, mx, my, mz, b2x, b2y, b2z)
    m00 = b0x * c0[0] + b0y * c0[1] + b0z * c0[2]
    m01 = b0x * c1[0] + b0y * c1[1] + b0z * c1[2]
    m02 = b0x * c2[0] + b0y * c2[1] + b0z * c2[2]
    m11 = b1x * c1[0] + b1y * c1[1] + b1z * c1[2]
    m12 = b1x * c2[0] + b1y * c2[1] + b1z * c2[2]
    m21 = b2x * c1[0] + b2y * c1[1] + b2z * c1[2]
    m22 = b2x * c2[0] + b2y * c2[1] + b2z * c2[2]
    s = max(-1.0, min(1.0, m02))
    b = math.asin(s)
    if abs(s) > 1.0 - 1e-12:
        a = math.atan2(m21, m11)
        c = 0.0
    else:
        a = math.atan2(-m12, m22)
        c = math.atan2(-m01, m00)
    sign = 1.0
    if n == 3:
        d = axes[2, 0] * b2x + axes[2, 1] * b2y + axes[2, 2] * b2z
        if d < 0.0:
            sign = -1.0
    out[0] = a
    out[1] = b
    if n == 3:
        out[2] = sign * c
        out[3] = wrap_angle(a + math.pi)
        out[4] = wrap_angle(math.pi - b)
        out[5] = wrap_angle(sign * (c + math.pi))


@nb.njit(cache=True, _nrt=False)
def motion_from_euler(angles, axes, n):  # pragma: no cover - compiled
    w, x, y, z = 1.0, 0.0, 0.0, 0.0
    for k in range(n):
        r = q_axis(axes[k, 0], axes[k, 1], axes[k, 2], angles[k])
        w, x, y, z = q_mul(w, x, y, z, r[0], r[1], r[2], r[3])
    return (w, x, y, z)


@nb.njit(cache=True, _nrt=False)
def clamp_euler(angles, axes_lower, axes_upper, n):  # pragma: no cover - compiled
    """Clamp ``angles[:n]`` in place on the circle; returns True if any sits on a limit."""
    hit = False
    for k in range(n):
        lo = axes_lower[k]
        hi = axes_upper[k]
        a = clamp_angle(angles[k], lo, hi)
        angles[k] = a
        if a <= lo + _LIMIT_EPS or a >= hi - _LIMIT_EPS:
            hit = True
    return hit


@nb.njit(cache=True, _nrt=False)
def project_euler_motion(mw, mx, my, mz, axes, n, lower, upper, work):  # pragma: no cover
    """Project motion ``m`` onto the Euler box; angles into ``work[:n]``; returns (m', at_limit)."""
    euler_from_motion(mw, mx, my, mz, axes, n, work)
    if n == 3:
        d1 = 0.0
        d2 = 0.0
        for k in range(3):
            d1 += abs(wrap_angle(work[k] - clamp_angle(work[k], lower[k], upper[k])))
            d2 += abs(wrap_angle(work[3 + k] - clamp_angle(work[3 + k], lower[k], upper[k])))
        if d2 < d1 - 1e-12:
            work[0] = work[3]
            work[1] = work[4]
            work[2] = work[5]
    hit = clamp_euler(work, lower, upper, n)
    return motion_from_euler(work, axes, n), hit


@nb.njit(cache=True)
def project_swing_twist(mw, mx, my, mz, tx, ty, tz, cone, tlo, thi):  # pragma: no cover
    """Project motion ``m`` onto the swing cone (half-angle ``cone``) and twist range."""
    p = mx * tx + my * ty + mz * tz
    nt = math.sqrt(mw * mw + p * p)
    if nt < 1e-12:
        tww, twx, twy, twz = 1.0, 0.0, 0.0, 0.0
        tau = 0.0
    else:
        tww, twx, twy, twz = mw / nt, p * tx / nt, p * ty / nt, p * tz / nt
        tau = wrap_angle(2.0 * math.atan2(p, mw))
    # swing = m * twist⁻¹
    sw = q_mul(mw, mx, my, mz, tww, -twx, -twy, -twz)
    sww, swx, swy, swz = sw
    if sww < 0.0:
        sww, swx, swy, swz = -sww, -swx, -swy, -swz
    sv = math.sqrt(swx * swx + swy * swy + swz * swz)
    sigma = 2.0 * math.atan2(sv, sww)
    hit = False
    if sigma > cone:
        hit = True
        if sv > 1e-15:
            h = math.sin(0.5 * cone) / sv
            sww, swx, swy, swz = math.cos(0.5 * cone), swx * h, swy * h, swz * h
    elif sigma >= cone - _LIMIT_EPS:
        hit = True
    tau2 = clamp_angle(tau, tlo, thi)
    if tau2 <= tlo + _LIMIT_EPS or tau2 >= thi - _LIMIT_EPS:
        hit = True
    tq = q_axis(tx, ty, tz, tau2)
    r = q_mul(sww, swx, swy, swz, tq[0], tq[1], tq[2], tq[3])
    if r[0] * mw + r[1] * mx + r[2] * my + r[3] * mz < 0.0:
        return (-r[0], -r[1], -r[2], -r[3]), hit
    return r, hit


@nb.njit(cache=True)
def project_motion(j, mw, mx, my, mz, modes, has_box, axes, n_axes, lower, upper, swing,
                   twist_lower, twist_upper, twist_axes, work):  # pragma: no cover - compiled
    """Project joint ``j``'s motion (rest⁻¹ * local); returns ``(motion, at_limit)``."""
    mode = modes[j]
    if mode == MODE_NONE:
        return (1.0, 0.0, 0.0, 0.0), False
    if mode == MODE_EULER:
        return project_euler_motion(mw, mx, my, mz, axes[j], n_axes[j], lower[j], upper[j], work)
    hit = False
    if has_box[j]:
        m, hit = project_euler_motion(mw, mx, my, mz, axes[j], n_axes[j], lower[j], upper[j],
                                      work)
        mw, mx, my, mz = m
    m, hit2 = project_swing_twist(mw, mx, my, mz, twist_axes[j, 0], twist_axes[j, 1],
                                  twist_axes[j, 2], swing[j], twist_lower[j], twist_upper[j])
    return m, hit or hit2


@nb.njit(cache=True)
def project_batch(rotations, rest, modes, has_box, axes, n_axes, lower, upper, swing,
                   twist_lower, twist_upper, twist_axes, out, at_limit):  # pragma: no cover
    work = np.empty(6)
    for i in range(rotations.shape[0]):
        for j in range(rotations.shape[1]):
            rw, rx, ry, rz = rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3]
            q = rotations[i, j]
            nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
            m = q_mul(rw, -rx, -ry, -rz, q[0] / nq, q[1] / nq, q[2] / nq, q[3] / nq)
            p, hit = project_motion(j, m[0], m[1], m[2], m[3], modes, has_box, axes, n_axes,
                                    lower, upper, swing, twist_lower, twist_upper, twist_axes,
                                    work)
            r = q_mul(rw, rx, ry, rz, p[0], p[1], p[2], p[3])
            out[i, j, 0] = r[0]
            out[i, j, 1] = r[1]
            out[i, j, 2] = r[2]
            out[i, j, 3] = r[3]
            at_limit[i, j] = hit


@nb.njit(cache=True)
def coordinates_batch(rotations, rest, modes, axes, n_axes, out):  # pragma: no cover
    work = np.empty(6)
    for i in range(rotations.shape[0]):
        for j in range(rotations.shape[1]):
            rw, rx, ry, rz = rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3]
            q = rotations[i, j]
            m = q_mul(rw, -rx, -ry, -rz, q[0], q[1], q[2], q[3])
            out[i, j, 0] = 0.0
            out[i, j, 1] = 0.0
            out[i, j, 2] = 0.0
            if modes[j] == MODE_EULER:
                euler_from_motion(m[0], m[1], m[2], m[3], axes[j], n_axes[j], work)
                for k in range(n_axes[j]):
                    out[i, j, k] = work[k]
            elif modes[j] == MODE_BALL:
                v = q_log(m[0], m[1], m[2], m[3])
                out[i, j, 0] = v[0]
                out[i, j, 1] = v[1]
                out[i, j, 2] = v[2]


@nb.njit(cache=True)
def rotations_batch(coordinates, rest, modes, axes, n_axes, out):  # pragma: no cover
    for i in range(coordinates.shape[0]):
        for j in range(coordinates.shape[1]):
            if modes[j] == MODE_EULER:
                m = motion_from_euler(coordinates[i, j], axes[j], n_axes[j])
            elif modes[j] == MODE_BALL:
                c = coordinates[i, j]
                m = q_exp(c[0], c[1], c[2])
            else:
                m = (1.0, 0.0, 0.0, 0.0)
            r = q_mul(rest[j, 0], rest[j, 1], rest[j, 2], rest[j, 3], m[0], m[1], m[2], m[3])
            out[i, j, 0] = r[0]
            out[i, j, 1] = r[1]
            out[i, j, 2] = r[2]
            out[i, j, 3] = r[3]
