"""Cubic interpolators for translations (Rⁿ) and rotations (unit quaternions, wxyz).

Translations: ``CubicHermite``, ``CatmullRom`` (uniform / centripetal / chordal),
``KochanekBartels``, ``CubicBezier`` and ``CubicSpline`` (C2).
Rotations: ``Squad`` (Shoemake 1985), ``RotationCatmullRom``, ``RotationKochanekBartels``,
``RotationBezier`` (De Casteljau with slerp) and ``RotationSpline`` (C2, as scipy's).

Tangents are velocities in units per second (rotations: body-frame angular velocity in rad/s,
i.e. ``q⁻¹ dq/dt`` as a rotation vector). Each segment is parameterised linearly in time, so
continuity of the tangents means continuity of the velocity in time, whatever the key spacing.
Rotation cubics are evaluated as spherical Bezier curves: with tangent ``m_i`` leaving key ``i``
and ``m_{i+1}`` arriving at key ``i + 1`` the control points are
``b1 = q_i exp(m_i Δt / 3)`` and ``b2 = q_{i+1} exp(-m_{i+1} Δt / 3)``.
"""

from __future__ import annotations

import numpy as np

from . import _quat
from ._base import (
    KeyframeError,
    RotationInterpolator,
    VectorInterpolator,
    check_values,
    limit_tangents,
    per_key,
)

_MODES = {"step": 0, "constant": 0, "linear": 1, "slerp": 1, "bezier": 2}


def _segment_modes(segments, n_segments: int, name) -> np.ndarray:
    if segments is None:
        return np.full(n_segments, 2, np.int64)
    if isinstance(segments, str):
        segments = [segments] * n_segments
    segments = list(segments)
    if len(segments) == n_segments + 1:  # one per key, as Blender / glTF: the last is unused
        segments = segments[:-1]
    if len(segments) != n_segments:
        raise KeyframeError(f"{name + ': ' if name else ''}segments: expected {n_segments} "
                            f"interpolation names (one per segment), got {len(segments)}")
    out = np.empty(n_segments, np.int64)
    for i, s in enumerate(segments):
        key = str(s).lower()
        if key not in _MODES:
            raise KeyframeError(f"{name + ': ' if name else ''}segments[{i}] = {s!r}: expected "
                                f"one of 'step', 'linear', 'bezier'")
        out[i] = _MODES[key]
    return out


def _hermite(p0, p1, m0, m1, dt, h):
    h2 = h * h
    h3 = h2 * h
    return ((2 * h3 - 3 * h2 + 1) * p0 + (h3 - 2 * h2 + h) * dt * m0
            + (-2 * h3 + 3 * h2) * p1 + (h3 - h2) * dt * m1)


def _chord_factor(chord_prev, chord_next, dt_prev, dt_next, alpha):
    """Per-key weights of the non-uniform Catmull-Rom (Barry–Goldman) knot tangent.

    Returns ``(w_prev, w_span, w_next, f)``: the tangent in the chord parameter ``u`` is
    ``d_prev / du_prev - d_span / (du_prev + du_next) + d_next / du_next`` and ``f`` converts it
    to time so that, per key, ``du_prev + du_next`` maps onto ``dt_prev + dt_next``.
    """
    tiny = 1e-12
    du_p = np.maximum(chord_prev, tiny) ** alpha if alpha else np.ones_like(chord_prev)
    du_n = np.maximum(chord_next, tiny) ** alpha if alpha else np.ones_like(chord_next)
    f = (du_p + du_n) / (dt_prev + dt_next)
    return 1.0 / du_p, 1.0 / (du_p + du_n), 1.0 / du_n, f


# ---------------------------------------------------------------------------------------------
# translations


