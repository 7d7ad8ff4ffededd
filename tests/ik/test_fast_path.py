"""``solve_ik``'s fast path (a repeat call with the same skeleton, effectors and options) gives
exactly what the fully checked path gives, never shares arrays between results, and still
reports bad input with the checked path's errors."""

from __future__ import annotations

import copy
import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest
from helpers.ik_figures import arm7, hand_position, hard_arm

import manikin
from manikin.constraints import rotations_from_coordinates
from manikin.errors import ShapeError
from manikin.ik import IKResult, Target, TargetError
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


SOLVERS = tuple(m for m in manikin.ik.METHODS if m != "natural")


def checked(sk, pose, targets, method, **kw):
    """The fully checked path for ``solve_ik``'s default options (``kw``: tolerance, restarts)."""
    return solve_module._solve_checked(
        sk, pose, targets, method, kw.get("tolerance", 1e-4), None, None, None, None,
        kw.get("restarts", 0), None, 0, None, (), None, False, None)


@pytest.mark.parametrize("method", SOLVERS)
def test_a_reached_target_gives_the_checked_result_on_both_paths(method):
    # the elbow on its upper bound: reported at_limit; the shoulder inside its box
    sk = arm7()
    coords = np.zeros((len(sk.names), 3))
    coords[sk.index("shoulder")] = (0.3, 0.4, -0.2)
    coords[sk.index("elbow"), 0] = sk.upper[sk.index("elbow"), 0]
    pose = manikin.Pose(rotations_from_coordinates(sk, coords), np.zeros(3))
    tg = {"hand": Target(position=hand_position(sk, pose))}
    sk._cache.pop("ik.solve.prepared", None)
    first = manikin.solve_ik(sk, pose, tg, method=method, restarts=2)
    fast = manikin.solve_ik(sk, pose, tg, method=method, restarts=2)
    assert type(first) is not type(fast)  # the second call took the prepared plan
    same(first, fast)
    same(fast, checked(sk, pose, tg, method, restarts=2))
    assert fast.converged and fast.iterations == 0 and fast.restarts == 0
    assert fast.at_limit == ("elbow",)
    assert fast.position_error < 1e-12 and np.isnan(fast.orientation_errors).all()


def test_weights_on_the_position_only_fast_path():
    sk = arm7()
    pose = sk.rest_pose()
    far = {"hand": Target(position=(0.2, -0.3, 0.25), weight=2.5, orientation_weight=0.3)}
    plain = {"hand": Target(position=(0.2, -0.3, 0.25))}
    for tg in (far, plain, far):  # the fast path resets the weights between calls
        manikin.solve_ik(sk, pose, tg, method="jacobian_transpose", tolerance=1e-7)
        fast = manikin.solve_ik(sk, pose, tg, method="jacobian_transpose", tolerance=1e-7)
        same(fast, checked(sk, pose, tg, "jacobian_transpose", tolerance=1e-7))


def test_bad_poses_on_the_fast_path_raise_the_checked_errors():
    sk = arm7()
    pose = sk.rest_pose()
    tg = {"hand": Target(position=(0.1, -0.4, 0.2))}
    manikin.solve_ik(sk, pose, tg)
    manikin.solve_ik(sk, pose, tg)  # prepared
    zero = pose.rotations.copy()
    zero[sk.index("elbow")] = 0.0
    with pytest.raises(ShapeError, match="pose.rotations: zero quaternion"):
        manikin.solve_ik(sk, manikin.Pose(zero, pose.root_position), tg)
    with pytest.raises(ShapeError, match="finite"):
        manikin.solve_ik(sk, manikin.Pose(pose.rotations, np.array([0.0, np.inf, 0.0])), tg)
    with pytest.raises(ShapeError, match=r"pose.root_position: expected \(3,\)"):
        manikin.solve_ik(sk, manikin.Pose(pose.rotations, np.zeros(2)), tg)
    with pytest.raises(ShapeError, match="numeric"):
        manikin.solve_ik(sk, manikin.Pose([["a"] * 4] * len(sk.names), np.zeros(3)), tg)
    with pytest.raises(TargetError, match="effector names must be strings"):
        manikin.solve_ik(sk, pose, {1: Target(position=(0, 0, 0))})
    # lists instead of arrays: the checked path, the same answer
    same(manikin.solve_ik(sk, pose, tg),
         manikin.solve_ik(sk, manikin.Pose(pose.rotations.tolist(),
                                           pose.root_position.tolist()), tg))


def test_a_fast_result_fills_its_fields_on_first_access():
    sk = hard_arm()
    start = sk.rest_pose()
    tg = {"tip": Target(position=(0.1, -0.4, 0.2))}
    ref = manikin.solve_ik(sk, start, tg, restarts=2)
    r = manikin.solve_ik(sk, start, tg, restarts=2)
    assert "converged" not in r.__dict__  # nothing made yet
    assert r.converged == ref.converged and r.iterations == ref.iterations
    assert "pose" not in r.__dict__  # the scalars did not make the arrays
    same(ref, r)
    assert list(r.errors) == ["tip"] and r.position_error == ref.position_error
    # pickled and copied before any field was read: an ordinary IKResult with the same values
    for made in (pickle.loads(pickle.dumps(manikin.solve_ik(sk, start, tg, restarts=2))),
                 copy.copy(manikin.solve_ik(sk, start, tg, restarts=2)),
                 dataclasses.replace(manikin.solve_ik(sk, start, tg, restarts=2))):
        assert type(made) in (IKResult, type(r))
        same(ref, made)
    with pytest.raises(AttributeError):
        r.no_such_field  # noqa: B018
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.converged = False


def test_reached_targets_of_several_effectors(body):
    names = [n for n in ("l_radiocarpal", "r_radiocarpal", "skullbase") if n in body]
    pose = body.rest_pose()
    wr, wp = forward_kinematics(body, pose.rotations, pose.root_position)
    tg = {n: Target(position=wp[body.index(n)], orientation=wr[body.index(n)]) for n in names}
    first = manikin.solve_ik(body, pose, tg, method="dls")
    fast = manikin.solve_ik(body, pose, tg, method="dls")
    same(first, fast)
    assert fast.converged and fast.iterations == 0
    assert fast.effectors == tuple(names)
    assert max(fast.position_errors) < 1e-12 and max(fast.orientation_errors) < 1e-6
