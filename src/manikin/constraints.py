"""Joint limits: project a joint's local rotation onto the set its limits allow.

A joint's local rotation is ``rest * motion`` (see ``skeleton.py``); limits constrain ``motion =
rest⁻¹ * local``, so a rest rotation near π never shifts a limit. Per kind of joint:

- ``fixed`` (and ``prismatic``): the motion is the identity;
- ``hinge``: the twist of the motion about the hinge axis, clamped to ``[lower, upper]``;
- ``universal``: the two angles of the intrinsic 2-axis decomposition (``axes`` order), clamped;
- ``ball`` / ``free`` with per-axis ranges: an Euler box, intrinsic angles in the joint's ``axes``
  order, each clamped (of the two Euler solutions the one nearer the box is used);
- ``ball`` / ``free`` with a swing cone and/or twist range: the swing-twist decomposition about
  ``twist_axes``, the swing angle clamped to the cone (its direction kept), the twist clamped. When
  a joint has both an Euler box and a cone, the box is applied first, then the cone and twist.

Angles are clamped on the circle: an angle outside ``[lower, upper]`` goes to the bound nearer
along the circle, and ranges reaching past ±π are honoured (``[-200°, 200°]`` allows everything),
so negative ranges and limits at ±180° behave (the classic three.js CCD limit bugs).

Convention: wxyz Hamilton quaternions, ``a * b`` applies ``b`` first, radians.
"""

from __future__ import annotations

import numpy as np

from .errors import ShapeError

#: How a joint's rotation is parameterised by the kernels.
MODE_NONE = 0  # no rotational freedom (fixed, prismatic) or not moved by IK
MODE_EULER = 1  # 1 to 3 intrinsic angles about ``axes`` (hinge, universal, ball with a box)
MODE_BALL = 2  # any rotation, limited by an optional swing cone + twist (and box)


def joint_modes(skeleton) -> tuple[np.ndarray, np.ndarray]:
    """``(modes (J,) int64, has_box (J,) bool)``: how each joint's rotation is parameterised.

    ``MODE_EULER`` joints are described by ``n_axes`` angles; ``MODE_BALL`` joints (unlimited
    balls, cone + twist balls) by their quaternion; ``has_box`` marks ``MODE_BALL`` joints that
    also carry finite per-axis (Euler box) limits.
    """
    from .skeleton import cached

    return cached(skeleton, "constraints.joint_modes", lambda: _joint_modes(skeleton))


def _joint_modes(skeleton) -> tuple[np.ndarray, np.ndarray]:
    J = len(skeleton.names)
    modes = np.zeros(J, np.int64)
    has_box = np.zeros(J, np.bool_)
    for j, kind in enumerate(skeleton.kinds):
        if kind in ("hinge", "universal"):
            modes[j] = MODE_EULER
        elif kind in ("ball", "free"):
            box = bool(np.any(np.isfinite(skeleton.lower[j])) or
                       np.any(np.isfinite(skeleton.upper[j])))
            cone = bool(np.isfinite(skeleton.swing[j]) or np.isfinite(skeleton.twist_lower[j])
                        or np.isfinite(skeleton.twist_upper[j]))
            if box and not cone:
                modes[j] = MODE_EULER
            else:
                modes[j] = MODE_BALL
                has_box[j] = box
    modes.setflags(write=False)
    has_box.setflags(write=False)
    return modes, has_box


# ---- compiled kernels (in ``_kernels/limits.py``; loaded on first use) --------------------

#: The scalar kernels the IK kernels import from here under their former names.
_KERNEL_NAMES = {
    "qmul": ("quat", "q_mul"), "qrot": ("quat", "q_rotate"), "qaxis": ("quat", "q_axis"),
    "qexp": ("quat", "q_exp"), "qlog": ("quat", "q_log"), "wrap_angle": ("quat", "wrap_angle"),
    "clamp_angle": ("limits", "clamp_angle"), "euler_from_motion": ("limits", "euler_from_motion"),
    "motion_from_euler": ("limits", "motion_from_euler"),
    "clamp_euler": ("limits", "clamp_euler"),
    "project_euler_motion": ("limits", "project_euler_motion"),
    "project_swing_twist": ("limits", "project_swing_twist"),
    "project_motion": ("limits", "project_motion"),
}


