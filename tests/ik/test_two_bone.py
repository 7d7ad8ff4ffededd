"""Analytic two-bone IK: exact on reachable targets, batched, inside limits, poles obeyed."""

import numpy as np
import pytest

from manikin import forward_kinematics
from manikin.constraints import random_rotations, within_limits
from manikin.errors import ManikinError
from manikin.ik.two_bone import two_bone_ik
from manikin.models import humanoid


@pytest.fixture(scope="module")
def adult():
    return humanoid()


def _frames(sk, n):
    pose = sk.rest_pose()
    Q = np.broadcast_to(pose.rotations, (n, len(sk.names), 4)).copy()
    root = np.broadcast_to(pose.root_position, (n, 3)).copy()
    return Q, root


@pytest.mark.parametrize("end", ["l_talocrural", "r_talocrural", "l_radiocarpal",
                                 "r_radiocarpal"])
def test_reaches_targets_of_random_limb_poses_exactly(adult, end):
    # targets are where the limb is in random poses inside the limits: an exact answer exists
    sk = adult
    n = 40
    Q, root = _frames(sk, n)
    rand = random_rotations(sk, n, seed=3)
    e = sk.index(end)
    m = sk.parents[e]
    u = sk.parents[m]
    truth = Q.copy()
    truth[:, [u, m]] = rand[:, [u, m]]
    _, WP = forward_kinematics(sk, truth, root)
    r = two_bone_ik(sk, Q, root, end, WP[:, e], pole=WP[:, m])
    assert r.rotations.shape == Q.shape
    assert r.error.max() < 1e-9, r.error.max()
    assert r.reached.all()
    assert within_limits(sk, r.rotations).all()
    # the pole is where the true middle joint was: the whole limb pose is recovered
    _, WP2 = forward_kinematics(sk, r.rotations, root)
    assert np.abs(WP2[:, m] - WP[:, m]).max() < 1e-6


def test_pole_turns_the_knee_toward_it(adult):
    sk = adult
    Q, root = _frames(sk, 1)
    _, WP = forward_kinematics(sk, Q, root)
    a, k = sk.index("l_talocrural"), sk.index("l_knee")
    target = WP[:, a] + [0.0, 0.25, 0.1]  # a bent leg
    moved = {}
    for side, x in (("out", 1.0), ("in", -1.0)):
        r = two_bone_ik(sk, Q, root, "l_talocrural", target, pole=WP[:, k] + [x, 0.0, 0.4])
        assert r.reached.all()
        _, P = forward_kinematics(sk, r.rotations, root)
        moved[side] = P[0, k, 0]
    assert moved["out"] > moved["in"] + 0.02  # the knee follows the pole sideways


def test_out_of_reach_is_reported_and_straight(adult):
    sk = adult
    Q, root = _frames(sk, 2)
    _, WP = forward_kinematics(sk, Q, root)
    h, a = sk.index("r_hip"), sk.index("r_talocrural")
    target = WP[:, h] + [[0.0, -2.0, 0.0], [0.0, -1.0, 1.0]]
    r = two_bone_ik(sk, Q, root, "r_talocrural", target)
    assert not r.reached.any()
    _, P = forward_kinematics(sk, r.rotations, root)
    reach = np.linalg.norm(P[:, a] - P[:, h], axis=-1)
    assert np.all(reach > 0.85)  # the leg is (nearly) straight toward the target
    assert within_limits(sk, r.rotations).all()


def test_end_orientation_sets_the_foot(adult):
    sk = adult
    Q, root = _frames(sk, 1)
    WQ, WP = forward_kinematics(sk, Q, root)
    a = sk.index("l_talocrural")
    r = two_bone_ik(sk, Q, root, "l_talocrural", WP[:, a] + [0.0, 0.2, 0.15],
                    end_orientation=WQ[:, a])
    free = two_bone_ik(sk, Q, root, "l_talocrural", WP[:, a] + [0.0, 0.2, 0.15])
    angle = {}
    for name, res in (("held", r), ("free", free)):
        WQ2, _ = forward_kinematics(sk, res.rotations, root)
        angle[name] = 2 * np.arccos(min(1.0, abs(float(WQ2[0, a] @ WQ[0, a]))))
    # the foot keeps its world turn, but for the small yaw the hinge-less ankle cannot make
    assert angle["held"] < 0.03 and angle["free"] > 0.3, angle


def test_bad_chain_and_shapes(adult):
    Q, root = _frames(adult, 1)
    with pytest.raises(ManikinError, match="hinge"):
        two_bone_ik(adult, Q, root, "l_knee", [0, 0, 0])
    with pytest.raises(ManikinError, match="target"):
        two_bone_ik(adult, Q, root, "l_talocrural", [0, 0])
