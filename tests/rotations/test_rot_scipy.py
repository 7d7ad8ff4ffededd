"""Cross-checks against scipy.spatial.transform.Rotation (a test-only dependency; xyzw order)."""

import warnings

import numpy as np
import pytest
from helpers.rotation_checks import assert_same_rotation, random_quats, wrap_diff
from scipy.spatial.transform import Rotation as SciRot
from scipy.spatial.transform import Slerp

from manikin.rotations import (
    EULER_SEQUENCES,
    euler_from_matrix,
    euler_from_quat,
    matrix_from_axis_angle,
    matrix_from_euler,
    matrix_from_quat,
    matrix_from_rotvec,
    quat_angle,
    quat_apply,
    quat_from_axis_angle,
    quat_from_euler,
    quat_from_matrix,
    quat_from_rotvec,
    quat_from_xyzw,
    quat_inverse,
    quat_multiply,
    quat_slerp,
    quat_to_axis_angle,
    quat_to_xyzw,
    rotvec_from_matrix,
    rotvec_from_quat,
)

ALL_SEQS = [s for s0 in EULER_SEQUENCES for s in (s0, s0.lower())]
N = 400


def sci(q):
    """scipy Rotation of our wxyz quaternions."""
    return SciRot.from_quat(quat_to_xyzw(q))


def ours(r):
    return quat_from_xyzw(r.as_quat())


@pytest.fixture(scope="module")
def quats():
    rng = np.random.default_rng(1234)
    return np.concatenate([random_quats(rng, (N,), kind=k)
                           for k in ("uniform", "near_identity", "near_pi")])


def test_xyzw_matches_scipy_scalar_first(quats):
    np.testing.assert_allclose(sci(quats).as_quat(scalar_first=True), quats, atol=1e-15)


def test_matrix_from_quat(quats):
    np.testing.assert_allclose(matrix_from_quat(quats), sci(quats).as_matrix(), atol=1e-14)


def test_quat_from_matrix(quats):
    m = sci(quats).as_matrix()
    assert_same_rotation(quat_from_matrix(m), ours(SciRot.from_matrix(m)), 1e-14)
    assert np.all(quat_from_matrix(m)[..., 0] >= 0)


