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
