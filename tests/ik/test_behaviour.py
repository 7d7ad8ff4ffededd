"""What users rely on: warm starts and drags, unreachable targets, masks, bases, poles, the
root, the result's report, and clear errors for bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.ik_figures import BODY_EFFECTORS, arm7, free_chain, hand_position, reachable

import manikin
from manikin.constraints import coordinates_from_rotations, within_limits
from manikin.errors import ManikinError, ShapeError, SkeletonError, UnknownJointError
from manikin.ik import METHODS, Target, TargetError
from manikin.kinematics import forward_kinematics
from manikin.rotations import quat_angle_between
from manikin.skeleton import Pose


@pytest.mark.parametrize("method", METHODS)
def test_input_pose_is_not_mutated(method):
    sk = arm7()
    pose = Pose(reachable(sk, 1, 1)[0], np.zeros(3))
    before = pose.rotations.copy(), pose.root_position.copy()
    r = manikin.solve_ik(sk, pose, {"hand": Target(position=(0.2, -0.3, 0.2))}, method=method)
    np.testing.assert_array_equal(pose.rotations, before[0])
    np.testing.assert_array_equal(pose.root_position, before[1])
    assert r.pose is not pose and r.pose.rotations is not pose.rotations


@pytest.mark.parametrize("method", METHODS)
def test_unreachable_target_reaches_toward_it_without_oscillating(method):
    sk = arm7()
    far = np.array([0.6, -3.0, 0.8])  # a direction the arm can point to, straight
    start = Pose(reachable(sk, 1, 6)[0], np.zeros(3))
    r = manikin.solve_ik(sk, start, {"hand": Target(position=far)}, method=method, nudges=0)
    assert not r.converged
    hand = hand_position(sk, r.pose)
    reach = 0.30 + 0.12 + 0.13 + 0.08
    # the arm stretches toward the target (the shoulder is at the origin)
    cos = hand @ far / (np.linalg.norm(hand) * np.linalg.norm(far))
    assert cos > 0.98, cos
    assert np.linalg.norm(hand) > 0.97 * reach
    assert r.position_errors[0] == pytest.approx(np.linalg.norm(far - hand))
    assert r.position_errors[0] < np.linalg.norm(far) - 0.95 * reach
    # no oscillation: more iterations do not move the answer
    r2 = manikin.solve_ik(sk, start, {"hand": Target(position=far)}, method=method, nudges=0,
                          max_iterations=4 * (r.iterations + 5))
    assert np.linalg.norm(hand_position(sk, r2.pose) - hand) < 1e-3
    assert r2.position_errors[0] <= r.position_errors[0] + 1e-9
    # stretched straight: the elbow is (nearly) on its 0 limit
    elbow = coordinates_from_rotations(sk, r.pose.rotations)[sk.index("elbow"), 0]
    assert -5e-3 < elbow <= 0.0
    if method in ("dls", "ccd", "fabrik"):
        assert "elbow" in r.at_limit


@pytest.mark.parametrize("method", METHODS)
def test_dragging_moves_the_arm_continuously(method):
    sk = arm7()
    pose = Pose(reachable(sk, 1, 9)[0], np.zeros(3))
    start = hand_position(sk, pose)
    pose = manikin.solve_ik(sk, pose, {"hand": Target(position=start)}, method=method).pose
    steps = 40
    for i in range(1, steps + 1):
        s = i / steps
        target = start + 0.12 * np.array([math.sin(2 * s), s, -0.5 * s])
        r = manikin.solve_ik(sk, pose, {"hand": Target(position=target)}, method=method,
                             restarts=0)
        assert r.converged, (method, i)
        # each ~5 mm step turns each joint by a few degrees (no flips; dls and the Jacobian
        # transpose move ~0.01-0.03 rad, CCD and the vector method favour the distal joints)
        jump = quat_angle_between(r.pose.rotations, pose.rotations).max()
        assert jump < (0.05 if method in ("dls", "jacobian_transpose") else 0.25), (i, jump)
        pose = r.pose


def test_seeded_from_the_given_pose():
    sk = arm7()
    pose = Pose(reachable(sk, 1, 12)[0], np.zeros(3))
    r = manikin.solve_ik(sk, pose, {"hand": Target(position=hand_position(sk, pose))})
    assert r.converged and r.iterations == 0
    assert np.allclose(np.abs(np.sum(r.pose.rotations * pose.rotations, axis=1)), 1.0)


def test_frozen_joints_base_and_chain_length(body):
    rest = body.rest_pose()
    rot = reachable(body, 1, 3)[0]
    wr, wp = forward_kinematics(body, rot, rest.root_position)
    hand = "l_radiocarpal"
    target = {hand: Target(position=wp[body.index(hand)])}
    chain = body.chain(body.root, hand)
    r = manikin.solve_ik(body, rest, target, frozen=["l_elbow"], restarts=2)
    assert np.array_equal(r.pose.rotations[body.index("l_elbow")],
                          rest.rotations[body.index("l_elbow")])
    r = manikin.solve_ik(body, rest, target, base="l_shoulder")
    moved = {n for n in body.names
             if not np.array_equal(r.pose.rotations[body.index(n)],
                                   rest.rotations[body.index(n)])}
    assert moved and moved <= {"l_shoulder", "l_elbow", "l_radiocarpal"}
    r = manikin.solve_ik(body, rest, target, max_chain_length=2)
    moved = {n for n in body.names
             if not np.array_equal(r.pose.rotations[body.index(n)],
                                   rest.rotations[body.index(n)])}
    assert moved <= {"l_elbow", "l_radiocarpal"}
    assert chain[-3:] == ("l_shoulder", "l_elbow", "l_radiocarpal")
    with pytest.raises(SkeletonError, match="not below the base joint 'r_shoulder'"):
        manikin.solve_ik(body, rest, target, base="r_shoulder")


def test_root_moves_only_when_asked():
    sk = free_chain()
    rest = sk.rest_pose()
    far = {"c_end": Target(position=(0.0, 3.0, 0.0))}
    r = manikin.solve_ik(sk, rest, far)
    assert np.array_equal(r.pose.root_position, rest.root_position)
    assert np.array_equal(r.pose.rotations[0], rest.rotations[0])
    r = manikin.solve_ik(sk, rest, far, move_root="rotation")
    assert np.array_equal(r.pose.root_position, rest.root_position)
    r = manikin.solve_ik(sk, rest, far, move_root=True)
    assert r.converged and r.pose.root_position[1] > rest.root_position[1] + 0.5


def test_several_effectors_at_once(body):
    rest = body.rest_pose()
    rot = reachable(body, 1, 21)[0]
    wr, wp = forward_kinematics(body, rot, rest.root_position)
    targets = {n: Target(position=wp[body.index(n)]) for n in BODY_EFFECTORS}
    targets["l_radiocarpal"] = Target(position=wp[body.index("l_radiocarpal")],
                                      orientation=wr[body.index("l_radiocarpal")])
    r = manikin.solve_ik(body, rest, targets, restarts=2)
    assert r.converged
    assert r.position_error <= 1e-4 and r.orientation_error <= 1e-4
    assert set(r.errors) == set(BODY_EFFECTORS)
    assert np.isnan(r.orientation_errors[1]) and not np.isnan(r.orientation_errors[0])


def test_end_site_effector_and_weights():
    sk = arm7()
    t = {"hand": Target(position=(0.25, -0.35, 0.2), weight=2.0)}
    r = manikin.solve_ik(sk, sk.rest_pose(), t, restarts=2)
    assert r.converged
    np.testing.assert_allclose(hand_position(sk, r.pose), t["hand"].position, atol=1e-4)
    np.testing.assert_allclose(r.positions[0], hand_position(sk, r.pose), atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_pole_picks_the_bend_plane(method):
    sk = arm7()
    target = np.array([0.05, -0.35, 0.25])
    sides = []
    for pole in ((1.0, -0.3, 0.0), (-1.0, -0.3, 0.0)):
        t = {"hand": Target(position=target, pole=pole)}
        r = manikin.solve_ik(sk, sk.rest_pose(), t, method=method, restarts=2)
        assert r.converged
        wp = forward_kinematics(sk, r.pose.rotations, r.pose.root_position)[1]
        elbow = wp[sk.index("elbow")]
        u = target / np.linalg.norm(target)
        off_axis = elbow - (elbow @ u) * u
        sides.append(off_axis[0])
    assert sides[0] > 0.02 and sides[1] < -0.02, sides


@pytest.mark.parametrize("method", ["vector", "ccd"])
def test_pole_keeps_an_orientation_target(method):
    """The swivel toward a pole (the methods without a pole task) turns the elbow and keeps
    the hand's orientation: the wrist (a ball joint) turns back."""
    from manikin.models import humanoid

    sk = humanoid()
    rest = sk.rest_pose()
    hand, elbow, shoulder = (sk.index(n) for n in ("r_radiocarpal", "r_elbow", "r_shoulder"))
    WQ, WP = forward_kinematics(sk, rest.rotations, rest.root_position)
    goal = WP[shoulder] + [-0.05, -0.3, 0.3]  # in front, the elbow bent
    first = manikin.solve_ik(sk, rest, {"r_radiocarpal": goal}, method="dls",
                             base="r_shoulder")
    wq, wp = forward_kinematics(sk, first.pose.rotations, first.pose.root_position)
    u = (goal - wp[shoulder]) / np.linalg.norm(goal - wp[shoulder])
    out = wp[elbow] - wp[shoulder]
    out -= (out @ u) * u
    # a pole a quarter turn about the shoulder-hand axis from where the elbow is now
    pole = wp[shoulder] + 0.5 * u + np.cross(u, out) / np.linalg.norm(out)
    t = Target(position=goal, orientation=wq[hand], pole=pole)
    r = manikin.solve_ik(sk, first.pose, {"r_radiocarpal": t}, method=method,
                         base="r_shoulder")
    assert r.converged and r.orientation_error <= 1e-4 and r.position_error <= 1e-4
    wp2 = forward_kinematics(sk, r.pose.rotations, r.pose.root_position)[1]
    assert np.linalg.norm(wp2[elbow] - pole) < np.linalg.norm(wp[elbow] - pole) - 0.02
    assert within_limits(sk, r.pose.rotations).all()


