"""The natural whole-body solve: the drag behaviour users notice, on the LOA2 adult."""

import numpy as np
import pytest

import manikin
from manikin import Target, forward_kinematics
from manikin.constraints import within_limits
from manikin.errors import ManikinError
from manikin.models import humanoid
from manikin.rotations import quat_apply

HAND, OTHER = "r_radiocarpal", "l_radiocarpal"
FEET = ("l_talocrural", "r_talocrural")


@pytest.fixture(scope="module")
def adult():
    return humanoid()


def _world(sk, pose):
    return forward_kinematics(sk, np.asarray(pose.rotations), np.asarray(pose.root_position))


def _trunk_tilt(sk, WQ) -> float:
    """Degrees between the upper trunk's up axis and the vertical."""
    up = quat_apply(WQ[sk.index("vt1")], np.array([0.0, 1.0, 0.0]))
    return float(np.degrees(np.arccos(np.clip(up[1], -1.0, 1.0))))


@pytest.mark.parametrize("move_root", [False, True])
def test_raising_a_hand_moves_the_arm_not_the_body(adult, move_root):
    sk = adult
    rest = sk.rest_pose()
    WQ, WP = _world(sk, rest)
    target = WP[sk.index(HAND)] + [0.0, 0.45, 0.0]
    r = manikin.solve_ik(sk, rest, {HAND: Target(position=target)}, move_root=move_root)
    assert r.method == "natural" and r.converged
    WQ2, WP2 = _world(sk, r.pose)
    assert np.linalg.norm(WP2[sk.index(HAND)] - target) < 1e-4
    assert _trunk_tilt(sk, WQ2) <= 10.0
    assert np.linalg.norm(WP2[sk.index(OTHER)] - WP[sk.index(OTHER)]) <= 0.02
    for f in FEET:
        assert np.linalg.norm(WP2[sk.index(f)] - WP[sk.index(f)]) < 1e-4
    assert within_limits(sk, r.pose.rotations).all()
    # the previous default bends the trunk instead (what issue 9 reported)
    d = manikin.solve_ik(sk, rest, {HAND: Target(position=target)}, method="dls")
    assert _trunk_tilt(sk, _world(sk, d.pose)[0]) > 20.0


def test_dragging_beyond_reach_leans_smoothly(adult):
    sk = adult
    rest = sk.rest_pose()
    _, WP0 = _world(sk, rest)
    # a relaxed start: the hand 10 cm up and forward, the elbow bent (from an exactly straight
    # arm the first centimetre of a drag bends the elbow by many degrees: geometry)
    pose = manikin.solve_ik(sk, rest, {HAND: WP0[sk.index(HAND)] + [0.0, 0.1, 0.1]}).pose
    WQ, WP = _world(sk, pose)
    start = WP[sk.index(HAND)]
    shoulder = WP[sk.index("r_shoulder")]
    # out to the side and up, to 40 cm past the arm's reach, in steps of about 1.5 cm
    direction = np.array([-0.8, 0.6, 0.0])
    end = shoulder + direction * (0.62 + 0.40)
    last = WP
    tilts = []
    for s in np.linspace(0.0, 1.0, 81)[1:]:
        goal = (1 - s) * start + s * end
        r = manikin.solve_ik(sk, pose, {HAND: Target(position=goal)})
        pose = r.pose
        WQ2, WP2 = _world(sk, pose)
        jump = np.linalg.norm(WP2 - last, axis=1).max()
        assert jump <= 0.05, (s, jump)
        last = WP2
        tilts.append(_trunk_tilt(sk, WQ2))
    assert not r.converged  # out of reach: the closest pose, reported as such
    # the body leans toward the target: the trunk tilts, to the right (−X) side
    assert tilts[-1] > 3.0
    lean = WP2[sk.index("vt1")] - WP[sk.index("vt1")]
    assert lean[0] < -0.01
    # the hand gets as close as the stretched arm and the leaning trunk allow
    assert r.position_errors[0] < 0.40 - 0.02
    assert within_limits(sk, pose.rotations).all()


