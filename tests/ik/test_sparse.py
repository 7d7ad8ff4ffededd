"""Sparse-point reconstruction on a small cut of a real capture (the benchmark's protocols:
``benchmarks/sparse_ik.py``; bounds are what the solver meets here, with a margin)."""

from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.batch.fit import fit_motion
from manikin.ik.sparse import pose_errors, reconstruct
from manikin.motion import Motion

DATA = Path(__file__).resolve().parents[1] / "data" / "bvh"


@pytest.fixture(scope="module")
def truth():
    m = manikin.load_bvh(DATA / "cmu_12_01_walk.bvh")
    sl = slice(0, 80, 10)  # 8 poses, every 10th frame
    sub = Motion(m.skeleton, m.rotations[sl], m.root_positions[sl], None, m.frame_time * 10,
                 m.name)
    fit = fit_motion(sub)
    sk = fit.motion.skeleton
    joints = [n for n in fit.targets if n in sk.names]
    return sk, fit.motion.rotations, fit.motion.root_positions, sub.frame_time, joints


@pytest.mark.parametrize(("protocol", "bound"), [("6 points", 0.012), ("3 points", 0.13)])
def test_natural_rebuilds_captured_poses(truth, protocol, bound):
    sk, R, P, dt, joints = truth
    r, p, _, conv = reconstruct(sk, R, P, protocol, method="natural", posture="prior")
    e = pose_errors(sk, joints, R, P, r, p, dt)
    print(protocol, e)
    assert e["mpjpe"] <= bound
    if protocol == "6 points":
        assert e["jitter"] <= 1.5 * e["jitter_truth"]
    assert conv.mean() >= 0.75  # the tracked points themselves are reached
    assert manikin.constraints.within_limits(sk, r).all()
    # the solve turns the points into whole poses: joints without a point are placed too
    assert np.isfinite(e["angle"]) and e["angle"] < np.radians(30)


def test_a_placed_pelvis_is_held_and_the_legs_are_met_in_closed_form(truth):
    # 6 points: the pelvis target fixes the root, so the root is placed on it and held (the
    # legs and the trunk become separate systems); the legs' two-bone start meets the ankle
    # positions before any iteration (the ankle turns toward its target orientation, which its
    # two axes meet only in part: the leg's swivel is left to the iterations), and a few
    # iterations meet the ankles' orientations too
    sk, R, P, dt, joints = truth
    from manikin.ik.sparse import PROTOCOLS, frame_targets
    from manikin.kinematics import forward_kinematics

    WQ, WP = forward_kinematics(sk, R, P)
    names = PROTOCOLS["6 points"]
    for f in (0, 4):
        goal = frame_targets(names, WQ[f], WP[f], sk)
        for its in (0, 6):
            r = manikin.solve_ik(sk, sk.rest_pose(), goal, method="natural", posture="prior",
                                 move_root=True, max_iterations=its)
            assert np.allclose(r.pose.root_position, WP[f, 0], atol=1e-12)
            q = np.asarray(r.pose.rotations)[0]
            assert abs(abs(q @ WQ[f, 0]) - 1.0) < 1e-12
            for foot in ("l_talocrural", "r_talocrural"):
                pos, ori = r.errors[foot]
                assert pos < 1e-9 if its == 0 else pos < 1e-6, (f, its, foot, pos)
                assert ori < 0.3 if its == 0 else ori < 1e-6, (f, its, foot, ori)
