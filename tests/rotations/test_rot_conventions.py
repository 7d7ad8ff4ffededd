"""Counter-example tests: each pins one convention so a swapped order or sign fails."""

import numpy as np
import pytest
from helpers.rotation_checks import assert_same_rotation

from manikin.rotations import (
    cartesian_from_cylindrical,
    cartesian_from_polar,
    cartesian_from_spherical,
    euler_from_quat,
    matrix_from_axis_angle,
    matrix_from_euler,
    matrix_from_quat,
    matrix_from_rotvec,
    quat_apply,
    quat_from_axis_angle,
    quat_from_euler,
    quat_from_rotvec,
    quat_from_xyzw,
    quat_multiply,
    quat_to_xyzw,
    spherical_from_cartesian,
    swing_twist,
    twist_angle,
)

X, Y, Z = np.eye(3)


def test_wxyz_order_scalar_first():
    # (0, 0, 0, 1) is 180° about z in wxyz; in xyzw it would be the identity.
    np.testing.assert_allclose(matrix_from_quat([0, 0, 0, 1]), np.diag([-1, -1, 1]), atol=1e-15)
    np.testing.assert_allclose(matrix_from_quat([0, 1, 0, 0]), np.diag([1, -1, -1]), atol=1e-15)
    np.testing.assert_allclose(matrix_from_quat([1, 0, 0, 0]), np.eye(3), atol=1e-15)


def test_hamilton_product_i_j_is_k():
    i, j, k = [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]
    np.testing.assert_array_equal(quat_multiply(i, j), k)
    np.testing.assert_array_equal(quat_multiply(j, k), i)
    np.testing.assert_array_equal(quat_multiply(k, i), j)
    np.testing.assert_array_equal(quat_multiply(j, i), np.negative(k))
    np.testing.assert_array_equal(quat_multiply(i, i), [-1, 0, 0, 0])


def test_multiply_applies_right_operand_first():
    a = quat_from_axis_angle(Z, np.pi / 2)  # x -> y
    b = quat_from_axis_angle(X, np.pi / 2)  # y -> z, x fixed
    # b first leaves x alone, then a takes it to y; a first would give z.
    np.testing.assert_allclose(quat_apply(quat_multiply(a, b), X), Y, atol=1e-15)
    m = matrix_from_quat(a) @ matrix_from_quat(b)
    np.testing.assert_allclose(matrix_from_quat(quat_multiply(a, b)), m, atol=1e-15)


def test_right_handed_rotation_and_column_vectors():
    for f in (
        lambda: matrix_from_axis_angle(Z, np.pi / 2),
        lambda: matrix_from_quat(quat_from_axis_angle(Z, np.pi / 2)),
        lambda: matrix_from_rotvec([0, 0, np.pi / 2]),
    ):
        m = f()
        np.testing.assert_allclose(m @ X, Y, atol=1e-15)  # x -> y about +z
        np.testing.assert_allclose(m[1, 0], 1.0)  # column-vector layout, not its transpose
    np.testing.assert_allclose(quat_apply(quat_from_axis_angle(X, np.pi / 2), Y), Z, atol=1e-15)
    np.testing.assert_allclose(quat_apply(quat_from_axis_angle(Y, np.pi / 2), Z), X, atol=1e-15)


def test_rodrigues_formula_by_hand():
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    psi = 0.7
    ux = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    expected = np.cos(psi) * np.eye(3) + (1 - np.cos(psi)) * np.outer(u, u) + np.sin(psi) * ux
    m = matrix_from_axis_angle([1.0, 2.0, 2.0], psi)  # axis normalised inside
    np.testing.assert_allclose(m, expected, atol=1e-15)
    np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(m), 1.0)
    np.testing.assert_allclose(m @ u, u, atol=1e-15)  # the axis is fixed


def test_intrinsic_versus_extrinsic():
    angles = [np.pi / 2, np.pi / 2, 0.0]
    intrinsic = quat_from_euler(angles, "XYZ")  # Rx Ry: z -> x -> x
    extrinsic = quat_from_euler(angles, "xyz")  # Ry Rx: z -> -y -> -y
    np.testing.assert_allclose(quat_apply(intrinsic, Z), X, atol=1e-15)
    np.testing.assert_allclose(quat_apply(extrinsic, Z), -Y, atol=1e-15)
    a = np.array([0.3, -0.7, 1.1])
    assert_same_rotation(quat_from_euler(a, "XYZ"), quat_from_euler(a[::-1], "zyx"), 1e-15)
    rx, ry, rz = (matrix_from_axis_angle(e, t) for e, t in zip(np.eye(3), a, strict=True))
    np.testing.assert_allclose(matrix_from_euler(a, "XYZ"), rx @ ry @ rz, atol=1e-15)
    np.testing.assert_allclose(matrix_from_euler(a, "xyz"), rz @ ry @ rx, atol=1e-15)


