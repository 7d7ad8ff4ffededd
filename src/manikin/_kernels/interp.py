"""Compiled evaluation of the rotation interpolators over flat batches.

Arrays: ``values (K, B, 4)`` sign-consistent unit keys (wxyz); ``seg (N,)`` segment index and
``h (N,)`` local parameter in [0, 1] of each sample; ``out (N, B, 4)``. The numpy versions in
``animation/interpolate.py`` / ``animation/splines.py`` (``_evaluate_numpy``) are the
references the tests compare against. Imported lazily (numba).
"""

from __future__ import annotations

import numba as nb

from .quat import q_exp, q_log_sphere, q_mul


@nb.njit(cache=True, inline="always")
def _slerp(aw, ax, ay, az, bw, bx, by, bz, h):  # pragma: no cover - compiled
    """Geodesic on S³ from a (h = 0, exact) to b."""
    dw, dx, dy, dz = q_mul(aw, -ax, -ay, -az, bw, bx, by, bz)
    rx, ry, rz = q_log_sphere(dw, dx, dy, dz)
    ew, ex, ey, ez = q_exp(h * rx, h * ry, h * rz)
    return q_mul(aw, ax, ay, az, ew, ex, ey, ez)


@nb.njit(cache=True)
def eval_exp(values, rv, seg, h, out):  # pragma: no cover - compiled
    """``q_seg * exp(h * rv_seg)``: slerp (``rv`` the segment rotation vectors (K-1, B, 3))
    and the C2 spline (``rv`` replaced by the cubic's value, see ``eval_cubic_rotvec``)."""
    for n in range(seg.shape[0]):
        s = seg[n]
        for b in range(values.shape[1]):
            ew, ex, ey, ez = q_exp(h[n] * rv[s, b, 0], h[n] * rv[s, b, 1], h[n] * rv[s, b, 2])
            q = values[s, b]
            out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = q_mul(
                q[0], q[1], q[2], q[3], ew, ex, ey, ez)


@nb.njit(cache=True)
def eval_cubic_rotvec(values, coeffs, seg, tau, out):  # pragma: no cover - compiled
    """``q_seg * exp(θ(tau))`` with ``θ = ((c3 tau + c2) tau + c1) tau``; coeffs (3, K-1, B, 3)."""
    for n in range(seg.shape[0]):
        s = seg[n]
        t = tau[n]
        for b in range(values.shape[1]):
            c3 = coeffs[0, s, b]
            c2 = coeffs[1, s, b]
            c1 = coeffs[2, s, b]
            x = ((c3[0] * t + c2[0]) * t + c1[0]) * t
            y = ((c3[1] * t + c2[1]) * t + c1[1]) * t
            z = ((c3[2] * t + c2[2]) * t + c1[2]) * t
            ew, ex, ey, ez = q_exp(x, y, z)
            q = values[s, b]
            out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = q_mul(
                q[0], q[1], q[2], q[3], ew, ex, ey, ez)


@nb.njit(cache=True)
def eval_bezier(values, rv, ctrl, modes, seg, h, out):  # pragma: no cover - compiled
    """Spherical cubic Bezier (De Casteljau with slerp) per segment; ``modes`` (K-1,) selects
    0 step, 1 slerp, 2 Bezier; ctrl (K-1, 2, B, 4)."""
    for n in range(seg.shape[0]):
        s = seg[n]
        u = h[n]
        m = modes[s]
        for b in range(values.shape[1]):
            a = values[s, b]
            d = values[s + 1, b]
            if m == 0:
                src = d if u >= 1.0 else a
                out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = (
                    src[0], src[1], src[2], src[3])
                continue
            if m == 1:
                ew, ex, ey, ez = q_exp(u * rv[s, b, 0], u * rv[s, b, 1], u * rv[s, b, 2])
                out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = q_mul(
                    a[0], a[1], a[2], a[3], ew, ex, ey, ez)
                continue
            c = ctrl[s, 0, b]
            e = ctrl[s, 1, b]
            p01 = _slerp(a[0], a[1], a[2], a[3], c[0], c[1], c[2], c[3], u)
            p12 = _slerp(c[0], c[1], c[2], c[3], e[0], e[1], e[2], e[3], u)
            p23 = _slerp(e[0], e[1], e[2], e[3], d[0], d[1], d[2], d[3], u)
            l0 = _slerp(p01[0], p01[1], p01[2], p01[3], p12[0], p12[1], p12[2], p12[3], u)
            l1 = _slerp(p12[0], p12[1], p12[2], p12[3], p23[0], p23[1], p23[2], p23[3], u)
            r = _slerp(l0[0], l0[1], l0[2], l0[3], l1[0], l1[1], l1[2], l1[3], u)
            out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = r


@nb.njit(cache=True)
def eval_squad(values, rv, inner, seg, h, out):  # pragma: no cover - compiled
    """``slerp(slerp(q_i, q_{i+1}, h), slerp(s_i, s_{i+1}, h), 2h(1 - h))``;
    inner (K-1, 2, B, 4)."""
    for n in range(seg.shape[0]):
        s = seg[n]
        u = h[n]
        for b in range(values.shape[1]):
            a = values[s, b]
            ew, ex, ey, ez = q_exp(u * rv[s, b, 0], u * rv[s, b, 1], u * rv[s, b, 2])
            p = q_mul(a[0], a[1], a[2], a[3], ew, ex, ey, ez)
            c = inner[s, 0, b]
            e = inner[s, 1, b]
            r = _slerp(c[0], c[1], c[2], c[3], e[0], e[1], e[2], e[3], u)
            out[n, b, 0], out[n, b, 1], out[n, b, 2], out[n, b, 3] = _slerp(
                p[0], p[1], p[2], p[3], r[0], r[1], r[2], r[3], 2.0 * u * (1.0 - u))
