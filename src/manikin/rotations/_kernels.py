"""Compiled rotation kernels over flat batches ``(N, ...)`` (wxyz quaternions, column vectors).

Imported lazily by the public functions (``import manikin.rotations`` does not load numba).
Every kernel works for float32 and float64 arrays (numba specialises on the dtype); arithmetic
inside is done in float64. Kernels that can meet invalid input return the number of bad rows;
the caller turns a non-zero count into a ``ShapeError``. Checked against scipy in
``tests/rotations``.
"""

from __future__ import annotations

import math

import numba as nb

from .._kernels.quat import q_exp, q_log, q_mul, q_rotate, wrap_angle


@nb.njit(cache=True, nogil=True)
def multiply(a, b, out):  # pragma: no cover - compiled
    """Hamilton products ``out[n] = a[n] b[n]``; all ``(N, 4)``."""
    for n in range(a.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = q_mul(
            a[n, 0], a[n, 1], a[n, 2], a[n, 3], b[n, 0], b[n, 1], b[n, 2], b[n, 3])


@nb.njit(cache=True, nogil=True)
def apply(q, v, out):  # pragma: no cover - compiled
    """``out[n] = q[n] (0, v[n]) q[n]⁻¹`` for unit ``q (N, 4)``, ``v (N, 3)``."""
    for n in range(q.shape[0]):
        out[n, 0], out[n, 1], out[n, 2] = q_rotate(q[n, 0], q[n, 1], q[n, 2], q[n, 3],
                                                   v[n, 0], v[n, 1], v[n, 2])


@nb.njit(cache=True, nogil=True)
def matrix_from_quat(q, out):  # pragma: no cover - compiled
    """Rotation matrices ``out (N, 3, 3)`` of ``q (N, 4)`` (normalised); returns #bad rows."""
    bad = 0
    for n in range(q.shape[0]):
        w, x, y, z = q[n, 0], q[n, 1], q[n, 2], q[n, 3]
        nn = w * w + x * x + y * y + z * z
        if not (nn > 0.0 and nn < math.inf):
            bad += 1
            nn = 1.0
        s = 2.0 / nn
        xx, yy, zz = s * x * x, s * y * y, s * z * z
        xy, xz, yz = s * x * y, s * x * z, s * y * z
        wx, wy, wz = s * w * x, s * w * y, s * w * z
        out[n, 0, 0] = 1.0 - (yy + zz)
        out[n, 0, 1] = xy - wz
        out[n, 0, 2] = xz + wy
        out[n, 1, 0] = xy + wz
        out[n, 1, 1] = 1.0 - (xx + zz)
        out[n, 1, 2] = yz - wx
        out[n, 2, 0] = xz - wy
        out[n, 2, 1] = yz + wx
        out[n, 2, 2] = 1.0 - (xx + yy)
    return bad


@nb.njit(cache=True, nogil=True)
def quat_from_matrix(m, out):  # pragma: no cover - compiled
    """Unit ``out (N, 4)`` with ``w >= 0`` from ``m (N, 3, 3)`` (largest-pivot Shepperd);
    returns the number of non-finite matrices."""
    bad = 0
    for n in range(m.shape[0]):
        m00, m01, m02 = m[n, 0, 0], m[n, 0, 1], m[n, 0, 2]
        m10, m11, m12 = m[n, 1, 0], m[n, 1, 1], m[n, 1, 2]
        m20, m21, m22 = m[n, 2, 0], m[n, 2, 1], m[n, 2, 2]
        p0 = 1.0 + m00 + m11 + m22
        p1 = 1.0 + m00 - m11 - m22
        p2 = 1.0 - m00 + m11 - m22
        p3 = 1.0 - m00 - m11 + m22
        if p0 >= p1 and p0 >= p2 and p0 >= p3:
            w, x, y, z = p0, m21 - m12, m02 - m20, m10 - m01
        elif p1 >= p2 and p1 >= p3:
            w, x, y, z = m21 - m12, p1, m01 + m10, m02 + m20
        elif p2 >= p3:
            w, x, y, z = m02 - m20, m01 + m10, p2, m12 + m21
        else:
            w, x, y, z = m10 - m01, m02 + m20, m12 + m21, p3
        nn = math.sqrt(w * w + x * x + y * y + z * z)
        if not (nn > 0.0 and nn < math.inf):
            bad += 1
            nn = 1.0
        if w < 0.0:
            nn = -nn
        out[n, 0] = w / nn
        out[n, 1] = x / nn
        out[n, 2] = y / nn
        out[n, 3] = z / nn
    return bad


@nb.njit(cache=True, nogil=True)
def quat_from_euler(angles, axes, intrinsic, out):  # pragma: no cover - compiled
    """``out (N, 4)`` from Euler ``angles (N, k)`` about ``axes (k,)`` (0, 1, 2 = x, y, z):
    intrinsic ``q = e0 e1 e2``, extrinsic ``q = e2 e1 e0``."""
    k = axes.shape[0]
    for n in range(angles.shape[0]):
        qw, qx, qy, qz = 1.0, 0.0, 0.0, 0.0
        for a in range(k):
            half = 0.5 * angles[n, a]
            c = math.cos(half)
            s = math.sin(half)
            ew, ex, ey, ez = c, 0.0, 0.0, 0.0
            if axes[a] == 0:
                ex = s
            elif axes[a] == 1:
                ey = s
            else:
                ez = s
            if intrinsic:  # q = q * e
                aw, ax, ay, az, bw, bx, by, bz = qw, qx, qy, qz, ew, ex, ey, ez
            else:  # q = e * q
                aw, ax, ay, az, bw, bx, by, bz = ew, ex, ey, ez, qw, qx, qy, qz
            qw, qx, qy, qz = q_mul(aw, ax, ay, az, bw, bx, by, bz)
        out[n, 0] = qw
        out[n, 1] = qx
        out[n, 2] = qy
        out[n, 3] = qz


@nb.njit(cache=True, nogil=True)
def euler_from_quat(q, i, j, k, proper, sign, extrinsic, eps, out):  # pragma: no cover
    """Euler angles ``out (N, 3)`` of ``q (N, 4)`` by Bernardes & Viollet (2022), exactly as
    scipy: ``i, j, k`` are the axes of the (extrinsic-order) sequence with ``k`` the third axis
    for proper sequences; returns the number of zero / non-finite quaternions."""
    bad = 0
    for n in range(q.shape[0]):
        w, qi, qj, qk = q[n, 0], q[n, 1 + i], q[n, 1 + j], q[n, 1 + k]
        # the method is scale-invariant: no normalisation, only a check
        nn = max(max(abs(w), abs(qi)), max(abs(qj), abs(qk)))
        if not (nn > 0.0 and nn < math.inf):
            bad += 1
        if proper:
            a, b, c, d = w, qi, qj, qk * sign
        else:
            a, b, c, d = w - qj, qi + qk * sign, qj + w, qk * sign - qi
        second = 2.0 * math.atan2(math.hypot(c, d), math.hypot(a, b))
        half_sum = math.atan2(b, a)
        half_diff = math.atan2(d, c)
        case1 = abs(second) <= eps
        case2 = abs(second - math.pi) <= eps
        regular = not (case1 or case2)
        if case1:
            locked = 2.0 * half_sum
        elif extrinsic:
            locked = -2.0 * half_diff
        else:
            locked = 2.0 * half_diff
        tb_sign = 1.0 if proper else sign
        if extrinsic:
            first = half_sum - half_diff if regular else locked
            third = (half_sum + half_diff if regular else 0.0) * tb_sign
        else:
            third = half_sum - half_diff if regular else 0.0
            first = (half_sum + half_diff if regular else locked) * tb_sign
        if not proper:
            second -= 0.5 * math.pi
        out[n, 0] = wrap_angle(first)
        out[n, 1] = wrap_angle(second)
        out[n, 2] = wrap_angle(third)
    return bad


@nb.njit(cache=True, nogil=True)
def quat_from_rotvec(v, out):  # pragma: no cover - compiled
    """``out (N, 4)`` = exp of rotation vectors ``v (N, 3)`` (``q_exp``)."""
    for n in range(v.shape[0]):
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = q_exp(v[n, 0], v[n, 1], v[n, 2])


@nb.njit(cache=True, nogil=True)
def _canonical_unit(q, n):  # pragma: no cover - compiled
    """Row ``n`` of ``q`` normalised with ``w >= 0`` (ties: first non-zero component > 0);
    ``ok`` is False for a zero or non-finite row."""
    w, x, y, z = q[n, 0], q[n, 1], q[n, 2], q[n, 3]
    nn = math.sqrt(w * w + x * x + y * y + z * z)
    ok = nn > 0.0 and nn < math.inf
    if not ok:
        nn = 1.0
    if w < 0.0 or (w == 0.0 and (x < 0.0 or (x == 0.0 and (y < 0.0 or (y == 0.0 and z < 0.0))))):
        nn = -nn
    return w / nn, x / nn, y / nn, z / nn, ok


@nb.njit(cache=True, nogil=True)
def rotvec_from_quat(q, out):  # pragma: no cover - compiled
    """``out (N, 3)`` = log of ``q (N, 4)`` (made unit and canonical, ``q_log``), angle in
    ``[0, π]``; returns the number of bad rows."""
    bad = 0
    for n in range(q.shape[0]):
        w, x, y, z, ok = _canonical_unit(q, n)
        if not ok:
            bad += 1
        out[n, 0], out[n, 1], out[n, 2] = q_log(w, x, y, z)
    return bad


@nb.njit(cache=True, nogil=True)
def swing_twist(q, u, tiny, swing, twist):  # pragma: no cover - compiled
    """Split ``q (N, 4)`` about axes ``u (N, 3)`` into ``swing``, ``twist`` ``(N, 4)`` with
    canonical ``q = swing twist``; the twist is the identity where it is undefined (below
    ``tiny``). Returns the number of bad quaternions or axes."""
    bad = 0
    for n in range(q.shape[0]):
        w, x, y, z, ok = _canonical_unit(q, n)
        ux, uy, uz = u[n, 0], u[n, 1], u[n, 2]
        un = math.sqrt(ux * ux + uy * uy + uz * uz)
        if not (ok and un > 0.0 and un < math.inf):
            bad += 1
            un = 1.0
        ux, uy, uz = ux / un, uy / un, uz / un
        s = x * ux + y * uy + z * uz
        tn = math.sqrt(w * w + s * s)
        if tn <= tiny:
            tw, ts = 1.0, 0.0
        else:
            tw, ts = w / tn, s / tn
        tx, ty, tz = ts * ux, ts * uy, ts * uz
        # swing = q * conj(twist)
        sw, sx, sy, sz = q_mul(w, x, y, z, tw, -tx, -ty, -tz)
        along = sx * ux + sy * uy + sz * uz  # rounding left along the axis
        sx, sy, sz = sx - along * ux, sy - along * uy, sz - along * uz
        sn = math.sqrt(sw * sw + sx * sx + sy * sy + sz * sz)
        swing[n, 0] = sw / sn
        swing[n, 1] = sx / sn
        swing[n, 2] = sy / sn
        swing[n, 3] = sz / sn
        twist[n, 0] = tw
        twist[n, 1] = tx
        twist[n, 2] = ty
        twist[n, 3] = tz
    return bad
