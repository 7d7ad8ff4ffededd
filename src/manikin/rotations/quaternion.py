"""Quaternion algebra on arrays of shape ``(..., 4)``.

Convention: ``(w, x, y, z)``, Hamilton product (``i j = k``), unit quaternions for rotations.
``quat_multiply(a, b)`` applies ``b`` first, then ``a`` (column vectors, like matrices).
Every function broadcasts over leading dimensions and keeps float32 when given float32.
"""

from __future__ import annotations

import numpy as np

from ._checks import as_float_array, check_last, flatten_batch, kernels


def _eps(q: np.ndarray) -> float:
    return float(np.finfo(q.dtype).eps)


def quat_identity(shape: tuple[int, ...] = (), dtype=np.float64) -> np.ndarray:
    """Identity rotation(s) ``(*shape, 4)``."""
    q = np.zeros((*shape, 4), dtype=dtype)
    q[..., 0] = 1.0
    return q


def quat_scale(q, s) -> np.ndarray:
    """Scalar multiple ``s q``; ``s`` broadcasts against ``q[..., 0]``."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    return q * np.asarray(s, dtype=q.dtype)[..., None]


def quat_add(a, b) -> np.ndarray:
    """Sum ``a + b`` (not a rotation in general)."""
    a = check_last(as_float_array(a, "a"), 4, "a")
    b = check_last(as_float_array(b, "b"), 4, "b")
    return a + b


def quat_dot(a, b) -> np.ndarray:
    """Dot product ``(...,)``; ``|dot|`` is ``cos(angle / 2)`` between two unit rotations."""
    a = check_last(as_float_array(a, "a"), 4, "a")
    b = check_last(as_float_array(b, "b"), 4, "b")
    return np.sum(a * b, axis=-1)


def quat_norm(q) -> np.ndarray:
    """Euclidean norm ``(...,)``."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    return np.sqrt(np.sum(q * q, axis=-1))


def quat_normalize(q) -> np.ndarray:
    """Unit quaternion(s); raises ``ShapeError`` for a zero or non-finite quaternion."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    n = np.sqrt(np.sum(q * q, axis=-1, keepdims=True))
    if not np.all(np.isfinite(n)) or np.any(n <= 0):
        from ..errors import ShapeError

        raise ShapeError("q: cannot normalise a zero or non-finite quaternion")
    return q / n


def quat_conjugate(q) -> np.ndarray:
    """Conjugate ``(w, -x, -y, -z)``; the inverse rotation of a unit quaternion."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    out = -q
    out[..., 0] = q[..., 0]
    return out


def quat_inverse(q) -> np.ndarray:
    """Multiplicative inverse ``conj(q) / |q|^2`` (for any non-zero quaternion)."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    return quat_conjugate(q) / np.sum(q * q, axis=-1, keepdims=True)


def quat_multiply(a, b) -> np.ndarray:
    """Hamilton product ``a b`` ``(..., 4)``; shapes broadcast.

    Convention: ``i j = k``; as a rotation, ``b`` is applied first, then ``a``
    (``quat_apply(a b, p) == quat_apply(a, quat_apply(b, p))``), like ``A @ B`` on matrices.
    """
    return _pairwise("multiply", (a, "a", 4), (b, "b", 4), 4)


def quat_apply(q, v) -> np.ndarray:
    """Rotate point(s) ``v (..., 3)`` by unit ``q (..., 4)``: the vector part of ``q (0, v) q⁻¹``.

    Shapes broadcast (one rotation, many points or the reverse).

    Convention: active rotation of column vectors, equal to ``matrix_from_quat(q) @ v``.
    """
    return _pairwise("apply", (q, "q", 4), (v, "v", 3), 3)


def _pairwise(kernel: str, first, second, width: int) -> np.ndarray:
    """The batch kernel ``kernel`` over two broadcast arguments, each ``(value, name, last
    dimension)``, into ``(..., width)``: the shapes checked and flattened, the kernel run."""
    a, b = (check_last(as_float_array(x, name), n, name) for x, name, n in (first, second))
    shape, dtype, (fa, fb) = flatten_batch((a, 1, first[1]), (b, 1, second[1]))
    out = np.empty((fa.shape[0], width), dtype)
    getattr(kernels(), kernel)(fa, fb, out)
    return out.reshape((*shape, width))


def quat_canonical(q) -> np.ndarray:
    """The same rotation with ``w >= 0`` (ties broken on the first non-zero component)."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    first = np.take_along_axis(q, np.argmax(q != 0, axis=-1)[..., None], axis=-1)
    flip = (q[..., :1] < 0) | ((q[..., :1] == 0) & (first < 0))
    return np.where(flip, -q, q)


def quat_from_axis_angle(axis, angle) -> np.ndarray:
    """Unit quaternion ``(..., 4)``: rotation by ``angle (...,)`` radians about ``axis (..., 3)``.

    The axis is normalised here; axis and angle broadcast.

    Convention: right-handed about the axis; ``q = (cos ψ/2, sin ψ/2 u)``, wxyz.
    """
    axis = check_last(as_float_array(axis, "axis"), 3, "axis")
    angle = np.asarray(angle, dtype=axis.dtype)
    n = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(n <= 0) or not np.all(np.isfinite(n)):
        from ..errors import ShapeError

        raise ShapeError("axis: expected a non-zero finite vector")
    half = 0.5 * angle[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis / n], axis=-1)


