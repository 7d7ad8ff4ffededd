"""``solve_ik``'s fast path (a repeat call with the same skeleton, effectors and options) gives
exactly what the fully checked path gives, never shares arrays between results, and still
reports bad input with the checked path's errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.errors import ShapeError
from manikin.ik import Target, TargetError
from manikin.ik import solve as solve_module
from manikin.io.urdf import pose_from_configuration
from manikin.kinematics import forward_kinematics

URDF = Path(__file__).resolve().parent.parent / "data" / "urdf" / "human_arm_7dof.urdf"
TIP = "hand_tip"


@pytest.fixture(scope="module")
def arm():
    sk = manikin.load_urdf(URDF)
    n = sum(1 for k in sk.kinds if k == "hinge")
    rng = np.random.default_rng(7)
    moving = [i for i, k in enumerate(sk.kinds) if k == "hinge"]
    lo, hi = sk.lower[moving, 0], sk.upper[moving, 0]
    start = pose_from_configuration(sk, np.clip(np.zeros(n), lo, hi))
    goals = []
    for q in rng.uniform(lo, hi, size=(12, n)):
        p = pose_from_configuration(sk, q)
        wr, wp = forward_kinematics(sk, p.rotations, p.root_position)
        goals.append((wp[sk.index(TIP)], wr[sk.index(TIP)]))
    return sk, start, goals


def same(a, b):
    assert np.array_equal(a.pose.rotations, b.pose.rotations)
    assert np.array_equal(a.pose.root_position, b.pose.root_position)
    assert a.converged == b.converged and a.iterations == b.iterations
    assert a.restarts == b.restarts and a.at_limit == b.at_limit
    assert a.effectors == b.effectors and a.method == b.method
    assert np.array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.position_errors, b.position_errors)
    np.testing.assert_array_equal(a.orientation_errors, b.orientation_errors)


@pytest.mark.parametrize("orientation", [False, True])
def test_repeat_calls_equal_the_checked_path(arm, orientation):
    sk, start, goals = arm
    sk._cache.pop("ik.solve.prepared", None)
    kw = {"restarts": 3, "tolerance": 1e-4}
    results = []
    for p, q in goals:
        t = Target(position=p, orientation=q if orientation else None)
        fast = manikin.solve_ik(sk, start, {TIP: t}, **kw)
        results.append(fast)
        # a bare position, or a Target subclass, always takes the checked path
        checked = solve_module._solve_checked(
            sk, start, {TIP: t}, "dls", 1e-4, None, None, None, None, 3, None, 0, None, (), None,
            False, None)
        same(fast, checked)
    assert sk._cache.get("ik.solve.prepared"), "the fast path was never prepared"
    assert sum(r.converged for r in results) >= len(results) - 1
    # no two results share arrays
    a, b = results[0], results[1]
    assert not np.shares_memory(a.pose.rotations, b.pose.rotations)
    assert not np.shares_memory(a.positions, b.positions)
    assert not np.shares_memory(a.pose.rotations, start.rotations)


def test_layout_change_and_bad_input_after_a_prepared_call(arm):
    sk, start, goals = arm
    p, q = goals[0]
    first = manikin.solve_ik(sk, start, {TIP: Target(position=p)})
    # the same key with another layout (an orientation too) is solved, not mis-packed
    both = manikin.solve_ik(sk, start, {TIP: Target(position=p, orientation=q)})
    assert np.isfinite(both.orientation_errors).all()
    assert np.isnan(first.orientation_errors).all()
    # a bare position on the same key: the checked path, same answer
    bare = manikin.solve_ik(sk, start, {TIP: tuple(p)})
    same(first, bare)
    bad = start.rotations.copy()
    bad[2] = np.nan
    with pytest.raises(ShapeError, match="finite"):
        manikin.solve_ik(sk, manikin.Pose(bad, start.root_position), {TIP: Target(position=p)})
    with pytest.raises(ShapeError, match=r"expected \(\d+, 4\)"):
        manikin.solve_ik(sk, manikin.Pose(start.rotations[:-1], start.root_position),
                         {TIP: Target(position=p)})
    # a pole with a method that swivels after its kernel: never prepared, the same answer twice
    poled = {TIP: Target(position=p, pole=(0, 1, 1))}
    same(manikin.solve_ik(sk, start, poled, method="ccd"),
         manikin.solve_ik(sk, start, poled, method="ccd"))
    with pytest.raises(TargetError, match="pole_joint given without a pole"):
        Target(position=p, pole_joint="elbow")
    # float32 in, float32 out, on a key prepared with float64
    r32 = manikin.solve_ik(sk, manikin.Pose(start.rotations.astype(np.float32),
                                            start.root_position.astype(np.float32)),
                           {TIP: Target(position=p)})
    assert r32.pose.rotations.dtype == np.float32