def __getattr__(name):
    if name in _KERNEL_NAMES:
        import importlib

        module, attr = _KERNEL_NAMES[name]
        return getattr(importlib.import_module(f"._kernels.{module}", __package__), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _limits():
    from ._kernels import limits

    return limits


# ---- public API ---------------------------------------------------------------------------

def _check_rotations(skeleton, rotations, name="rotations"):
    try:
        a = np.asarray(rotations, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError(f"{name}: expected a numeric array of shape (..., J, 4)") from None
    J = len(skeleton.names)
    if a.ndim < 2 or a.shape[-2:] != (J, 4):
        raise ShapeError(f"{name}: expected (..., {J}, 4), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ShapeError(f"{name}: values must be finite")
    n = np.linalg.norm(a, axis=-1)
    if np.any(n < 1e-12):
        raise ShapeError(f"{name}: zero quaternion")
    return a


def project_rotations(skeleton, rotations):
    """Project local rotations onto the joints' limits.

    rotations: ``(..., J, 4)`` local wxyz rotations (rest included).
    Returns ``(projected (..., J, 4), at_limit (..., J) bool)``; ``at_limit`` marks joints that
    sit on (or were moved onto) a limit. Rotations already inside their limits come back
    unchanged (up to normalisation); the dtype of the input is kept (float32 stays float32).
    """
    dtype = np.asarray(rotations).dtype
    a = _check_rotations(skeleton, rotations)
    modes, has_box = joint_modes(skeleton)
    batch = a.shape[:-2]
    J = a.shape[-2]
    flat = np.ascontiguousarray(a.reshape(-1, J, 4))
    out = np.empty_like(flat)
    hit = np.zeros(flat.shape[:2], np.bool_)
    _limits().project_batch(flat, skeleton.rest_rotations, modes, has_box, skeleton.axes,
                   skeleton.n_axes, skeleton.lower, skeleton.upper, skeleton.swing,
                   skeleton.twist_lower, skeleton.twist_upper, skeleton.twist_axes, out, hit)
    out = out.reshape(*batch, J, 4)
    if dtype == np.float32:
        out = out.astype(np.float32)
    return out, hit.reshape(*batch, J)


def within_limits(skeleton, rotations, atol: float = 1e-6) -> np.ndarray:
    """``(..., J)`` bool: each rotation is inside its joint's limits (within ``atol`` radians)."""
    a = _check_rotations(skeleton, rotations)
    p, _ = project_rotations(skeleton, a)
    d = np.abs(np.sum(p * a, axis=-1)) / np.linalg.norm(a, axis=-1)
    angle = 2.0 * np.arccos(np.clip(d, -1.0, 1.0))
    return angle <= atol


def coordinates_from_rotations(skeleton, rotations) -> np.ndarray:
    """Joint coordinates ``(..., J, 3)`` of local rotations, the view the IK solvers use.

    Euler-type joints (hinge, universal, ball with per-axis ranges): the intrinsic angles about
    the joint's axes (unused slots 0). Other balls: the rotation vector of the motion. Fixed
    joints: zeros. Motion is relative to the rest rotation.
    """
    a = _check_rotations(skeleton, rotations)
    modes, _ = joint_modes(skeleton)
    J = a.shape[-2]
    flat = np.ascontiguousarray(a.reshape(-1, J, 4))
    flat = flat / np.linalg.norm(flat, axis=-1, keepdims=True)
    out = np.empty((flat.shape[0], J, 3))
    _limits().coordinates_batch(flat, skeleton.rest_rotations, modes, skeleton.axes,
                                skeleton.n_axes, out)
    return out.reshape(*a.shape[:-2], J, 3)


def rotations_from_coordinates(skeleton, coordinates) -> np.ndarray:
    """Local rotations ``(..., J, 4)`` from joint coordinates ``(..., J, 3)`` (inverse of
    ``coordinates_from_rotations``; no limits applied)."""
    try:
        c = np.asarray(coordinates, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError("coordinates: expected a numeric array of shape (..., J, 3)") from None
    J = len(skeleton.names)
    if c.ndim < 2 or c.shape[-2:] != (J, 3):
        raise ShapeError(f"coordinates: expected (..., {J}, 3), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ShapeError("coordinates: values must be finite")
    modes, _ = joint_modes(skeleton)
    flat = np.ascontiguousarray(c.reshape(-1, J, 3))
    out = np.empty((flat.shape[0], J, 4))
    _limits().rotations_batch(flat, skeleton.rest_rotations, modes, skeleton.axes,
                              skeleton.n_axes, out)
    return out.reshape(*c.shape[:-2], J, 4)


def axis_counts(skeleton) -> np.ndarray:
    """``(J,) int64``: how many rotational axes (joint coordinates) each joint turns about:
    ``n_axes``, and 0 for fixed and prismatic joints."""
    from .skeleton import cached

    def build():
        n = np.where(np.isin(np.asarray(skeleton.kinds), ("fixed", "prismatic")), 0,
                     np.asarray(skeleton.n_axes, dtype=np.int64)).astype(np.int64)
        n.setflags(write=False)
        return n

    return cached(skeleton, "constraints.axis_counts", build)


def nearest_coordinates(skeleton, joints, rotations, previous=None) -> np.ndarray:
    """Per-axis joint coordinates ``(n, 3)`` of joints ``joints (n,)`` from their local
    ``rotations (n, 4)``, the decomposition nearest ``previous (n, 3)`` angles (default 0).

    Every joint with axes (``axis_counts``; any kind, limited or not) is decomposed into
    intrinsic angles about its ``axes`` (``_kernels.limits.euler_from_motion``, the
    decomposition the limits use): one axis, the twist about it; two, the projection onto
    them; three, both Euler branches, of which the one nearest ``previous`` is taken. Each angle
    is the turn ``+ 2πk`` nearest its previous value, so a continuous motion gives continuous
    angles. Unused slots are 0. Radians; the rotation is not limited.
    """
    joints = np.asarray(joints, dtype=np.int64).reshape(-1)
    n = len(joints)
    q = np.asarray(rotations, dtype=np.float64).reshape(n, 4)
    prev = np.zeros((n, 3)) if previous is None else \
        np.asarray(previous, dtype=np.float64).reshape(n, 3)
    from .rotations.quaternion import quat_conjugate, quat_multiply

    motion = quat_multiply(quat_conjugate(np.asarray(skeleton.rest_rotations)[joints]), q)
    motion = motion / np.linalg.norm(motion, axis=-1, keepdims=True)
    k = axis_counts(skeleton)[joints]
    raw = np.zeros((n, 6))
    euler = _limits().euler_from_motion
    axes = skeleton.axes
    for i in np.flatnonzero(k > 0):
        m = motion[i]
        euler(float(m[0]), float(m[1]), float(m[2]), float(m[3]), axes[joints[i]],
              int(k[i]), raw[i])
    used = np.arange(3)[None, :] < k[:, None]
    two_pi = 2.0 * np.pi

    def near(c):
        c = np.where(used, c + two_pi * np.round((prev - c) / two_pi), 0.0)
        return c, np.sum(np.where(used, c - prev, 0.0) ** 2, axis=1)

    best, cost = near(raw[:, :3])
    other, other_cost = near(raw[:, 3:])
    take = (k == 3) & (other_cost < cost)
    return np.where(take[:, None], other, best)


def clamp_coordinates(skeleton, joints, coordinates) -> np.ndarray:
    """Per-axis joint coordinates ``(n, 3)`` of joints ``joints (n,)`` moved into their
    per-axis ranges the way every limit here is applied: on the circle
    (``_kernels.limits.clamp_angle``: an angle inside stays, one outside goes to the bound
    nearer along the circle, a range of 2π or more allows every angle). Unused slots become 0."""
    joints = np.asarray(joints, dtype=np.int64).reshape(-1)
    a = np.array(coordinates, dtype=np.float64).reshape(len(joints), 3)
    k = axis_counts(skeleton)[joints]
    lo = np.asarray(skeleton.lower, dtype=np.float64)[joints]
    hi = np.asarray(skeleton.upper, dtype=np.float64)[joints]
    used = np.arange(3)[None, :] < k[:, None]
    a[~used] = 0.0
    outside = used & ~((lo <= a) & (a <= hi))
    if np.any(outside):
        clamp = _limits().clamp_angle
        for i, d in zip(*np.nonzero(outside), strict=True):
            a[i, d] = clamp(float(a[i, d]), float(lo[i, d]), float(hi[i, d]))
    return a


def random_rotations(skeleton, n: int | None = None, seed=None) -> np.ndarray:
    """Random local rotations inside every joint's limits: ``(J, 4)``, or ``(n, J, 4)``.

    Euler-type joints: each angle uniform in its range (``[-π, π]`` where open). Cone + twist
    balls: swing direction uniform, swing angle uniform in ``[0, cone]``, twist uniform in its
    range. Unlimited balls: uniform rotations. ``seed`` is anything ``np.random.default_rng``
    takes (or a Generator).
    """
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    modes, has_box = joint_modes(skeleton)
    N = 1 if n is None else int(n)
    J = len(skeleton.names)
    coords = np.zeros((N, J, 3))
    quats = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (N, J, 1))
    for j in range(J):
        k = int(skeleton.n_axes[j])
        if modes[j] == MODE_EULER:
            lo = np.where(np.isfinite(skeleton.lower[j, :k]), skeleton.lower[j, :k], -np.pi)
            hi = np.where(np.isfinite(skeleton.upper[j, :k]), skeleton.upper[j, :k], np.pi)
            lo = np.minimum(lo, hi)
            coords[:, j, :k] = rng.uniform(lo, hi, size=(N, k))
        elif modes[j] == MODE_BALL:
            t = skeleton.twist_axes[j]
            cone = min(float(skeleton.swing[j]), np.pi)
            tlo = max(float(skeleton.twist_lower[j]), -np.pi)
            thi = min(float(skeleton.twist_upper[j]), np.pi)
            tlo = min(tlo, thi)
            d = rng.normal(size=(N, 3))
            d -= (d @ t)[:, None] * t
            d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
            sw = rng.uniform(0.0, cone, size=N)
            tw = rng.uniform(tlo, thi, size=N)
            s = np.concatenate([np.cos(sw / 2)[:, None], np.sin(sw / 2)[:, None] * d], axis=1)
            q = np.concatenate([np.cos(tw / 2)[:, None], np.sin(tw / 2)[:, None] * t], axis=1)
            from .rotations.quaternion import quat_multiply

            quats[:, j] = quat_multiply(s, q)
    rot = rotations_from_coordinates(skeleton, coords)
    ball = modes == MODE_BALL
    if np.any(ball):
        from .rotations.quaternion import quat_multiply

        rest = skeleton.rest_rotations[ball]
        rot[:, ball] = quat_multiply(rest, quats[:, ball])
        rot, _ = project_rotations(skeleton, rot)  # the Euler box of cone joints, if any
    return rot[0] if n is None else rot
