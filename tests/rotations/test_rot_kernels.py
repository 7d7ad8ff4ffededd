"""The compiled kernels: against their own plain-Python loops (``py_func``), and the wrappers'
broadcasting, memory layouts, empty batches and dtype promotion."""

import numpy as np
import pytest
from helpers.rotation_checks import assert_same_rotation, random_quats

from manikin.errors import ShapeError
from manikin.rotations import _kernels as K
from manikin.rotations import (
    euler_from_quat,
    matrix_from_quat,
    quat_apply,
    quat_from_euler,
    quat_from_matrix,
    quat_from_rotvec,
    quat_multiply,
    rotvec_from_quat,
    swing_twist,
)


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(9)
    q = np.concatenate([random_quats(rng, (20,), kind=k)
                        for k in ("uniform", "near_identity", "near_pi")])
    q[0] = [1, 0, 0, 0]
    q[1] = [0, 0, 1, 0]
    p = random_quats(rng, (len(q),))
    v = rng.standard_normal((len(q), 3))
    v[2] = 0.0
    return q, p, v


def _both(kernel, *args, out_shapes):
    """Run the compiled kernel and its Python loop on the same inputs; outputs and returns."""
    outs_c = [np.empty(s) for s in out_shapes]
    outs_p = [np.empty(s) for s in out_shapes]
    rc = kernel(*args, *outs_c)
    rp = kernel.py_func(*args, *outs_p)
    assert rc == rp
    for a, b in zip(outs_c, outs_p, strict=True):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13)
    return outs_c


def test_kernels_match_their_python_loops(data):
    q, p, v = data
    n = len(q)
    _both(K.multiply, q, p, out_shapes=[(n, 4)])
    _both(K.apply, q, v, out_shapes=[(n, 3)])
    (m,) = _both(K.matrix_from_quat, q, out_shapes=[(n, 3, 3)])
    _both(K.quat_from_matrix, m, out_shapes=[(n, 4)])
    angles = v.copy()
    for axes in ([0, 1, 2], [2, 0, 2], [1]):
        a = np.ascontiguousarray(angles[:, : len(axes)])
        for intrinsic in (True, False):
            _both(K.quat_from_euler, a, np.array(axes, np.int64), intrinsic,
                  out_shapes=[(n, 4)])
    for args in ((0, 1, 2, False, 1.0, True), (2, 0, 1, True, 1.0, False),
                 (1, 2, 0, False, -1.0, False)):
        _both(K.euler_from_quat, q, *args, 1e-7, out_shapes=[(n, 3)])
    _both(K.quat_from_rotvec, v, out_shapes=[(n, 4)])
    _both(K.rotvec_from_quat, q, out_shapes=[(n, 3)])
    _both(K.swing_twist, q, v + [0, 1, 0], 1e-15, out_shapes=[(n, 4), (n, 4)])


def test_broadcasting_and_layouts(data):
    q, p, v = data
    grid = q[:6].reshape(3, 1, 2, 4)
    pts = v[:4].reshape(4, 1, 3)  # batch (4, 1) against (3, 1, 2) -> (3, 4, 2)
    got = quat_apply(grid, pts)
    assert got.shape == (3, 4, 2, 3)
    expected = np.einsum("...ij,...j->...i", matrix_from_quat(grid), pts)
    np.testing.assert_allclose(got, expected, atol=1e-14)
    # non-contiguous views give the same answers as their copies
    qt = np.asfortranarray(q)
    np.testing.assert_array_equal(quat_multiply(qt, p[::-1]), quat_multiply(q, p[::-1].copy()))
    np.testing.assert_array_equal(matrix_from_quat(q[::2]), matrix_from_quat(q[::2].copy()))
    m = matrix_from_quat(q)
    np.testing.assert_array_equal(quat_from_matrix(np.swapaxes(m, -1, -2)),
                                  quat_from_matrix(np.swapaxes(m, -1, -2).copy()))
    # one rotation against many, and the reverse
    np.testing.assert_allclose(quat_multiply(q[0], p), p, atol=1e-15)
    assert quat_multiply(p, q[5]).shape == p.shape
    s, t = swing_twist(q, [0.0, 1.0, 0.0])
    assert s.shape == q.shape
    # inputs are never modified
    q0 = q.copy()
    quat_multiply(q, p), euler_from_quat(q, "XYZ"), rotvec_from_quat(q)
    swing_twist(q, v + [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(q, q0)


def test_empty_batches():
    assert quat_multiply(np.zeros((0, 4)), np.zeros((0, 4))).shape == (0, 4)
    assert matrix_from_quat(np.zeros((2, 0, 4))).shape == (2, 0, 3, 3)
    assert euler_from_quat(np.zeros((0, 4)), "xyz").shape == (0, 3)
    assert quat_from_euler(np.zeros((0, 3)), "XYZ").shape == (0, 4)
    assert quat_from_rotvec(np.zeros((0, 3))).shape == (0, 4)


def test_dtype_promotion():
    q32 = np.array([1, 0, 0, 0], np.float32)
    q64 = np.array([0, 1, 0, 0], np.float64)
    assert quat_multiply(q32, q32).dtype == np.float32
    assert quat_multiply(q32, q64).dtype == np.float64
    assert quat_apply(q32, np.ones(3, np.float32)).dtype == np.float32
    assert swing_twist(q32, [0, 1, 0])[0].dtype == np.float32  # a list axis follows q


def test_bad_values_inside_batches():
    q = np.tile([1.0, 0.0, 0.0, 0.0], (5, 1))
    q[3] = np.nan
    for f in (matrix_from_quat, rotvec_from_quat, lambda x: euler_from_quat(x, "XYZ"),
              lambda x: swing_twist(x, [0, 1, 0])):
        with pytest.raises(ShapeError, match="q: expected non-zero"):
            f(q)
    m = np.tile(np.eye(3), (4, 1, 1))
    m[2, 1, 1] = np.inf
    with pytest.raises(ShapeError, match="m: expected finite rotation matrices"):
        quat_from_matrix(m)
    with pytest.raises(ShapeError, match=r"a \(3, 4\) and b \(2, 4\): batch dimensions"):
        quat_multiply(np.zeros((3, 4)), np.zeros((2, 4)))
    axes = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    with pytest.raises(ShapeError, match="axis: expected non-zero"):
        swing_twist(np.array([1.0, 0, 0, 0]), axes)


def test_scale_invariance_of_euler():
    rng = np.random.default_rng(2)
    q = random_quats(rng, (50,))
    for scale in (1e-200, 1e-3, 7.0, 1e200):
        np.testing.assert_allclose(euler_from_quat(q * scale, "ZXY"), euler_from_quat(q, "ZXY"),
                                   atol=1e-12)
    assert_same_rotation(quat_from_matrix(matrix_from_quat(q * 3.0)), q, 1e-14)
