"""The immutable ``Rotation`` value class, checked against scipy's ``Rotation``."""

import numpy as np
import pytest
from helpers.rotation_checks import assert_same_rotation, random_quats
from scipy.spatial.transform import Rotation as SciRot

import manikin
from manikin.errors import ShapeError
from manikin.rotations import Rotation, quat_from_xyzw, quat_to_xyzw


@pytest.fixture()
def pair():
    rng = np.random.default_rng(42)
    q = random_quats(rng, (6,))
    return Rotation.from_quat(q), SciRot.from_quat(quat_to_xyzw(q))


def test_exported_from_manikin():
    assert manikin.rotations.Rotation is Rotation


def test_constructors_match_scipy(pair):
    r, s = pair
    assert_same_rotation(Rotation.from_matrix(s.as_matrix()).as_quat(), r.as_quat(), 1e-14)
    assert_same_rotation(Rotation.from_rotvec(s.as_rotvec()).as_quat(), r.as_quat(), 1e-14)
    assert_same_rotation(
        Rotation.from_rotvec(s.as_rotvec(degrees=True), degrees=True).as_quat(), r.as_quat(),
        1e-14)
    for seq in ("XYZ", "zxz", "yxz"):
        e = s.as_euler(seq)
        assert_same_rotation(Rotation.from_euler(seq, e).as_quat(), r.as_quat(), 1e-14)
        np.testing.assert_allclose(r.as_euler(seq), e, atol=1e-12)
        np.testing.assert_allclose(r.as_euler(seq, degrees=True), np.rad2deg(e), atol=1e-10)
    axis, angle = r.as_axis_angle()
    assert_same_rotation(Rotation.from_axis_angle(axis, angle).as_quat(), r.as_quat(), 1e-14)
    assert_same_rotation(Rotation.from_axis_angle(axis, np.rad2deg(angle), degrees=True)
                         .as_quat(), r.as_quat(), 1e-14)
    np.testing.assert_allclose(r.as_matrix(), s.as_matrix(), atol=1e-14)
    np.testing.assert_allclose(r.as_rotvec(), s.as_rotvec(), atol=1e-12)
    np.testing.assert_allclose(r.magnitude(), s.magnitude(), atol=1e-12)


def test_composition_applies_right_first(pair):
    r, s = pair
    a, b = r[:3], r[3:]
    sa, sb = s[:3], s[3:]
    assert_same_rotation((a * b).as_quat(), quat_from_xyzw((sa * sb).as_quat()), 1e-14)
    p = np.array([0.3, -1.0, 2.0])
    np.testing.assert_allclose((a * b).apply(p), a.apply(b.apply(p)), atol=1e-14)
    np.testing.assert_allclose(a.apply(p), sa.apply(p), atol=1e-14)
    np.testing.assert_allclose(a.apply(p, inverse=True), sa.apply(p, inverse=True), atol=1e-14)
    np.testing.assert_allclose((a * a.inv()).magnitude(), 0.0, atol=1e-7)
    # one rotation, many points; many rotations, one point
    pts = np.random.default_rng(1).standard_normal((10, 3))
    np.testing.assert_allclose(r[0].apply(pts), s[0].apply(pts), atol=1e-14)
    assert r.apply(p).shape == (6, 3)
    x = Rotation.from_euler("z", np.pi / 2) * Rotation.from_euler("x", np.pi / 2)
    np.testing.assert_allclose(x.apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-15)


def test_batch_container(pair):
    r, _ = pair
    assert r.shape == (6,) and len(r) == 6 and not r.single
    assert r[0].single and r[0].shape == ()
    assert r[1:4].shape == (3,)
    assert r[[0, 2]].shape == (2,)
    assert [x.shape for x in r] == [()] * 6
    grid = Rotation.from_quat(random_quats(np.random.default_rng(0), (3, 1, 2)))
    assert grid.shape == (3, 1, 2) and grid[2, 0].shape == (2,) and grid[2, 0, 1].single
    with pytest.raises(TypeError):
        len(r[0])
    with pytest.raises(TypeError):
        r[0][0]
    assert Rotation.identity().single
    assert Rotation.identity(4).shape == (4,)
    assert Rotation.identity((2, 3)).as_matrix().shape == (2, 3, 3, 3)
    np.testing.assert_array_equal(Rotation.identity().as_quat(), [1, 0, 0, 0])
    assert Rotation.random((5, 2), rng=3).shape == (5, 2)


def test_immutable_and_copies():
    q = np.array([1.0, 0.0, 0.0, 0.0])
    r = Rotation.from_quat(q)
    q[0] = 5.0  # the input is not aliased
    np.testing.assert_array_equal(r.as_quat(), [1, 0, 0, 0])
    out = r.as_quat()
    out[0] = 7.0  # neither is the output
    np.testing.assert_array_equal(r.as_quat(), [1, 0, 0, 0])
    with pytest.raises(AttributeError):
        r._wxyz = np.zeros(4)
    with pytest.raises(AttributeError):
        r.anything = 1
    with pytest.raises(ValueError):
        r._wxyz[0] = 2.0  # read-only storage


def test_normalises_and_canonical_and_equality():
    r = Rotation.from_quat([0.0, 0.0, 0.0, -2.0])
    np.testing.assert_array_equal(r.as_quat(), [0, 0, 0, -1])
    np.testing.assert_array_equal(r.as_quat(canonical=True), [0, 0, 0, 1])
    assert r == Rotation.from_quat([0, 0, 0, 1])  # q and -q are one rotation
    assert r != Rotation.identity()
    assert r.approx_equal(Rotation.from_rotvec([0, 0, np.pi - 1e-10]), atol=1e-9)
    raw = Rotation.from_quat([2.0, 0.0, 0.0, 0.0], normalize=False)
    np.testing.assert_array_equal(raw.as_quat(), [2, 0, 0, 0])


def test_float32_kept():
    q = np.array([[1, 0, 0, 0], [0, 1, 0, 0]], np.float32)
    r = Rotation.from_quat(q)
    assert r.dtype == np.float32
    for out in (r.as_quat(), r.as_matrix(), r.as_rotvec(), r.as_euler("XYZ"), r.magnitude(),
                (r * r).as_quat(), r.inv().as_quat(), r.apply(np.ones(3, np.float32)),
                r[0].as_quat()):
        assert out.dtype == np.float32
    assert Rotation.identity(dtype=np.float32).dtype == np.float32
    assert Rotation.from_euler("xyz", [0, 1, 2]).dtype == np.float64


def test_repr():
    assert repr(Rotation.identity()) == "Rotation(wxyz=[1, 0, 0, 0])"
    text = repr(Rotation.identity(2))
    assert text.startswith("Rotation(shape=(2,), wxyz=") and "1." in text


def test_bad_input_is_a_shape_error():
    with pytest.raises(ShapeError, match=r"wxyz: expected \(\.\.\., 4\), got \(3,\)"):
        Rotation.from_quat([1, 0, 0])
    with pytest.raises(ShapeError, match=r"expected \(\.\.\., 3, 3\), got \(3, 4\)"):
        Rotation.from_matrix(np.zeros((3, 4)))
    with pytest.raises(ShapeError, match="zero"):
        Rotation.from_quat([0, 0, 0, 0])
    with pytest.raises(ShapeError, match=r"points: expected \(\.\.\., 3\), got \(2,\)"):
        Rotation.identity().apply([1.0, 2.0])
    with pytest.raises(TypeError):
        Rotation.identity() * 3
