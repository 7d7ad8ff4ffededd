"""Forward kinematics against an independent reference loop built on 4x4 matrices."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import manikin
from manikin import EndSite, Joint, Skeleton
from manikin.errors import ShapeError
from manikin.kinematics import end_site_positions, forward_kinematics, world_matrices
from manikin.rotations import matrix_from_quat


def random_tree(rng, n_joints, with_sites=True):
    parents = [-1] + [int(rng.integers(0, j)) for j in range(1, n_joints)]
    names = [f"j{j}" for j in range(n_joints)]
    joints = [
        Joint(names[j], None if p < 0 else names[p], tuple(rng.normal(size=3)),
              "free" if p < 0 else "ball")
        for j, p in enumerate(parents)
    ]
    sites = [EndSite(f"s{k}", names[int(rng.integers(0, n_joints))], tuple(rng.normal(size=3)))
             for k in range(3 if with_sites else 0)]
    return Skeleton(joints, sites)


def random_quats(rng, shape):
    q = rng.normal(size=(*shape, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def reference_fk(skeleton, rotations, root, translations=None):
    """Plain Python loop over poses and joints with homogeneous matrices."""
    batch = rotations.shape[:-2]
    J = len(skeleton.names)
    rot = rotations.reshape(-1, J, 4)
    rootf = np.broadcast_to(root, (*batch, 3)).reshape(-1, 3)
    tr = None if translations is None else translations.reshape(-1, J, 3)
    out = np.zeros((rot.shape[0], J, 4, 4))
    for n in range(rot.shape[0]):
        for j in range(J):
            local = np.eye(4)
            local[:3, :3] = matrix_from_quat(rot[n, j])
            p = skeleton.parents[j]
            if p < 0:
                local[:3, 3] = rootf[n]
                out[n, j] = local
            else:
                local[:3, 3] = skeleton.offsets[j] if tr is None else tr[n, j]
                out[n, j] = out[n, p] @ local
    return out.reshape(*batch, J, 4, 4)


@pytest.mark.parametrize("batch", [(), (1,), (3, 1, 2), (7,)])
@pytest.mark.parametrize("use_translations", [False, True])
def test_fk_matches_matrix_reference(batch, use_translations):
    rng = np.random.default_rng(len(batch) * 10 + use_translations)
    sk = random_tree(rng, 12)
    q = random_quats(rng, (*batch, 12))
    root = rng.normal(size=(*batch, 3))
    tr = rng.normal(size=(*batch, 12, 3)) if use_translations else None
    wr, wp = forward_kinematics(sk, q, root, tr)
    assert wr.shape == (*batch, 12, 4) and wp.shape == (*batch, 12, 3)
    ref = reference_fk(sk, q, root, tr)
    np.testing.assert_allclose(wp, ref[..., :3, 3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(matrix_from_quat(wr), ref[..., :3, :3], rtol=0, atol=1e-12)
    np.testing.assert_allclose(world_matrices(wr, wp), ref, rtol=0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 30), st.integers(0, 2**32 - 1))
def test_fk_random_trees(n_joints, seed):
    rng = np.random.default_rng(seed)
    sk = random_tree(rng, n_joints)
    q = random_quats(rng, (2, n_joints))
    root = rng.normal(size=3)  # broadcasts over the batch
    wr, wp = forward_kinematics(sk, q, root)
    ref = reference_fk(sk, q, root)
    np.testing.assert_allclose(wp, ref[..., :3, 3], atol=1e-12)
    sites = end_site_positions(sk, wr, wp)
    for k, p in enumerate(sk.end_site_parents):
        expect = ref[:, p, :3, :3] @ sk.end_site_offsets[k] + ref[:, p, :3, 3]
        np.testing.assert_allclose(sites[:, k], expect, atol=1e-12)


def test_float32_is_kept():
    rng = np.random.default_rng(1)
    sk = random_tree(rng, 8)
    q = random_quats(rng, (5, 8))
    root = rng.normal(size=(5, 3))
    wr32, wp32 = forward_kinematics(sk, q.astype(np.float32), root.astype(np.float32))
    assert wr32.dtype == np.float32 and wp32.dtype == np.float32
    wr, wp = forward_kinematics(sk, q, root)
    np.testing.assert_allclose(wp32, wp, atol=1e-5)


def test_convention_child_offset_rotated_by_parent_not_own_rotation():
    # A 90 degree turn about +Z of the root carries the child's +X offset to +Y; the child's own
    # rotation must not move the child itself.
    sk = Skeleton([Joint("root", None, (0, 0, 0), "free"), Joint("c", "root", (1, 0, 0))])
    s = np.sqrt(0.5)
    q = np.array([[s, 0, 0, s], [s, s, 0, 0]])
    _, wp = forward_kinematics(sk, q, np.zeros(3))
    np.testing.assert_allclose(wp[1], [0, 1, 0], atol=1e-15)


def test_rest_pose_and_height():
    sk = Skeleton(
        [Joint("hips", None, (0, 1, 0), "free"), Joint("head", "hips", (0, 0.7, 0))],
        [EndSite("top", "head", (0, 0.1, 0))],
    )
    pose = sk.rest_pose()
    assert pose.rotations.shape == (2, 4) and pose.root_position.tolist() == [0, 1, 0]
    np.testing.assert_allclose(sk.rest_positions(), [[0, 1, 0], [0, 1.7, 0]])
    assert sk.height() == pytest.approx(0.8)


def test_bad_shapes_are_clear():
    sk = Skeleton([Joint("a", None), Joint("b", "a", (1, 0, 0))])
    with pytest.raises(ShapeError, match=r"rotations: expected \(\.\.\., 2, 4\), got \(5, 3, 4\)"):
        forward_kinematics(sk, np.zeros((5, 3, 4)), np.zeros(3))
    with pytest.raises(ShapeError, match="root_positions"):
        forward_kinematics(sk, np.zeros((5, 2, 4)), np.zeros((4, 3)))
    with pytest.raises(ShapeError, match="translations"):
        forward_kinematics(sk, np.zeros((5, 2, 4)), np.zeros(3), np.zeros((5, 2, 2)))
    with pytest.raises(ShapeError, match="numeric"):
        forward_kinematics(sk, np.full((2, 4), "x"), np.zeros(3))


def test_public_contract_names():
    assert manikin.forward_kinematics is forward_kinematics
    sk = Skeleton([Joint("a", None), Joint("b", "a", (1, 0, 0))])
    assert sk.names == ("a", "b")
    assert sk.parents.tolist() == [-1, 0]
    assert sk.offsets.shape == (2, 3)
    assert sk.dof == 6


def test_single_pose_fast_path_and_out_buffers_agree_with_batch():
    rng = np.random.default_rng(5)
    sk = random_tree(rng, 10)
    q = random_quats(rng, (4, 10))
    root = rng.normal(size=(4, 3))
    wr, wp = forward_kinematics(sk, q, root)
    single = [forward_kinematics(sk, np.ascontiguousarray(q[i]), root[i]) for i in range(4)]
    np.testing.assert_array_equal(np.stack([s[1] for s in single]), wp)
    np.testing.assert_array_equal(np.stack([s[0] for s in single]), wr)
    out = (np.empty((4, 10, 4)), np.empty((4, 10, 3)))
    r2, p2 = forward_kinematics(sk, q, root, out=out)
    assert r2.base is out[0] or r2 is out[0]
    np.testing.assert_array_equal(out[1], wp)
    with pytest.raises(ShapeError, match=r"out\[1\]"):
        forward_kinematics(sk, q, root, out=(out[0], np.empty((4, 10, 4))))