def quat_to_axis_angle(q) -> tuple[np.ndarray, np.ndarray]:
    """Axis ``(..., 3)`` (unit) and angle ``(...,)`` in ``[0, π]`` of quaternion ``q (..., 4)``.

    ``q`` and ``-q`` give the same result; for the identity the axis is ``(1, 0, 0)``.

    Convention: the inverse of :func:`quat_from_axis_angle` (wxyz, right-handed).
    """
    q = quat_canonical(q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    tiny = s <= _eps(q)
    safe = np.where(tiny, 1.0, s)[..., None]
    axis = np.where(tiny[..., None], np.array([1.0, 0.0, 0.0], dtype=q.dtype), v / safe)
    return axis, angle


def quat_angle(q) -> np.ndarray:
    """Rotation angle ``(...,)`` of unit ``q`` in ``[0, π]`` (robust near 0 and π)."""
    q = check_last(as_float_array(q, "q"), 4, "q")
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def quat_angle_between(a, b) -> np.ndarray:
    """Angle ``(...,)`` of the rotation taking unit ``a`` to unit ``b``, in ``[0, π]``."""
    return quat_angle(quat_multiply(quat_conjugate(a), b))


def quat_slerp(a, b, t) -> np.ndarray:
    """Spherical linear interpolation of unit ``a``, ``b`` ``(..., 4)`` along the shortest arc.

    ``t`` (0 gives ``a``, 1 gives ``b``) broadcasts over ``(...,)``. The half-angle is
    ``2 atan2(|a - b|, |a + b|)``, accurate at every angle (no ``arccos`` near 1).

    Convention: wxyz; ``b`` is replaced by ``-b`` when ``a · b < 0`` (shortest arc).
    """
    a = check_last(as_float_array(a, "a"), 4, "a")
    b = check_last(as_float_array(b, "b"), 4, "b")
    t = np.asarray(t, dtype=a.dtype)[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0, -b, b)
    theta = 2.0 * np.arctan2(np.linalg.norm(a - b, axis=-1, keepdims=True),
                             np.linalg.norm(a + b, axis=-1, keepdims=True))
    s = np.sin(theta)
    small = s < 1e3 * _eps(a)
    s_safe = np.where(small, 1.0, s)
    wa = np.where(small, 1.0 - t, np.sin((1.0 - t) * theta) / s_safe)
    wb = np.where(small, t, np.sin(t * theta) / s_safe)
    out = wa * a + wb * b
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def quat_compose(*quats) -> np.ndarray:
    """Composition ``q1 q2 ... qn`` of several rotations: ``qn`` applied first, ``q1`` last."""
    if not quats:
        raise TypeError("quat_compose: expected at least one quaternion")
    out = check_last(as_float_array(quats[0], "q"), 4, "q")
    for q in quats[1:]:
        out = quat_multiply(out, q)
    return out


def quat_from_rotvec(rotvec) -> np.ndarray:
    """Unit quaternion ``(..., 4)`` from rotation vector(s) ``(..., 3)`` (axis × angle, radians).

    The exponential map; a Taylor series near 0 keeps it exact for tiny angles.

    Convention: the rotation is right-handed about ``rotvec / |rotvec|`` by ``|rotvec|``;
    wxyz output, ``w >= 0`` for angles up to π.
    """
    v = check_last(as_float_array(rotvec, "rotvec"), 3, "rotvec")
    shape, dtype, (fv,) = flatten_batch((v, 1, "rotvec"))
    out = np.empty((fv.shape[0], 4), dtype)
    kernels().quat_from_rotvec(fv, out)
    return out.reshape((*shape, 4))


def rotvec_from_quat(q) -> np.ndarray:
    """Rotation vector ``(..., 3)`` (axis × angle, angle in ``[0, π]``) of quaternion ``q``.

    The logarithmic map; ``q`` is normalised and made canonical (``w >= 0``) first, so ``q`` and
    ``-q`` give the same vector. Exact near 0 (Taylor series) and stable near π.

    Convention: wxyz input; the inverse of :func:`quat_from_rotvec` (up to the sign of ``q``).
    """
    q = check_last(as_float_array(q, "q"), 4, "q")
    shape, dtype, (fq,) = flatten_batch((q, 1, "q"))
    out = np.empty((fq.shape[0], 3), dtype)
    if kernels().rotvec_from_quat(fq, out):
        from ..errors import ShapeError

        raise ShapeError("q: expected non-zero finite quaternions")
    return out.reshape((*shape, 3))


def quat_from_xyzw(xyzw) -> np.ndarray:
    """Our wxyz from ``(x, y, z, w)`` order ``(..., 4)``.

    Convention: for data from scipy, three.js, glTF and Unity, which store the scalar last.
    """
    q = check_last(as_float_array(xyzw, "xyzw"), 4, "xyzw")
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def quat_to_xyzw(q) -> np.ndarray:
    """``(x, y, z, w)`` order ``(..., 4)`` from our wxyz, for scipy / three.js / glTF / Unity.

    Convention: the inverse of :func:`quat_from_xyzw`.
    """
    q = check_last(as_float_array(q, "q"), 4, "q")
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def quat_continuous(q) -> np.ndarray:
    """The same rotations with signs flipped along axis 0 so consecutive quaternions have a
    non-negative dot product (no sign jumps along a track). ``q`` is ``(K, ..., 4)``; a copy."""
    out = np.array(check_last(as_float_array(q, "q"), 4, "q"), copy=True)
    if out.shape[0] < 2:
        return out
    # flipping key k flips both dots next to it: key k's sign is the product of the dots' up to k
    d = np.sum(out[1:] * out[:-1], axis=-1)
    out[1:] *= np.cumprod(np.where(d < 0, -1.0, 1.0), axis=0)[..., None]
    return out