class CubicHermite(VectorInterpolator):
    """Cubic Hermite interpolation with given tangents (velocities, units per second).

    ``tangents`` is ``(K, ..., D)`` (the same on both sides of each key) or a pair
    ``(incoming, outgoing)``. Continuity: C1 when incoming and outgoing tangents are equal,
    else C0. ``clamp=True`` limits the tangents (Fritsch–Carlson) so no segment overshoots its
    keys.
    """

    continuity = "C1 (C0 where incoming and outgoing tangents differ)"

    def __init__(self, times, values, tangents=None, *, clamp: bool = False, name=None):
        self._given = tangents
        self.clamp = bool(clamp)
        super().__init__(times, values, name=name)

    def _validate(self):
        if type(self)._tangents is not CubicHermite._tangents:
            return  # the subclass computes its tangents
        t = self._given
        if t is None:
            raise KeyframeError(f"{self.name + ': ' if self.name else ''}CubicHermite needs "
                                f"tangents (K, ..., D) or a pair (incoming, outgoing)")
        if isinstance(t, tuple) and len(t) == 2:
            m_in = check_values(t[0], self.n_keys, self.name, what="incoming tangents")
            m_out = check_values(t[1], self.n_keys, self.name, what="outgoing tangents")
        else:
            m_in = m_out = check_values(t, self.n_keys, self.name, what="tangents")
        for m, what in ((m_in, "incoming tangents"), (m_out, "outgoing tangents")):
            if m.shape != self.values.shape:
                raise KeyframeError(f"{self.name + ': ' if self.name else ''}{what}: expected "
                                    f"{self.values.shape}, got {m.shape}")
        self._given = (m_in, m_out.copy())

    def _tangents(self):
        return self._given

    def _prepare(self):
        m_in, m_out = self._tangents()
        if self.clamp:
            d_prev, d_next = self._key_slopes()
            m_in, m_out = limit_tangents(m_in, m_out, d_prev, d_next)
        self.tangents_in = m_in
        self.tangents_out = m_out
        self.tangents_in.setflags(write=False)
        self.tangents_out.setflags(write=False)

    def _evaluate(self, seg, h):
        dt = self._bcast(self._dt[seg])
        return _hermite(self.values[seg], self.values[seg + 1], self.tangents_out[seg],
                        self.tangents_in[seg + 1], dt, h)


class CatmullRom(CubicHermite):
    """Catmull-Rom spline through the keys.

    ``alpha`` selects the parameterisation: 0 uniform, 0.5 centripetal (no cusps or
    self-intersections within a segment), 1 chordal. The knot tangent is the Barry–Goldman one
    in the chord parameter ``u`` (``Δu = |p_{i+1} - p_i|^alpha``), rescaled to time so that the
    velocity is continuous: with ``alpha = 0`` it is ``(p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})``
    (the classic uniform Catmull-Rom for evenly spaced keys); with ``alpha > 0`` and key times
    spaced as ``Δu`` it is exactly the centripetal / chordal curve. End keys take the slope of
    their segment.

    Continuity: C1. Can overshoot; ``clamp=True`` limits the tangents per component
    (Fritsch–Carlson) so each segment stays between its keys (still C1).
    """

    continuity = "C1"

    def __init__(self, times, values, alpha: float = 0.0, *, clamp: bool = False, name=None):
        self.alpha = _catmull_rom_alpha(alpha, name)
        super().__init__(times, values, None, clamp=clamp, name=name)

    def _tangents(self):
        d_prev, d_next = self._key_slopes()
        m = _catmull_rom_tangents(np.diff(self.values, axis=0), self._dt, self.alpha,
                                  lambda d: np.sqrt(np.sum(d * d, axis=-1, keepdims=True)))
        m[0] = d_next[0]
        m[-1] = d_prev[-1]
        return m, m.copy()


def _catmull_rom_alpha(alpha, name) -> float:
    """The Catmull-Rom parameter checked: 0 uniform, 0.5 centripetal, 1 chordal."""
    alpha = float(alpha)
    if not 0.0 <= alpha <= 1.0:
        raise KeyframeError(f"{name + ': ' if name else ''}alpha must be in [0, 1] "
                            f"(0 uniform, 0.5 centripetal, 1 chordal), got {alpha}")
    return alpha


def _catmull_rom_tangents(deltas, dt, alpha, chord):
    """Interior knot tangents ``(K, ..., D)`` (ends left as zeros) from segment ``deltas``."""
    K = deltas.shape[0] + 1
    m = np.zeros((K, *deltas.shape[1:]))
    if K < 3:
        return m
    dp, dn = deltas[:-1], deltas[1:]
    shape = (-1, *([1] * (deltas.ndim - 1)))
    dtp, dtn = dt[:-1].reshape(shape), dt[1:].reshape(shape)
    wp, ws, wn, f = _chord_factor(chord(dp), chord(dn), dtp, dtn, alpha)
    m[1:-1] = f * (wp * dp - ws * (dp + dn) + wn * dn)
    return m