def test_float32_pose_stays_float32():
    sk = arm7()
    rest = sk.rest_pose()
    pose = Pose(rest.rotations.astype(np.float32), rest.root_position.astype(np.float32))
    r = manikin.solve_ik(sk, pose, {"hand": (0.2, -0.4, 0.1)})
    assert r.pose.rotations.dtype == np.float32


@pytest.mark.parametrize("value, match", [
    ((np.nan, 0.0, 0.0), "finite"),
    ((np.inf, 0.0, 0.0), "finite"),
    ((1.0, 2.0), r"expected shape \(3,\)"),
    ("abc", "expected 3 numbers"),
])
def test_bad_target_positions(value, match):
    sk = arm7()
    with pytest.raises(TargetError, match=match):
        manikin.solve_ik(sk, sk.rest_pose(), {"hand": Target(position=value)})
    with pytest.raises(ManikinError, match=match):
        manikin.solve_ik(sk, sk.rest_pose(), {"hand": value})


def test_other_bad_inputs():
    sk = arm7()
    rest = sk.rest_pose()
    with pytest.raises(TargetError, match="orientation"):
        Target(orientation=(0.0, 0.0, 0.0, 0.0))
    with pytest.raises(TargetError, match="orientation"):
        Target(orientation=(1.0, np.nan, 0.0, 0.0))
    with pytest.raises(TargetError, match="weight"):
        Target(position=(0, 0, 0), weight=-1)
    with pytest.raises(TargetError, match="needs a position"):
        Target()
    with pytest.raises(UnknownJointError, match="Valid names: base, shoulder") as info:
        manikin.solve_ik(sk, rest, {"hnad": Target(position=(0, 0, 0))})
    assert "hand" in str(info.value)  # end sites are valid effectors and suggested
    with pytest.raises(ManikinError, match="valid methods: dls, jacobian_transpose"):
        manikin.solve_ik(sk, rest, {"hand": (0, 0, 0)}, method="newton")
    with pytest.raises(ManikinError, match="non-empty mapping"):
        manikin.solve_ik(sk, rest, {})
    with pytest.raises(ManikinError, match="tolerance"):
        manikin.solve_ik(sk, rest, {"hand": (0, 0, 0)}, tolerance=-1)
    with pytest.raises(ManikinError, match="max_iterations"):
        manikin.solve_ik(sk, rest, {"hand": (0, 0, 0)}, max_iterations=1.5)
    with pytest.raises(ShapeError, match=r"pose.rotations: expected \(5, 4\), got \(4, 4\)"):
        manikin.solve_ik(sk, Pose(np.zeros((4, 4)), np.zeros(3)), {"hand": (0, 0, 0)})
    bad = rest.rotations.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ShapeError, match="finite"):
        manikin.solve_ik(sk, Pose(bad, np.zeros(3)), {"hand": (0, 0, 0)})
    with pytest.raises(UnknownJointError, match="unknown joint 'elbw'"):
        manikin.solve_ik(sk, rest, {"hand": (0, 0, 0)}, frozen=["elbw"])
    with pytest.raises(ManikinError, match="nothing to move"):
        manikin.solve_ik(sk, rest, {"hand": (0, 0, 0)},
                         frozen=["shoulder", "elbow", "forearm", "wrist"])
