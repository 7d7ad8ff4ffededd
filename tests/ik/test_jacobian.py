"""Every Jacobian against central finite differences, with the DOF perturbed independently
(joint coordinates via ``manikin.constraints``, ball DOF as world-axis turns, root
translation)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.ik_figures import BODY_EFFECTORS, arm7, free_chain, hard_arm, humanoid, reachable

from manikin import constraints as C
from manikin.ik import get_chain, jacobian
from manikin.kinematics import end_site_positions, forward_kinematics
from manikin.rotations import (
    quat_apply,
    quat_conjugate,
    quat_from_axis_angle,
    quat_multiply,
    quat_to_axis_angle,
)
from manikin.skeleton import Pose

H = 1e-6


def effector_frame(sk, rot, root, name):
    wr, wp = forward_kinematics(sk, rot, root)
    if name in sk:
        j = sk.index(name)
        return wp[j], wr[j]
    s = sk.end_site_names.index(name)
    return end_site_positions(sk, wr, wp)[s], wr[sk.end_site_parents[s]]


def perturbed(sk, rot, root, dof_name, h):
    joint, label = dof_name.rsplit(".", 1)
    j = sk.index(joint)
    rot = rot.copy()
    root = root.copy()
    if label in ("tx", "ty", "tz"):
        root["xyz".index(label[1])] += h
        return rot, root
    if label in ("wx", "wy", "wz"):
        wr, _ = forward_kinematics(sk, rot, root)
        axis = np.eye(3)["xyz".index(label[1])]
        parent = sk.parents[j]
        local_axis = quat_apply(quat_conjugate(wr[parent]), axis) if parent >= 0 else axis
        rot[j] = quat_multiply(quat_from_axis_angle(local_axis, h), rot[j])
        return rot, root
    coords = C.coordinates_from_rotations(sk, rot)
    k = [d for d in get_chain(sk, (joint,)).dof_names if d.startswith(joint + ".")].index(
        dof_name)
    coords[j, k] += h
    rot[j] = C.rotations_from_coordinates(sk, coords)[j]
    return rot, root


def finite_difference(sk, pose, effector, dof_names):
    Jp = np.zeros((3, len(dof_names)))
    Jr = np.zeros((3, len(dof_names)))
    for d, name in enumerate(dof_names):
        rp, tp = perturbed(sk, pose.rotations, pose.root_position, name, H)
        rm, tm = perturbed(sk, pose.rotations, pose.root_position, name, -H)
        pp, qp = effector_frame(sk, rp, tp, effector)
        pm, qm = effector_frame(sk, rm, tm, effector)
        Jp[:, d] = (pp - pm) / (2 * H)
        axis, angle = quat_to_axis_angle(quat_multiply(qp, quat_conjugate(qm)))
        Jr[:, d] = axis * angle / (2 * H)
    return Jp, Jr


@pytest.mark.parametrize("make, effector, kw", [
    (arm7, "hand", {}),
    (arm7, "wrist", {}),
    (hard_arm, "tip", {}),
    (free_chain, "c_end", {"move_root": True}),
    (free_chain, "e", {"move_root": "rotation"}),
    (free_chain, "c", {"base": "b"}),
])
def test_jacobian_matches_finite_differences(make, effector, kw):
    sk = make()
    for seed in range(3):
        rot = reachable(sk, 1, seed, keep_root=False)[0]
        pose = Pose(rot, np.array([0.1, 0.9, -0.2]))
        Jp, Jr, names = jacobian(sk, pose, effector, **kw)
        assert Jp.shape == (3, len(names)) and Jr.shape == (3, len(names))
        Fp, Fr = finite_difference(sk, pose, effector, names)
        np.testing.assert_allclose(Jp, Fp, atol=1e-7)
        np.testing.assert_allclose(Jr, Fr, atol=1e-7)
        assert np.abs(Jp).max() > 0.05  # not trivially zero


def test_dof_names_follow_the_options():
    sk = free_chain()
    assert jacobian(sk, sk.rest_pose(), "c_end")[2] == (
        "a.wx", "a.wy", "a.wz", "b.wx", "b.wy", "b.wz", "c.axis")
    assert jacobian(sk, sk.rest_pose(), "c_end", move_root=True)[2][:6] == (
        "hips.tx", "hips.ty", "hips.tz", "hips.wx", "hips.wy", "hips.wz")
    assert jacobian(sk, sk.rest_pose(), "c_end", frozen=["b"])[2] == (
        "a.wx", "a.wy", "a.wz", "c.axis")
    assert jacobian(sk, sk.rest_pose(), "c_end", max_chain_length=2)[2] == (
        "b.wx", "b.wy", "b.wz", "c.axis")
    assert jacobian(arm7(), arm7().rest_pose(), "hand")[2] == (
        "shoulder.X", "shoulder.Z", "shoulder.Y", "elbow.X", "forearm.Y", "wrist.X", "wrist.Z")


def test_humanoid_hand_jacobian():
    sk = humanoid()
    rot = reachable(sk, 1, 5)[0]
    pose = Pose(rot, sk.rest_pose().root_position)
    effector = BODY_EFFECTORS[0]
    Jp, Jr, names = jacobian(sk, pose, effector)
    Fp, Fr = finite_difference(sk, pose, effector, names)
    np.testing.assert_allclose(Jp, Fp, atol=1e-7)
    np.testing.assert_allclose(Jr, Fr, atol=1e-7)
