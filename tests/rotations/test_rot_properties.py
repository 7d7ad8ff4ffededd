"""Property tests over batch shapes (), (1,), (3, 1, 2), float32 / float64, and uniform,
near-identity and near-180° samples."""

import numpy as np
from helpers.rotation_checks import (
    DTYPES,
    SHAPES,
    assert_same_rotation,
    random_quats,
    samples,
    tol,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from manikin.rotations import (
    EULER_SEQUENCES,
    cartesian_from_cylindrical,
    cartesian_from_polar,
    cartesian_from_spherical,
    cylindrical_from_cartesian,
    euler_from_matrix,
    euler_from_quat,
    matrix_from_axis_angle,
    matrix_from_euler,
    matrix_from_quat,
    matrix_from_rotvec,
    polar_from_cartesian,
    quat_add,
    quat_angle,
    quat_angle_between,
    quat_apply,
    quat_canonical,
    quat_compose,
    quat_conjugate,
    quat_dot,
    quat_from_axis_angle,
    quat_from_euler,
    quat_from_matrix,
    quat_from_rotvec,
    quat_from_xyzw,
    quat_identity,
    quat_inverse,
    quat_multiply,
    quat_norm,
    quat_normalize,
    quat_scale,
    quat_slerp,
    quat_to_axis_angle,
    quat_to_xyzw,
    rotvec_from_matrix,
    rotvec_from_quat,
    spherical_from_cartesian,
    swing_twist,
    twist_angle,
)

ALL_SEQS = [s for s0 in EULER_SEQUENCES for s in (s0, s0.lower())]
EXAMPLES = settings(max_examples=60, deadline=None)


def _setup(sample):
    shape, dtype, kind, seed = sample
    rng = np.random.default_rng(seed)
    return shape, dtype, rng, random_quats(rng, shape, dtype, kind)


@EXAMPLES
@given(samples)
def test_matrix_round_trip(sample):
    shape, dtype, rng, q = _setup(sample)
    m = matrix_from_quat(q)
    assert m.shape == (*shape, 3, 3) and m.dtype == dtype
    eye = np.broadcast_to(np.eye(3), m.shape)
    np.testing.assert_allclose(m @ np.swapaxes(m, -1, -2), eye, atol=5 * tol(dtype))
    back = quat_from_matrix(m)
    assert back.dtype == dtype and back.shape == q.shape
    assert np.all(back[..., 0] >= 0)
    assert_same_rotation(back, q, 5 * tol(dtype))


@EXAMPLES
@given(samples)
def test_rotvec_round_trip(sample):
    shape, dtype, rng, q = _setup(sample)
    v = rotvec_from_quat(q)
    assert v.shape == (*shape, 3) and v.dtype == dtype
    assert np.all(np.linalg.norm(v, axis=-1) <= np.pi + 1e-6)
    back = quat_from_rotvec(v)
    assert back.dtype == dtype
    assert_same_rotation(back, q, 5 * tol(dtype))
    assert_same_rotation(quat_from_matrix(matrix_from_rotvec(v)), q, 5 * tol(dtype))
    assert rotvec_from_matrix(matrix_from_quat(q)).dtype == dtype
    # exp then log is the identity on the open ball of radius π
    d = rng.standard_normal((*shape, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    w = (d * rng.uniform(0, np.pi - 1e-2, (*shape, 1))).astype(dtype)
    np.testing.assert_allclose(rotvec_from_quat(quat_from_rotvec(w)), w, atol=5 * tol(dtype))


@EXAMPLES
@given(samples, st.sampled_from(ALL_SEQS))
def test_euler_round_trip(sample, seq):
    shape, dtype, rng, q = _setup(sample)
    e = euler_from_quat(q, seq)
    assert e.shape == (*shape, 3) and e.dtype == dtype
    back = quat_from_euler(e, seq)
    assert back.dtype == dtype
    # scipy's rule inside the lock band (1e-7 rad, 1e-6 for float32) costs up to that much
    band = 1e-7 if dtype == np.float64 else 1e-6
    assert_same_rotation(back, q, band + 5 * tol(dtype))
    exact = quat_from_euler(euler_from_quat(q, seq, gimbal_tolerance=0.0), seq)
    assert_same_rotation(exact, q, 5 * tol(dtype))
    assert euler_from_matrix(matrix_from_quat(q), seq).dtype == dtype
    assert matrix_from_euler(e, seq).dtype == dtype


@EXAMPLES
@given(samples)
def test_algebra_identities(sample):
    shape, dtype, rng, q = _setup(sample)
    p = random_quats(rng, shape, dtype)
    t = tol(dtype)
    ident = quat_identity(shape, dtype)
    assert_same_rotation(quat_multiply(q, quat_inverse(q)), ident, 5 * t)
    assert_same_rotation(quat_multiply(quat_conjugate(q), q), ident, 5 * t)
    np.testing.assert_allclose(quat_norm(q), 1.0, atol=5 * t)
    # |p q| = |p| |q| for any quaternions; the norm of a scalar multiple
    s = np.asarray(rng.uniform(0.5, 2.0, shape), dtype=dtype)
    np.testing.assert_allclose(quat_norm(quat_multiply(quat_scale(q, s), p)), s, rtol=10 * t)
    np.testing.assert_allclose(quat_normalize(quat_scale(q, s)), q, atol=5 * t)
    np.testing.assert_allclose(quat_dot(q, q), 1.0, atol=5 * t)
    np.testing.assert_allclose(quat_add(q, p) - p, q, atol=5 * t)
    # associativity and composition of actions (b first)
    r = random_quats(rng, shape, dtype)
    np.testing.assert_allclose(quat_multiply(quat_multiply(q, p), r),
                               quat_multiply(q, quat_multiply(p, r)), atol=10 * t)
    np.testing.assert_allclose(quat_compose(q, p, r), quat_multiply(q, quat_multiply(p, r)),
                               atol=10 * t)
    v = rng.standard_normal((*shape, 3)).astype(dtype)
    qp = quat_multiply(q, p)
    np.testing.assert_allclose(quat_apply(qp, v), quat_apply(q, quat_apply(p, v)), atol=20 * t)
    np.testing.assert_allclose(quat_apply(q, v), (matrix_from_quat(q) @ v[..., None])[..., 0],
                               atol=20 * t)
    np.testing.assert_allclose(np.linalg.norm(quat_apply(q, v), axis=-1),
                               np.linalg.norm(v, axis=-1), rtol=20 * t)
    # q p q⁻¹ with the full product equals quat_apply
    pure = np.concatenate([np.zeros((*shape, 1), dtype), v], -1)
    qvq = quat_multiply(quat_multiply(q, pure), quat_inverse(q))
    np.testing.assert_allclose(qvq[..., 1:], quat_apply(q, v), atol=20 * t)
    for out in (qp, quat_inverse(q), quat_conjugate(q), quat_canonical(q), quat_dot(q, p),
                quat_norm(q), quat_apply(q, v), quat_scale(q, s), quat_add(q, p)):
        assert out.dtype == dtype


@EXAMPLES
@given(samples)
def test_axis_angle_and_rodrigues(sample):
    shape, dtype, rng, q = _setup(sample)
    axis, angle = quat_to_axis_angle(q)
    assert axis.dtype == dtype and angle.dtype == dtype
    assert axis.shape == (*shape, 3) and angle.shape == shape
    assert np.all((angle >= 0) & (angle <= np.pi))
    np.testing.assert_allclose(angle, quat_angle(q), atol=5 * tol(dtype))
    assert_same_rotation(quat_from_axis_angle(axis, angle), q, 10 * tol(dtype))
    m = matrix_from_axis_angle(axis, angle)
    assert m.dtype == dtype
    np.testing.assert_allclose(m, matrix_from_quat(q), atol=10 * tol(dtype))


@EXAMPLES
@given(samples)
def test_slerp_endpoints_and_angles(sample):
    shape, dtype, rng, q = _setup(sample)
    p = random_quats(rng, shape, dtype)
    assert_same_rotation(quat_slerp(q, p, 0.0), q, 5 * tol(dtype))
    assert_same_rotation(quat_slerp(q, p, 1.0), p, 5 * tol(dtype))
    mid = quat_slerp(q, p, 0.5)
    assert mid.dtype == dtype
    total = quat_angle_between(q, p)
    np.testing.assert_allclose(quat_angle_between(q, mid), total / 2, atol=1e-3 if
                               dtype == np.float32 else 1e-7)


@EXAMPLES
@given(samples)
def test_swing_twist_properties(sample):
    shape, dtype, rng, q = _setup(sample)
    axis = rng.standard_normal((*shape, 3)).astype(dtype)
    swing, twist = swing_twist(q, axis)
    assert swing.dtype == dtype and twist.dtype == dtype
    assert swing.shape == q.shape and twist.shape == q.shape
    u = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    t = 20 * tol(dtype)
    np.testing.assert_allclose(quat_multiply(swing, twist), quat_canonical(q), atol=t)
    # twist about the axis, swing perpendicular to it
    tv = twist[..., 1:]
    np.testing.assert_allclose(np.cross(tv, u), 0.0, atol=t)
    np.testing.assert_allclose(np.sum(swing[..., 1:] * u, -1), 0.0, atol=t)
    assert np.all(swing[..., 0] >= -t) and np.all(twist[..., 0] >= -t)
    ang = twist_angle(q, axis)
    assert ang.dtype == dtype and ang.shape == shape
    pi = dtype(np.pi)
    assert np.all((ang > -pi) & (ang <= pi))
    assert_same_rotation(quat_from_axis_angle(u, ang), twist, t)


def test_swing_twist_broadcasts_axis():
    rng = np.random.default_rng(0)
    q = random_quats(rng, (5, 2))
    axes = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    s, t = swing_twist(q, axes)
    assert s.shape == (5, 2, 4)
    s1, t1 = swing_twist(q[:, 1], axes[1])
    np.testing.assert_array_equal(s[:, 1], s1)
    np.testing.assert_array_equal(t[:, 1], t1)
    assert twist_angle(q, axes).shape == (5, 2)
    # one quaternion, several axes
    assert swing_twist(q[0, 0], axes)[0].shape == (2, 4)


def test_swing_twist_at_180_degree_swing():
    # 180° about x, twist axis y: the twist is undefined -> identity, swing = q
    for q in ([0.0, 1.0, 0.0, 0.0], [0.0, 0.6, 0.0, 0.8]):
        s, t = swing_twist(q, [0.0, 1.0, 0.0])
        np.testing.assert_array_equal(t, [1.0, 0.0, 0.0, 0.0])
        np.testing.assert_allclose(s, q)
        assert twist_angle(q, [0.0, 1.0, 0.0]) == 0.0
    # nearly so: still a valid split
    q = quat_normalize([1e-9, 1.0, 1e-9, 0.0])
    s, t = swing_twist(q, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(quat_multiply(s, t), q, atol=1e-15)
    assert abs(s[2]) < 1e-15
    # a pure 180° twist stays a twist
    s, t = swing_twist([0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(s, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(t, [0.0, 0.0, 1.0, 0.0])


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(SHAPES), st.sampled_from(DTYPES), st.sampled_from(["x", "y", "z"]),
       st.integers(0, 2**32 - 1))
def test_coordinates_round_trip(shape, dtype, axis, seed):
    rng = np.random.default_rng(seed)
    p = (rng.standard_normal((*shape, 3)) * 10.0 ** rng.uniform(-3, 3, (*shape, 1))).astype(dtype)
    t = 50 * tol(dtype)
    s = spherical_from_cartesian(p, axis)
    assert s.dtype == dtype and s.shape == p.shape
    assert np.all(s[..., 0] >= 0)
    pi = dtype(np.pi)
    assert np.all((s[..., 1] >= 0) & (s[..., 1] <= pi))
    assert np.all((s[..., 2] > -pi) & (s[..., 2] <= pi))
    scale = np.linalg.norm(p, axis=-1, keepdims=True)
    np.testing.assert_allclose(cartesian_from_spherical(s, axis) / scale, p / scale, atol=t)
    c = cylindrical_from_cartesian(p, axis)
    assert c.dtype == dtype and np.all(c[..., 0] >= 0)
    np.testing.assert_allclose(cartesian_from_cylindrical(c, axis) / scale, p / scale, atol=t)
    np.testing.assert_allclose(s[..., 0], np.linalg.norm(p, axis=-1), rtol=t)
    p2 = p[..., :2]
    r = polar_from_cartesian(p2)
    assert r.dtype == dtype and r.shape == p2.shape
    s2 = np.maximum(np.linalg.norm(p2, axis=-1, keepdims=True), 1e-30)
    np.testing.assert_allclose(cartesian_from_polar(r) / s2, p2 / s2, atol=t)


def test_coordinates_at_origin_and_on_axis():
    np.testing.assert_array_equal(spherical_from_cartesian([0.0, 0.0, 0.0]), [0, 0, 0])
    np.testing.assert_array_equal(spherical_from_cartesian([0.0, -2.0, 0.0]), [2, np.pi, 0])
    np.testing.assert_array_equal(cylindrical_from_cartesian([0.0, 3.0, 0.0]), [0, 0, 3])
    np.testing.assert_array_equal(polar_from_cartesian([0.0, 0.0]), [0, 0])
    # -π is never returned: the azimuth range is (-π, π]
    assert polar_from_cartesian([-1.0, -0.0])[1] == np.pi
    assert spherical_from_cartesian([-0.0, 0.0, -1.0])[2] == np.pi


def test_float32_in_float32_out_everywhere():
    q = np.array([0.9, 0.1, 0.3, -0.2], np.float32)
    q /= np.linalg.norm(q)
    v = np.array([0.1, 0.2, 0.3], np.float32)
    results = [
        quat_from_xyzw(q), quat_to_xyzw(q), quat_normalize(q), quat_inverse(q),
        quat_from_rotvec(v), rotvec_from_quat(q), quat_from_axis_angle(v, np.float32(0.3)),
        quat_from_euler(v, "XYZ"), euler_from_quat(q, "zyx"), matrix_from_rotvec(v),
        *swing_twist(q, v), *swing_twist(q, [0, 1, 0]), twist_angle(q, v),
        twist_angle(q, [0, 1, 0]), spherical_from_cartesian(v),
        cartesian_from_spherical(v), quat_slerp(q, q, 0.5), quat_angle(q),
        quat_identity((2,), np.float32), quat_compose(q, q), quat_from_euler(v, "xyz", True),
    ]
    for r in results:
        assert r.dtype == np.float32, r
    # integers and lists become float64
    assert quat_from_euler([0, 1, 0], "XYZ").dtype == np.float64
    assert matrix_from_quat([1, 0, 0, 0]).dtype == np.float64