def test_euler_degrees_flag():
    q = quat_from_euler([90.0, 0.0, 0.0], "xyz", degrees=True)
    assert_same_rotation(q, quat_from_axis_angle(X, np.pi / 2), 1e-15)
    np.testing.assert_allclose(euler_from_quat(q, "xyz", degrees=True), [90.0, 0.0, 0.0],
                               atol=1e-12)
    # a single axis may be given a scalar angle
    assert_same_rotation(quat_from_euler(0.4, "Y"), quat_from_axis_angle(Y, 0.4), 1e-15)


def test_gimbal_lock_sets_third_angle_to_zero():
    q = quat_from_euler([0.3, np.pi / 2, 0.4], "XYZ")
    angles = euler_from_quat(q, "XYZ")
    assert angles[2] == 0.0
    np.testing.assert_allclose(angles[1], np.pi / 2, atol=1e-7)
    assert_same_rotation(quat_from_euler(angles, "XYZ"), q, 1e-12)
    q = quat_from_euler([0.3, 0.0, 0.4], "ZXZ")  # proper Euler, second angle 0
    angles = euler_from_quat(q, "ZXZ")
    np.testing.assert_allclose(angles, [0.7, 0.0, 0.0], atol=1e-12)


def test_rotvec_is_axis_times_angle():
    q = quat_from_rotvec([0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(q, [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-15)


def test_xyzw_boundary():
    np.testing.assert_array_equal(quat_from_xyzw([0, 0, 0, 1]), [1, 0, 0, 0])
    np.testing.assert_array_equal(quat_to_xyzw([1, 2, 3, 4]), [2, 3, 4, 1])
    np.testing.assert_array_equal(quat_from_xyzw(quat_to_xyzw([1, 2, 3, 4])), [1, 2, 3, 4])


def test_spherical_default_is_y_up_z_forward():
    np.testing.assert_allclose(cartesian_from_spherical([2, 0, 0.3]), [0, 2, 0], atol=1e-15)
    np.testing.assert_allclose(cartesian_from_spherical([1, np.pi / 2, 0]), Z, atol=1e-15)
    np.testing.assert_allclose(cartesian_from_spherical([1, np.pi / 2, np.pi / 2]), X,
                               atol=1e-15)
    np.testing.assert_allclose(cartesian_from_spherical([1, np.pi, 0]), -Y, atol=1e-15)
    np.testing.assert_allclose(spherical_from_cartesian([0, 0, 3]), [3, np.pi / 2, 0])
    np.testing.assert_allclose(spherical_from_cartesian([1, 0, 0]), [1, np.pi / 2, np.pi / 2])
    # azimuth is a right-handed rotation about the polar axis
    p = cartesian_from_spherical([1, 1.0, 0.4])
    r = matrix_from_axis_angle(Y, 0.4) @ cartesian_from_spherical([1, 1.0, 0.0])
    np.testing.assert_allclose(p, r, atol=1e-15)


@pytest.mark.parametrize(
    "axis, zero, quarter", [("y", Z, X), ("z", X, Y), ("x", Y, Z)]
)
def test_spherical_and_cylindrical_axis_parameter(axis, zero, quarter):
    pole = np.cross(zero, quarter)
    np.testing.assert_allclose(cartesian_from_spherical([1, 0, 0], axis), pole, atol=1e-15)
    np.testing.assert_allclose(cartesian_from_spherical([1, np.pi / 2, 0], axis), zero,
                               atol=1e-15)
    np.testing.assert_allclose(cartesian_from_spherical([1, np.pi / 2, np.pi / 2], axis),
                               quarter, atol=1e-15)
    np.testing.assert_allclose(cartesian_from_cylindrical([2, np.pi / 2, 5], axis),
                               2 * quarter + 5 * pole, atol=1e-15)


def test_polar_2d():
    np.testing.assert_allclose(cartesian_from_polar([2, np.pi / 2]), [0, 2], atol=1e-15)
    np.testing.assert_allclose(cartesian_from_polar([1, np.pi]), [-1, 0], atol=1e-15)


def test_swing_twist_order_twist_first():
    twist = quat_from_axis_angle(Y, 0.8)
    swing = quat_from_axis_angle([1.0, 0.0, 1.0], 0.5)  # perpendicular to y
    q = quat_multiply(swing, twist)
    s, t = swing_twist(q, Y)
    np.testing.assert_allclose(s, swing, atol=1e-15)
    np.testing.assert_allclose(t, twist, atol=1e-15)
    # the other order is a different split
    s2, t2 = swing_twist(quat_multiply(twist, swing), Y)
    assert np.max(np.abs(s2 - swing)) > 0.1
    np.testing.assert_allclose(twist_angle(q, Y), 0.8)
    np.testing.assert_allclose(twist_angle(q, -Y), -0.8)
    np.testing.assert_allclose(twist_angle(quat_from_axis_angle(Y, np.pi), Y), np.pi)
    assert twist_angle([0.0, 0.0, -1.0, 0.0], Y) == np.pi  # exactly 180°: +π, never -π