def test_soft_reach_gives_up_a_few_mm_near_full_extension_and_says_so(adult):
    sk = adult
    rest = sk.rest_pose()
    _, WP = _world(sk, rest)
    arm = (np.linalg.norm(sk.offsets[sk.index("r_elbow")])
           + np.linalg.norm(sk.offsets[sk.index(HAND)]))
    goal = {HAND: Target(position=WP[sk.index("r_shoulder")] + [0.0, 0.0, arm - 0.01])}
    soft = manikin.solve_ik(sk, rest, goal)  # default soft_reach 0.06: 3.5 cm on this arm
    assert not soft.converged  # honest: the target is reachable, the soft aim stops short
    assert 1e-3 < soft.position_errors[0] < 0.015
    exact = manikin.solve_ik(sk, rest, goal, soft_reach=0.0)
    assert exact.converged and exact.position_errors[0] < 1e-4
    with pytest.raises(ManikinError, match="soft_reach"):
        manikin.solve_ik(sk, rest, goal, method="dls", soft_reach=0.06)
    with pytest.raises(ManikinError, match="soft_reach"):
        manikin.solve_ik(sk, rest, goal, soft_reach=-1.0)


def test_a_knee_pole_turns_the_knee_where_it_points(adult):
    sk = adult
    rest = sk.rest_pose()
    _, WP = _world(sk, rest)
    ankle, knee = sk.index("l_talocrural"), sk.index("l_knee")
    goal = WP[ankle] + [0.0, 0.3, 0.15]  # a lifted, bent leg
    x = {}
    for side, dx in (("out", 0.6), ("in", -0.6)):
        pole = WP[knee] + [dx, 0.0, 0.5]
        r = manikin.solve_ik(sk, rest, {"l_talocrural": Target(position=goal, pole=pole)})
        assert r.method == "natural" and r.converged
        _, WP2 = _world(sk, r.pose)
        x[side] = WP2[knee, 0]
    assert x["out"] > WP[knee, 0] + 0.02  # the knee goes out (+X for the left leg)
    assert x["in"] < x["out"] - 0.04
    # without a pole the knee bends forward, over the foot
    r = manikin.solve_ik(sk, rest, {"l_talocrural": Target(position=goal)})
    _, WP3 = _world(sk, r.pose)
    assert WP3[knee, 2] > WP[knee, 2] + 0.1


def test_default_method_and_options(adult):
    arm = manikin.load_urdf("tests/data/urdf/human_arm_7dof.urdf")
    r = manikin.solve_ik(arm, arm.rest_pose(), {"hand_tip": (0.2, -0.4, 0.2)})
    assert r.method == "dls"  # not a humanoid
    rest = adult.rest_pose()
    _, WP = _world(adult, rest)
    t = {HAND: Target(position=WP[adult.index(HAND)] + [0.1, 0.2, 0.2])}
    a = manikin.solve_ik(adult, rest, t)
    b = manikin.solve_ik(adult, a.pose, t)  # continuity: a solved pose stays put
    assert np.abs(_world(adult, b.pose)[1] - _world(adult, a.pose)[1]).max() < 1e-3
    p = manikin.solve_ik(adult, rest, t, posture="prior")
    assert p.converged
    with pytest.raises(ManikinError, match="posture"):
        manikin.solve_ik(adult, rest, t, posture="comfy")


def test_balance_keeps_the_centre_of_mass_over_the_feet(adult):
    from manikin.ik.balance import centre_of_mass, outside, support_polygon

    sk = adult
    rest = sk.rest_pose()
    _, WP = _world(sk, rest)
    goal = {HAND: Target(position=WP[sk.index(HAND)] + [0.0, 0.5, 0.9])}  # far in front
    polygon = support_polygon(sk, rest)
    gaps = {}
    for balance in (False, True):
        r = manikin.solve_ik(sk, rest, goal, move_root=True, balance=balance)
        assert r.converged and r.method == "natural"
        _, WP2 = _world(sk, r.pose)
        for f in FEET:  # the feet stay planted
            assert np.linalg.norm(WP2[sk.index(f)] - WP[sk.index(f)]) < 1e-4
        gaps[balance] = np.linalg.norm(outside(polygon, centre_of_mass(sk, r.pose)[[0, 2]]))
        assert within_limits(sk, r.pose.rotations).all()
    assert gaps[False] > 0.03  # without balance the body tips past the toes
    assert gaps[True] == 0.0  # with it the centre of mass is over the feet
    with pytest.raises(ManikinError, match="balance"):
        manikin.solve_ik(sk, rest, goal, balance=True)  # the root must be free