def _kb_tangents(deltas, dt, tension, continuity, bias):
    """Kochanek–Bartels incoming / outgoing tangents per second ``(K, ..., D)``.

    Interior keys: outgoing ``((1-T)(1+B)(1+C) d_prev + (1-T)(1-B)(1-C) d_next) / (Δt_p + Δt_n)``
    and incoming ``((1-T)(1+B)(1-C) d_prev + (1-T)(1-B)(1+C) d_next) / (Δt_p + Δt_n)`` with
    ``d`` the segment differences (Kochanek & Bartels 1984, with their adjustment for uneven key
    spacing). End keys: ``(1 - T)`` times their segment's slope.
    """
    K = deltas.shape[0] + 1
    shape = (-1, *([1] * (deltas.ndim - 1)))
    T = tension.reshape(shape)
    C = continuity.reshape(shape)
    B = bias.reshape(shape)
    m_in = np.zeros((K, *deltas.shape[1:]))
    m_out = np.zeros_like(m_in)
    slopes = deltas / dt.reshape(shape)
    m_out[0] = (1 - T[0]) * slopes[0]
    m_in[0] = m_out[0]
    m_in[-1] = (1 - T[-1]) * slopes[-1]
    m_out[-1] = m_in[-1]
    if K >= 3:
        dp, dn = deltas[:-1], deltas[1:]
        s = dt[:-1].reshape(shape) + dt[1:].reshape(shape)
        t, c, b = T[1:-1], C[1:-1], B[1:-1]
        m_out[1:-1] = ((1 - t) * (1 + b) * (1 + c) * dp + (1 - t) * (1 - b) * (1 - c) * dn) / s
        m_in[1:-1] = ((1 - t) * (1 + b) * (1 - c) * dp + (1 - t) * (1 - b) * (1 + c) * dn) / s
    return m_in, m_out


class _TCB:
    def _validate(self):
        tension, continuity, bias = self._params
        K = self.times.shape[0]
        self.tension = per_key(tension, K, "tension", self.name)
        self.continuity_parameter = per_key(continuity, K, "continuity", self.name)
        self.bias = per_key(bias, K, "bias", self.name)
        super()._validate()


class KochanekBartels(_TCB, CubicHermite):
    """Kochanek–Bartels (TCB) spline: Catmull-Rom with tension, continuity and bias per key.

    ``tension`` (1 tightens to zero tangents, −1 loosens), ``continuity`` (0 smooth; ±1 corners
    / bulges) and ``bias`` (−1 favours the next segment, +1 the previous one); each a number or
    one per key. With all three 0 it is ``CatmullRom(alpha=0)``.

    Continuity: C1 where ``continuity == 0`` (incoming = outgoing tangent), C0 elsewhere.
    ``clamp=True`` limits the tangents (Fritsch–Carlson) against overshoot.
    """

    continuity = "C1 where the continuity parameter is 0, else C0"

    def __init__(self, times, values, tension=0.0, continuity=0.0, bias=0.0, *,
                 clamp: bool = False, name=None):
        self._params = (tension, continuity, bias)
        super().__init__(times, values, None, clamp=clamp, name=name)

    def _tangents(self):
        return _kb_tangents(np.diff(self.values, axis=0), self._dt, self.tension,
                            self.continuity_parameter, self.bias)


class CubicSpline(CubicHermite):
    """Interpolating cubic spline with continuous velocity and acceleration.

    ``boundary``: ``"clamped"`` (default; end velocities equal the end segments' slopes, as
    ``RotationSpline`` does for rotations) or ``"natural"`` (zero acceleration at the ends).
    Solved once for the knot tangents (tridiagonal system, batched over ``...``).

    Continuity: C2. Can overshoot (no clamp option: limiting tangents would break C2).
    """

    continuity = "C2"

    def __init__(self, times, values, boundary: str = "clamped", *, name=None):
        if boundary not in ("clamped", "natural"):
            raise KeyframeError(f"{name + ': ' if name else ''}boundary must be 'clamped' or "
                                f"'natural', got {boundary!r}")
        self.boundary = boundary
        super().__init__(times, values, None, name=name)

    def _tangents(self):
        K = self.n_keys
        dt = self._dt
        _, d_next = self._key_slopes()
        d = d_next[:-1]  # (K-1, ..., D) slopes
        lower = np.zeros(K)
        diag = np.ones(K)
        upper = np.zeros(K)
        rhs = np.zeros(self.values.shape)
        shape = (-1, *([1] * (d.ndim - 1)))
        if self.boundary == "natural":
            diag[0], upper[0], rhs[0] = 2.0, 1.0, 3.0 * d[0]
            lower[-1], diag[-1], rhs[-1] = 1.0, 2.0, 3.0 * d[-1]
        else:
            rhs[0], rhs[-1] = d[0], d[-1]
        if K >= 3:
            lower[1:-1] = dt[1:]
            diag[1:-1] = 2.0 * (dt[:-1] + dt[1:])
            upper[1:-1] = dt[:-1]
            rhs[1:-1] = 3.0 * (dt[1:].reshape(shape) * d[:-1] + dt[:-1].reshape(shape) * d[1:])
        m = _thomas(lower, diag, upper, rhs)
        return m, m


