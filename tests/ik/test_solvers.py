"""Every method converges on seeded reachable targets and keeps every joint inside its limits
at every iteration."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.ik_figures import BODY_EFFECTORS, arm7, free_chain, hard_arm, reachable

import manikin
from manikin.constraints import within_limits
from manikin.ik import METHODS, Target
from manikin.kinematics import end_site_positions, forward_kinematics
from manikin.rotations import quat_angle_between


def effector_positions(sk, rot, root, names):
    wr, wp = forward_kinematics(sk, rot, root)
    es = end_site_positions(sk, wr, wp) if sk.end_site_names else None
    out = []
    for n in names:
        if n in sk:
            out.append(wp[sk.index(n)])
        else:
            out.append(es[sk.end_site_names.index(n)])
    return np.array(out), wr


def position_targets(sk, names, n, seed):
    rest = sk.rest_pose()
    rots = reachable(sk, n, seed)
    for rot in rots:
        pos, _ = effector_positions(sk, rot, rest.root_position, names)
        yield {name: Target(position=p) for name, p in zip(names, pos, strict=True)}


def check_result(sk, result, targets, tol):
    pos, wr = effector_positions(sk, result.pose.rotations, result.pose.root_position,
                                 list(targets))
    for e, t in enumerate(targets.values()):
        if t.position is not None:
            err = np.linalg.norm(pos[e] - t.position)
            assert err == pytest.approx(result.position_errors[e], abs=1e-12)
            if result.converged:
                assert err <= tol
    assert within_limits(sk, result.pose.rotations).all()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("make, effector", [(arm7, "hand"), (hard_arm, "tip")])
def test_reaches_seeded_targets_on_an_arm(method, make, effector):
    sk = make()
    rest = sk.rest_pose()
    converged = 0
    n = 25
    for targets in position_targets(sk, [effector], n, seed=11):
        r = manikin.solve_ik(sk, rest, targets, method=method, restarts=2)
        check_result(sk, r, targets, 1e-4)
        converged += r.converged
    assert converged >= n - 1, f"{method}: {converged}/{n}"


@pytest.mark.parametrize("method", METHODS)
def test_full_pose_targets(method):
    sk = arm7()
    rest = sk.rest_pose()
    rots = reachable(sk, 10, seed=3)
    converged = 0
    for rot in rots:
        pos, wr = effector_positions(sk, rot, rest.root_position, ["hand"])
        t = {"hand": Target(position=pos[0], orientation=wr[sk.index("wrist")])}
        r = manikin.solve_ik(sk, rest, t, method=method, tolerance=1e-4, restarts=3)
        check_result(sk, r, t, 1e-4)
        if r.converged:
            q = forward_kinematics(sk, r.pose.rotations, r.pose.root_position)[0]
            assert quat_angle_between(q[sk.index("wrist")], t["hand"].orientation) <= 1e-4
            assert r.orientation_errors[0] <= 1e-4
        converged += r.converged
    assert converged >= 9, f"{method}: {converged}/10"


@pytest.mark.parametrize("method", METHODS)
def test_whole_body_five_effectors(method, body):
    rest = body.rest_pose()
    n = 4
    converged = 0
    for targets in position_targets(body, BODY_EFFECTORS, n, seed=5):
        r = manikin.solve_ik(body, rest, targets, method=method, restarts=1)
        check_result(body, r, targets, 1e-4)
        # the free root stays where it was
        np.testing.assert_array_equal(r.pose.rotations[0], rest.rotations[0])
        np.testing.assert_array_equal(r.pose.root_position, rest.root_position)
        converged += r.converged
    assert converged >= n - 1, f"{method}: {converged}/{n}"


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("make, effector", [(arm7, "hand"), (hard_arm, "tip"),
                                            (free_chain, "c_end")])
def test_limits_hold_at_every_iteration(method, make, effector):
    """Runs stopped after 0, 1, 2, ... iterations are the intermediate poses."""
    sk = make()
    # start outside the limits: the solvers project first
    start = manikin.Pose(reachable(sk, 1, 2, keep_root=False)[0] * 0 + [0.0, 1.0, 0.0, 0.0],
                         sk.rest_pose().root_position)
    targets = next(position_targets(sk, [effector], 1, seed=8))
    for k in range(0, 8):
        r = manikin.solve_ik(sk, start, targets, method=method, max_iterations=k, nudges=0)
        assert r.iterations <= k
        moved = [sk.index(n) for n in sk.names if n in get_moved(sk, effector)]
        assert within_limits(sk, r.pose.rotations)[moved].all(), (method, k)


def get_moved(sk, effector):
    from manikin.ik import get_chain

    return get_chain(sk, (effector,)).moved_names


@pytest.mark.parametrize("method", METHODS)
def test_sensitivity_and_step_are_honoured(method):
    sk = arm7()
    targets = next(position_targets(sk, ["hand"], 1, seed=4))
    start = sk.rest_pose()
    r = manikin.solve_ik(sk, start, targets, method=method, max_iterations=1, step=0.01,
                         nudges=0)
    d = quat_angle_between(r.pose.rotations, start.rotations)
    # every DOF moves at most `step` per iteration (a ball joint: up to 3 axes at once)
    assert d.max() <= 3 * 0.01 + 1e-9