def test_rotvec_both_ways(quats):
    r = sci(quats)
    v = r.as_rotvec()
    assert_same_rotation(quat_from_rotvec(v), ours(SciRot.from_rotvec(v)), 1e-14)
    mine = rotvec_from_quat(quats)
    # near π the vector's sign is arbitrary (v and -v are the same rotation)
    far = np.linalg.norm(v, axis=-1) < np.pi - 1e-6
    np.testing.assert_allclose(mine[far], v[far], atol=1e-12)
    assert_same_rotation(quat_from_rotvec(mine), quats, 1e-12)
    np.testing.assert_allclose(matrix_from_rotvec(v), r.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(rotvec_from_matrix(r.as_matrix())[far], v[far], atol=1e-12)


def test_axis_angle_both_ways(quats):
    axis, angle = quat_to_axis_angle(quats)
    r = sci(quats)
    np.testing.assert_allclose(angle, r.magnitude(), atol=1e-12)
    np.testing.assert_allclose(quat_angle(quats), r.magnitude(), atol=1e-12)
    rv = SciRot.from_rotvec(axis * angle[:, None])
    assert_same_rotation(quat_from_axis_angle(axis, angle), ours(rv), 1e-14)
    np.testing.assert_allclose(matrix_from_axis_angle(axis, angle), rv.as_matrix(), atol=1e-14)


def test_product_inverse_apply(quats):
    rng = np.random.default_rng(5)
    other = random_quats(rng, (len(quats),))
    a, b = sci(quats), sci(other)
    assert_same_rotation(quat_multiply(quats, other), ours(a * b), 1e-14)
    assert_same_rotation(quat_inverse(quats), ours(a.inv()), 1e-15)
    p = rng.standard_normal((len(quats), 3))
    np.testing.assert_allclose(quat_apply(quats, p), a.apply(p), atol=1e-13)


def test_slerp(quats):
    a, b = quats[:50], quats[50:100]
    t = np.linspace(0, 1, 7)
    for i in range(len(a)):
        key = SciRot.concatenate([sci(a[i]), sci(b[i])])
        expected = ours(Slerp([0, 1], key)(t))
        assert_same_rotation(quat_slerp(a[i], b[i], t), expected, 1e-12)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_euler_all_24_conventions(seq, quats):
    r = sci(quats)
    expected = r.as_euler(seq, suppress_warnings=True)  # near-identity samples lock XYX etc.
    got = euler_from_quat(quats, seq)
    np.testing.assert_allclose(wrap_diff(got, expected), 0.0, atol=1e-12)
    np.testing.assert_allclose(wrap_diff(euler_from_matrix(r.as_matrix(), seq), expected), 0.0,
                               atol=1e-12)
    # ranges
    assert np.all(np.abs(got) <= np.pi)
    if seq[0].lower() == seq[2].lower():
        assert np.all((got[:, 1] >= 0) & (got[:, 1] <= np.pi))
    else:
        assert np.all(np.abs(got[:, 1]) <= np.pi / 2)
    rng = np.random.default_rng(7)
    angles = rng.uniform(-np.pi, np.pi, (N, 3))
    assert_same_rotation(quat_from_euler(angles, seq), ours(SciRot.from_euler(seq, angles)),
                         1e-14)
    np.testing.assert_allclose(matrix_from_euler(angles, seq),
                               SciRot.from_euler(seq, angles).as_matrix(), atol=1e-14)
    deg = np.rad2deg(angles)
    assert_same_rotation(quat_from_euler(deg, seq, degrees=True),
                         ours(SciRot.from_euler(seq, deg, degrees=True)), 1e-14)
    np.testing.assert_allclose(
        wrap_diff(np.deg2rad(euler_from_quat(quats, seq, degrees=True)), expected), 0.0,
        atol=1e-12)


@pytest.mark.parametrize("seq", ["X", "y", "ZX", "yz"])
def test_euler_short_sequences(seq):
    rng = np.random.default_rng(3)
    angles = rng.uniform(-3, 3, (20, len(seq)))
    assert_same_rotation(quat_from_euler(angles, seq), ours(SciRot.from_euler(seq, angles)),
                         1e-14)


@pytest.mark.parametrize("seq", ALL_SEQS)
def test_euler_gimbal_lock_like_scipy(seq):
    rng = np.random.default_rng(11)
    proper = seq[0].lower() == seq[2].lower()
    lock = [0.0, np.pi] if proper else [np.pi / 2, -np.pi / 2]
    angles = np.concatenate([
        np.column_stack([rng.uniform(-3, 3, 30), np.full(30, m), rng.uniform(-3, 3, 30)])
        for m in lock
    ])
    q = quat_from_euler(angles, seq)
    got = euler_from_quat(q, seq)
    # the rotation round-trips, not the angles
    assert_same_rotation(quat_from_euler(got, seq), q, 1e-12)
    assert np.all(got[:, 2] == 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = sci(q).as_euler(seq)
    np.testing.assert_allclose(wrap_diff(got, expected), 0.0, atol=1e-12)


@pytest.mark.parametrize("seq", ["XYZ", "zyx", "ZXZ", "yxy"])
def test_euler_near_gimbal_lock_round_trip(seq):
    proper = seq[0].lower() == seq[2].lower()
    mid = 0.0 if proper else np.pi / 2
    for delta in (1e-12, 1e-9, 1e-8, 1e-7, 2e-7, 1e-6, 1e-4):
        for m in (mid + delta, mid - delta) if not proper else (delta, np.pi - delta):
            q = quat_from_euler([0.4, m, -1.3], seq)
            # scipy's rule: inside the 1e-7 band the third angle is dropped, costing ~delta
            back = quat_from_euler(euler_from_quat(q, seq), seq)
            assert_same_rotation(back, q, max(1e-12, delta))
            exact = euler_from_quat(q, seq, gimbal_tolerance=0.0)
            assert_same_rotation(quat_from_euler(exact, seq), q, 1e-12)


def test_special_values_zero_and_pi():
    axes = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 1], [0, -1, 0.0]])
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    for angle in (0.0, np.pi, np.pi - 1e-12, 1e-300):
        q = quat_from_axis_angle(axes, np.full(len(axes), angle))
        r = SciRot.from_rotvec(axes * angle)
        np.testing.assert_allclose(matrix_from_quat(q), r.as_matrix(), atol=1e-15)
        assert_same_rotation(quat_from_matrix(r.as_matrix()), q, 1e-15)
        assert_same_rotation(quat_from_rotvec(rotvec_from_quat(q)), q, 1e-15)
        np.testing.assert_allclose(np.linalg.norm(rotvec_from_quat(q), axis=-1), angle,
                                   atol=1e-15)
        for seq in ("XYZ", "zxz"):
            # π - 1e-12 about y is inside zxz's lock band: scipy's rule costs ~1e-12 there
            assert_same_rotation(quat_from_euler(euler_from_quat(q, seq), seq), q, 1e-12)