def _thomas(lower, diag, upper, rhs):
    """Solve a tridiagonal system with scalar coefficients ``(K,)`` and rhs ``(K, ...)``."""
    K = diag.shape[0]
    c = np.zeros(K)
    d = np.zeros_like(rhs)
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, K):
        den = diag[i] - lower[i] * c[i - 1]
        c[i] = upper[i] / den
        d[i] = (rhs[i] - lower[i] * d[i - 1]) / den
    x = np.empty_like(rhs)
    x[-1] = d[-1]
    for i in range(K - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


class _BezierSegments:
    """What the two Bezier interpolators share: two inner control points per segment
    (``controls``) and a step / linear / bezier mode per segment (``segments``)."""

    continuity = "C0; C1 with matched handles"

    def __init__(self, times, values, controls=None, segments=None, *, name=None):
        self._controls = controls
        self._segments = segments
        super().__init__(times, values, name=name)

    def _check_segments(self) -> bool:
        """Set ``segment_modes`` ``(K-1,)``; False when there is no segment (one key)."""
        if self.n_keys < 2:
            return False
        self.segment_modes = _segment_modes(self._segments, self.n_keys - 1, self.name)
        self.segment_modes.setflags(write=False)
        return True

    def _check_controls_shape(self, shape) -> None:
        want = (self.n_keys - 1, 2, *self.value_shape)
        if shape != want:
            raise KeyframeError(f"{self.name + ': ' if self.name else ''}controls: expected "
                                f"{want} (two inner control points per segment), got {shape}")


class CubicBezier(_BezierSegments, VectorInterpolator):
    """Cubic Bezier segments in Rⁿ, each segment linear in time.

    ``controls``: ``(K-1, 2, ..., D)``, the two inner control points of each segment (the
    "out" handle of key ``i`` and the "in" handle of key ``i + 1``); ``None`` places them from
    Catmull-Rom tangents (``p_i ± m_i Δt / 3``, like Blender's auto handles).
    ``segments``: per-segment interpolation ``"step"``/``"linear"``/``"bezier"`` (a name for
    all, or one per segment or per key as in glTF / Blender); default all ``"bezier"``.
    ``from_tangents(times, values, tangents_in, tangents_out)`` builds the handles from
    velocities.

    Continuity: C0 in general; C1 at a key whose two handles are matched, i.e.
    ``(p_i - in_i) / Δt_{i-1} == (out_i - p_i) / Δt_i`` (the automatic handles are).
    """

    @classmethod
    def from_tangents(cls, times, values, tangents_in, tangents_out, segments=None, *,
                      name=None):
        """Handles from incoming / outgoing velocities ``(K, ..., D)`` (units per second)."""
        tmp = CubicHermite(times, values, (tangents_in, tangents_out), name=name)
        return cls(times, values, _bezier_from_hermite(tmp), segments, name=name)

    def _validate(self):
        if not self._check_segments():
            return
        if self._controls is not None:
            ctrl = check_values(self._controls, self.n_keys - 1, self.name, what="controls")
            self._check_controls_shape(ctrl.shape)
            ctrl.setflags(write=False)
            self.controls = ctrl

    def _prepare(self):
        if self._controls is None:
            ctrl = _bezier_from_hermite(CatmullRom(self.times, self.values, name=self.name))
            ctrl.setflags(write=False)
            self.controls = ctrl

    def _evaluate(self, seg, h):
        p0, p1 = self.values[seg], self.values[seg + 1]
        c1, c2 = self.controls[seg, 0], self.controls[seg, 1]
        g = 1.0 - h
        out = g * g * g * p0 + 3 * g * g * h * c1 + 3 * g * h * h * c2 + h * h * h * p1
        mode = self._bcast(self.segment_modes[seg].astype(np.float64))
        lin = p0 + h * (p1 - p0)
        step = np.where(h >= 1.0, p1, p0)
        return np.where(mode == 2, out, np.where(mode == 1, lin, step))


def _bezier_from_hermite(herm: CubicHermite) -> np.ndarray:
    herm._ensure_prepared()
    dt = herm._bcast(herm._dt)
    c1 = herm.values[:-1] + herm.tangents_out[:-1] * dt / 3.0
    c2 = herm.values[1:] - herm.tangents_in[1:] * dt / 3.0
    return np.stack([c1, c2], axis=1)


# ---------------------------------------------------------------------------------------------
# rotations


def _de_casteljau(b0, b1, b2, b3, h):
    """Spherical cubic Bezier (Shoemake 1985): De Casteljau with slerp on S³."""
    s = _quat.slerp
    p01, p12, p23 = s(b0, b1, h), s(b1, b2, h), s(b2, b3, h)
    return s(s(p01, p12, h), s(p12, p23, h), h)


class RotationBezier(_BezierSegments, RotationInterpolator):
    """Cubic Bezier curves on the rotation sphere, evaluated by De Casteljau with slerp.

    ``controls``: ``(K-1, 2, ..., 4)`` unit quaternions, the two inner control points of each
    segment; ``None`` places them from the quaternion Catmull-Rom tangents. The derivative at
    a key is ``3 log(q_i⁻¹ b1) / Δt`` (leaving) and ``3 log(b2⁻¹ q_{i+1}) / Δt`` (arriving).
    ``segments``: per-segment ``"step"``/``"linear"``(slerp)/``"bezier"``, as ``CubicBezier``.
    ``from_tangents(times, rotations, tangents_in, tangents_out)`` builds the control points from
    body-frame angular velocities (rad/s).

    Continuity: C0 in general; C1 at a key whose handles are matched (the angular velocities
    ``log(b2_{i-1}⁻¹ q_i) / Δt_{i-1}`` and ``log(q_i⁻¹ b1_i) / Δt_i`` agree), as the automatic
    and ``from_tangents`` handles are.
    """

    def __init__(self, times, rotations, controls=None, segments=None, *, name=None):
        super().__init__(times, rotations, controls, segments, name=name)

    @classmethod
    def from_tangents(cls, times, rotations, tangents_in, tangents_out, segments=None, *,
                      name=None):
        """Control points from incoming / outgoing angular velocities ``(K, ..., 3)`` (rad/s,
        body frame of each key)."""
        self = cls.__new__(cls)
        self._controls = ("tangents", tangents_in, tangents_out)
        self._segments = segments
        RotationInterpolator.__init__(self, times, rotations, name=name)
        return self

    def _tangents(self):  # used when the controls are automatic
        return _rotation_catmull_rom(self, 0.0)

    def _validate(self):
        if not self._check_segments():
            return
        K = self.n_keys
        c = self._controls
        if isinstance(c, tuple) and c and isinstance(c[0], str):
            m_in = check_values(c[1], K, self.name, what="incoming tangents")
            m_out = check_values(c[2], K, self.name, what="outgoing tangents")
            want = (*self.value_shape[:-1], 3)
            for m, what in ((m_in, "incoming"), (m_out, "outgoing")):
                if m.shape[1:] != want:
                    raise KeyframeError(f"{self.name + ': ' if self.name else ''}{what} "
                                        f"tangents: expected ({K}, {', '.join(map(str, want))})"
                                        f", got {m.shape}")
            self._controls = ("tangents", m_in, m_out)
        elif c is not None:
            arr = np.asarray(c, dtype=np.float64)
            self._check_controls_shape(arr.shape)
            ctrl = check_values(arr, K - 1, self.name, 4, "controls")
            n = np.sqrt(np.sum(ctrl * ctrl, axis=-1, keepdims=True))
            if np.any(np.abs(n - 1.0) > 1e-3):
                raise KeyframeError(f"{self.name + ': ' if self.name else ''}controls: expected "
                                    f"unit wxyz quaternions")
            ctrl = ctrl / n
            # each control point on the hemisphere of its segment's start key
            for j in (0, 1):
                d = np.sum(ctrl[:, j] * self.values[:-1], axis=-1, keepdims=True)
                ctrl[:, j] = np.where(d < 0, -ctrl[:, j], ctrl[:, j])
            ctrl.setflags(write=False)
            self.controls = ctrl

    def _prepare(self):
        super()._prepare()
        c = self._controls
        if c is None:
            m_in, m_out = self._tangents()
        elif isinstance(c, tuple) and c and isinstance(c[0], str):
            m_in, m_out = c[1], c[2]
        else:
            return  # explicit control points, checked at construction
        self.tangents_in, self.tangents_out = m_in, m_out
        dt = self._dt.reshape(-1, *([1] * len(self.value_shape)))
        q = self.values
        b1 = _quat.mul(q[:-1], _quat.from_rotvec(m_out[:-1] * dt / 3.0))
        b2 = _quat.mul(q[1:], _quat.from_rotvec(-m_in[1:] * dt / 3.0))
        ctrl = np.stack([b1, b2], axis=1)
        ctrl.setflags(write=False)
        self.controls = ctrl

    def _evaluate_compiled(self, seg, h, out):
        from .._kernels.interp import eval_bezier

        eval_bezier(self._flat(self.values, 1), self._flat(self._seg_rotvec, 1),
                    self._flat(self.controls, 2), self.segment_modes, seg, h, out)

    def _evaluate_numpy(self, seg, h):
        q0, q1 = self.values[seg], self.values[seg + 1]
        out = np.empty(q0.shape)
        mode = self.segment_modes[seg]
        for m in (0, 1, 2):
            sel = np.flatnonzero(mode == m)
            if sel.size == 0:
                continue
            s, hs = seg[sel], h[sel]
            if m == 2:
                out[sel] = _de_casteljau(q0[sel], self.controls[s, 0], self.controls[s, 1],
                                         q1[sel], hs)
            elif m == 1:
                out[sel] = _quat.mul(q0[sel], _quat.from_rotvec(hs * self._seg_rotvec[s]))
            else:
                out[sel] = np.where(hs >= 1.0, q1[sel], q0[sel])
        return out


def _rotation_catmull_rom(interp: RotationInterpolator, alpha: float):
    """Quaternion Catmull-Rom tangents (rad/s): the translation formulas in each key's tangent
    space, with ``p_{i+1} - p_i -> log(q_i⁻¹ q_{i+1})`` and chords = angles."""
    d = interp._seg_rotvec  # (K-1, ..., 3)
    m = _catmull_rom_tangents(d, interp._dt, alpha,
                              lambda v: np.sqrt(np.sum(v * v, axis=-1, keepdims=True)))
    w_prev, w_next = interp._key_velocities()
    m[0] = w_next[0]
    m[-1] = w_prev[-1]
    return m, m.copy()


class _RotationTangents(RotationBezier):
    def __init__(self, times, rotations, *, clamp: bool = False, name=None):
        self.clamp = bool(clamp)
        super().__init__(times, rotations, None, None, name=name)

    def _limited(self, m_in, m_out):
        if not self.clamp:
            return m_in, m_out
        w_prev, w_next = self._key_velocities()
        return limit_tangents(m_in, m_out, w_prev, w_next)


class RotationCatmullRom(_RotationTangents):
    """Quaternion Catmull-Rom spline (the rotation counterpart of ``CatmullRom``).

    The tangent at each key is the Catmull-Rom formula applied in the key's tangent space
    (``p_{i+1} - p_i`` becomes ``log(q_i⁻¹ q_{i+1})``, chord lengths become angles), so
    ``alpha`` 0 / 0.5 / 1 give the uniform / centripetal / chordal variants; segments are
    spherical Bezier curves (De Casteljau with slerp). End keys take their segment's angular
    velocity.

    Continuity: C1 (continuous angular velocity). ``clamp=True`` limits the tangent magnitude
    per body-frame component (Fritsch–Carlson against the adjacent segments' angular
    velocities), which removes overshoot: rotations about one axis then stay between the keys.
    """

    continuity = "C1"

    def __init__(self, times, rotations, alpha: float = 0.0, *, clamp: bool = False, name=None):
        self.alpha = _catmull_rom_alpha(alpha, name)
        super().__init__(times, rotations, clamp=clamp, name=name)

    def _tangents(self):
        return self._limited(*_rotation_catmull_rom(self, self.alpha))


class RotationKochanekBartels(_TCB, _RotationTangents):
    """Kochanek–Bartels (TCB) spline for rotations: ``KochanekBartels``' tangents in each key's
    tangent space, segments as spherical Bezier curves.

    Continuity: C1 where ``continuity == 0``, C0 elsewhere. ``clamp=True`` limits tangents as
    ``RotationCatmullRom`` does.
    """

    continuity = "C1 where the continuity parameter is 0, else C0"

    def __init__(self, times, rotations, tension=0.0, continuity=0.0, bias=0.0, *,
                 clamp: bool = False, name=None):
        self._params = (tension, continuity, bias)
        super().__init__(times, rotations, clamp=clamp, name=name)

    def _tangents(self):
        m_in, m_out = _kb_tangents(self._seg_rotvec, self._dt, self.tension,
                                   self.continuity_parameter, self.bias)
        return self._limited(m_in, m_out)


class Squad(RotationInterpolator):
    """Spherical quadrangle interpolation (Shoemake 1985).

    ``squad(q_i, q_{i+1}, s_i, s_{i+1}, h) = slerp(slerp(q_i, q_{i+1}, h),
    slerp(s_i, s_{i+1}, h), 2h(1 - h))``. For evenly spaced keys the inner points are
    Shoemake's ``s_i = q_i exp(-(log(q_i⁻¹ q_{i+1}) + log(q_i⁻¹ q_{i-1})) / 4)``; for uneven
    spacing each key gets one inner point per side, chosen so the angular velocity at the key
    (the mean of its two segments' angular velocities) is the same on both sides. End keys use
    ``s = q`` (their segment's angular velocity).

    Continuity: C1. ``clamp=True`` limits the key angular velocities as ``RotationCatmullRom``
    does (no overshoot about a single axis).
    """

    continuity = "C1"

    def __init__(self, times, rotations, *, clamp: bool = False, name=None):
        self.clamp = bool(clamp)
        super().__init__(times, rotations, name=name)

    def _prepare(self):
        super()._prepare()
        q = self.values
        shape = (-1, *([1] * len(self.value_shape)))
        dt = self._dt.reshape(shape)
        w_prev, w_next = self._key_velocities()
        m = 0.5 * (w_prev + w_next)
        m[0] = w_next[0]
        m[-1] = w_prev[-1]
        if self.clamp:
            m, _ = limit_tangents(m, m, w_prev, w_next)
        self.tangents = m
        self.tangents.setflags(write=False)
        L = self._seg_rotvec
        s_out = _quat.mul(q[:-1], _quat.from_rotvec(0.5 * (m[:-1] * dt - L)))
        s_in = _quat.mul(q[1:], _quat.from_rotvec(0.5 * (L - m[1:] * dt)))
        self.inner = np.stack([s_out, s_in], axis=1)  # per segment (K-1, 2, ..., 4)
        self.inner.setflags(write=False)

    def _evaluate_compiled(self, seg, h, out):
        from .._kernels.interp import eval_squad

        eval_squad(self._flat(self.values, 1), self._flat(self._seg_rotvec, 1),
                   self._flat(self.inner, 2), seg, h, out)

    def _evaluate_numpy(self, seg, h):
        a = _quat.mul(self.values[seg], _quat.from_rotvec(h * self._seg_rotvec[seg]))
        b = _quat.slerp(self.inner[seg, 0], self.inner[seg, 1], h)
        return _quat.slerp(a, b, 2.0 * h * (1.0 - h))


# --- C2 rotation spline (the cumulative rotation-vector spline of scipy's RotationSpline) ------


def _skew(x):
    out = np.zeros((*x.shape[:-1], 3, 3))
    out[..., 0, 1] = -x[..., 2]
    out[..., 0, 2] = x[..., 1]
    out[..., 1, 0] = x[..., 2]
    out[..., 1, 2] = -x[..., 0]
    out[..., 2, 0] = -x[..., 1]
    out[..., 2, 1] = x[..., 0]
    return out


def _rate_to_rotvec_dot(r):
    """Matrices ``(..., 3, 3)`` taking angular rate to the rotation vector's derivative."""
    n = np.linalg.norm(r, axis=-1)
    big = n > 1e-4
    ns = np.where(big, n, 1.0)
    k = np.where(big, (1 - 0.5 * ns / np.tan(0.5 * ns)) / ns**2, 1 / 12 + n**2 / 720)
    S = _skew(r)
    return np.eye(3) + 0.5 * S + k[..., None, None] * (S @ S)


def _rotvec_dot_to_rate(r):
    n = np.linalg.norm(r, axis=-1)
    big = n > 1e-4
    ns = np.where(big, n, 1.0)
    k1 = np.where(big, (1 - np.cos(ns)) / ns**2, 0.5 - n**2 / 24)
    k2 = np.where(big, (ns - np.sin(ns)) / ns**3, 1 / 6 - n**2 / 120)
    S = _skew(r)
    return np.eye(3) - k1[..., None, None] * S + k2[..., None, None] * (S @ S)


def _accel_nonlinear(r, rdot):
    n = np.linalg.norm(r, axis=-1)
    dp = np.sum(r * rdot, axis=-1)[..., None]
    cp = np.cross(r, rdot)
    ccp = np.cross(r, cp)
    dccp = np.cross(rdot, cp)
    big = n > 1e-4
    ns = np.where(big, n, 1.0)
    k1 = np.where(big, (-ns * np.sin(ns) - 2 * (np.cos(ns) - 1)) / ns**4, 1 / 12 - n**2 / 180)
    k2 = np.where(big, (-2 * ns + 3 * np.sin(ns) - ns * np.cos(ns)) / ns**5,
                  -1 / 60 + n**2 / 12604)
    k3 = np.where(big, (ns - np.sin(ns)) / ns**3, 1 / 6 - n**2 / 120)
    return dp * (k1[..., None] * cp + k2[..., None] * ccp) + k3[..., None] * dccp


class RotationSpline(RotationInterpolator):
    """C2 interpolating rotation spline: continuous angular velocity and acceleration.

    On each segment ``q(t) = q_i exp(θ_i(t - t_i))`` with ``θ_i`` a cubic rotation vector
    (``θ_i(0) = 0``, ``θ_i(Δt_i) = log(q_i⁻¹ q_{i+1})``); the angular velocities at the interior
    keys are solved (block-tridiagonal system, iterated on its small non-linear term) so the
    angular acceleration is continuous. End angular velocities equal the end segments' mean
    velocity. This is the method of ``scipy.spatial.transform.RotationSpline`` (same boundary
    conditions), batched over ``...``, compiled, and iterated to a tighter tolerance (scipy
    stops after 10 iterations at 1e-9, which leaves visible acceleration jumps for large
    steps).

    Continuity: C2. Can overshoot (no clamp: limiting would break C2).
    """

    continuity = "C2"
    max_iterations = 100
    tolerance = 1e-13
    compiled = True  # False: the numpy reference solver (same results, slower)

    def _prepare(self):
        super()._prepare()
        K = self.n_keys
        S = self.value_shape[:-1]
        rv = np.ascontiguousarray(self._seg_rotvec.reshape(K - 1, -1, 3))  # (K-1, B, 3)
        dt = self._dt
        if K == 2:
            omega = rv / dt[:, None, None]
            rdot = omega.copy()
        elif self.compiled:
            from ._c2_kernel import solve_c2_rates

            omega = np.empty_like(rv)
            rdot = np.empty_like(rv)
            solve_c2_rates(rv, np.ascontiguousarray(dt), int(self.max_iterations),
                           float(self.tolerance), omega, rdot)
        else:
            omega, rdot = _solve_c2_numpy(rv, dt, self.max_iterations, self.tolerance)
        d = dt[:, None, None]
        c3 = (-2 * rv + d * omega + d * rdot) / d**3
        c2 = (3 * rv - 2 * d * omega - d * rdot) / d**2
        self._coeffs = np.stack([c3, c2, omega], axis=0).reshape(3, K - 1, *S, 3)
        last = (_rotvec_dot_to_rate(rv[-1]) @ rdot[-1][..., None])[..., 0]
        self.angular_velocities = np.concatenate([omega, last[None]]).reshape(K, *S, 3)
        self.angular_velocities.setflags(write=False)

    def _evaluate_compiled(self, seg, h, out):
        from .._kernels.interp import eval_cubic_rotvec

        eval_cubic_rotvec(self._flat(self.values, 1), self._flat(self._coeffs, 2), seg,
                          h * self._dt[seg], out)

    def _evaluate_numpy(self, seg, h):
        tau = h * self._bcast(self._dt[seg])
        c3, c2, c1 = self._coeffs[0][seg], self._coeffs[1][seg], self._coeffs[2][seg]
        theta = ((c3 * tau + c2) * tau + c1) * tau
        return _quat.mul(self.values[seg], _quat.from_rotvec(theta))


def _solve_c2_numpy(rv, dt, max_iterations, tolerance):
    """Reference (numpy) solver of the C2 spline's knot angular velocities.

    rv ``(S, B, 3)`` segment rotation vectors (S >= 2), dt ``(S,)``. Returns ``omega`` (the
    angular velocity at the start of each segment) and ``rdot`` (the rotation vector's
    derivative at the end of each segment), both ``(S, B, 3)``. Follows scipy's RotationSpline.
    """
    rates = rv / dt[:, None, None]
    A = _rate_to_rotvec_dot(rv)
    n = rv.shape[0] - 1  # interior keys
    A_inv = _rotvec_dot_to_rate(rv)
    first, last = rates[0], rates[-1]
    eye = np.eye(3)
    D = [4 * (1 / dt[r] + 1 / dt[r + 1]) * eye for r in range(n)]
    Lo = [None] + [2 * A_inv[r] / dt[r] for r in range(1, n)]
    Up = [2 * A[r + 1] / dt[r + 1] for r in range(n - 1)] + [None]
    b0 = 6 * (rv[:-1] / dt[:-1, None, None] ** 2 + rv[1:] / dt[1:, None, None] ** 2)
    b0[0] -= 2 / dt[0] * (A_inv[0] @ first[..., None])[..., 0]
    b0[-1] -= 2 / dt[-1] * (A[-1] @ last[..., None])[..., 0]
    # block Thomas factorisation (the matrix does not change between iterations)
    G, C = [], []
    for r in range(n):
        M = D[r] if r == 0 else D[r] - Lo[r] @ C[r - 1]
        Gr = np.linalg.inv(M)
        G.append(Gr)
        C.append(None if Up[r] is None else Gr @ Up[r])

    def solve(b):
        y = []
        for r in range(n):
            rhs = b[r] if r == 0 else b[r] - (Lo[r] @ y[r - 1][..., None])[..., 0]
            y.append((G[r] @ rhs[..., None])[..., 0])
        x = [None] * n
        x[-1] = y[-1]
        for r in range(n - 2, -1, -1):
            x[r] = y[r] - (C[r] @ x[r + 1][..., None])[..., 0]
        return np.stack(x)

    w = rates.copy()  # w[k] = angular velocity at key k + 1; w[-1] fixed (last key)
    for _ in range(max_iterations):
        rdot = (A @ w[..., None])[..., 0]
        new = solve(b0 - _accel_nonlinear(rv[:-1], rdot[:-1]))
        delta = np.abs(new - w[:-1])
        w[:-1] = new
        if np.all(delta <= tolerance * (1 + np.abs(new))):
            break
    rdot = (A @ w[..., None])[..., 0]
    omega = np.concatenate([first[None], w[:-1]])
    return omega, rdot
