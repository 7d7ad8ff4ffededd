"""The packed IK problem (``ik/_state.py``): named fields that read back what was packed, for
every solver; the early exit on a target already reached; the fast path's lazy result."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest
from helpers.ik_figures import arm7, hand_position, hard_arm

import manikin
from manikin.ik import METHODS, IKResult, Target, get_chain
from manikin.ik._attempts import CODES
from manikin.ik._state import (
    Output,
    Static,
    Targets,
    output_size,
    pack_problem,
    signature,
    target_layout,
    target_values,
    unpack_output,
    unpack_problem,
    unpack_targets,
)
from manikin.ik.fabrik import NO_TREE, Tree, pack_tree, unpack_tree

SOLVERS = tuple(m for m in METHODS if m != "natural")


@pytest.mark.parametrize("method", SOLVERS)
def test_named_fields_read_back_what_was_packed(method):
    sk = arm7()
    chain = get_chain(sk, ("hand", "elbow"))
    targets = [Target(position=(0.1, -0.3, 0.2), weight=2.0, pole=(0.0, 0.0, 1.0)),
               Target(position=(0.0, -0.2, 0.1), orientation=(0.0, 1.0, 0.0, 0.0),
                      orientation_weight=0.5)]
    ti = target_layout(chain, tuple(map(signature, targets)))
    fi = pack_tree(chain) if method == "fabrik" else NO_TREE
    fparams = (1e-4, 2e-4, 0.5, 0.7, 1e-3)
    iparams = (30, 1, 2, 9)
    pi, pf = pack_problem(chain, ti, fi, CODES[method], sk.offsets, fparams, iparams)
    code, S, ti2, fi2, off, fp, ip = unpack_problem(pi, pf)
    assert code == CODES[method]
    assert isinstance(S, Static)
    np.testing.assert_array_equal(S.parents, sk.parents)
    np.testing.assert_array_equal(S.rest, sk.rest_rotations)
    np.testing.assert_array_equal(S.lower, sk.lower)
    np.testing.assert_array_equal(S.twist_axes, sk.twist_axes)
    np.testing.assert_array_equal(S.eff_joint, chain.eff_joint)
    np.testing.assert_array_equal(S.eff_offset, chain.eff_offset)
    np.testing.assert_array_equal(S.modes != 0, chain.moved)
    assert S.dof_joint.shape == (chain.n_dof,) and S.scale[0] == chain.scale
    np.testing.assert_array_equal(off, sk.offsets)
    np.testing.assert_array_equal(fp, fparams)
    np.testing.assert_array_equal(ip, iparams)
    np.testing.assert_array_equal(fi2, fi)
    T = unpack_targets(target_values(targets, 2), ti2)
    assert isinstance(T, Targets)
    np.testing.assert_array_equal(T.tpos, [(0.1, -0.3, 0.2), (0.0, -0.2, 0.1)])
    np.testing.assert_array_equal(T.tori[1], (0.0, 1.0, 0.0, 0.0))
    np.testing.assert_array_equal(T.has_pos, [1, 1])
    np.testing.assert_array_equal(T.has_ori, [0, 1])
    np.testing.assert_array_equal(T.wpos, [2.0, 1.0])
    np.testing.assert_array_equal(T.wori, [2.0, 0.5])
    # rows: hand position 0-2, elbow position 3-5 and orientation 6-8, the hand's pole 9-11
    np.testing.assert_array_equal(T.row_pos, [0, 3])
    np.testing.assert_array_equal(T.row_ori, [-1, 6])
    np.testing.assert_array_equal(T.row_pole, [9, -1])
    assert T.pole_joint[1] == -1 and T.pole_joint[0] == sk.index("forearm")
    assert T.pole_base[0] == sk.index("elbow")
    np.testing.assert_array_equal(T.pole_pos[0], (0.0, 0.0, 1.0))
    assert T.pole_w[0] == pytest.approx(0.2) and T.n_rows[0] == 12
    if method == "fabrik":
        F = unpack_tree(fi2, len(sk.names), 2)
        assert isinstance(F, Tree)
        J = len(sk.names)
        # the effector points hang under their joints
        assert F.parent[J] == sk.index("wrist") and F.parent[J + 1] == sk.index("elbow")


def test_output_buffer_views():
    J, E = 5, 2
    out = np.arange(output_size(J, E), dtype=float)
    o = unpack_output(out, J, E)
    assert isinstance(o, Output)
    sizes = [v.size for v in o]
    assert sizes == [13 * E, 4 * J, 3, E, E, 3 * E, J] and sum(sizes) == out.size
    assert all(np.shares_memory(v, out) for v in o)
    starts = [int(v.reshape(-1)[0]) for v in o]
    assert starts == sorted(starts)  # in order, no overlap


@pytest.mark.parametrize("method", SOLVERS)
def test_a_target_already_reached_takes_no_iteration(method):
    sk = arm7()
    pose = manikin.Pose(sk.rest_rotations.copy(), np.zeros(3))
    pose.rotations[sk.index("elbow")] = (np.cos(0.4), -np.sin(0.4), 0.0, 0.0)  # bent, inside
    tg = {"hand": Target(position=hand_position(sk, pose))}
    for _ in range(2):  # the checked path, then the fast path
        r = manikin.solve_ik(sk, pose, tg, method=method, restarts=2)
        assert r.converged and r.iterations == 0 and r.restarts == 0
        assert r.position_error < 1e-12
        np.testing.assert_allclose(r.pose.rotations, pose.rotations, atol=1e-15)
        assert not np.shares_memory(r.pose.rotations, pose.rotations)


def test_fast_path_result_is_an_ordinary_result():
    sk = hard_arm()
    start = sk.rest_pose()
    tg = {"tip": Target(position=(0.1, -0.4, 0.2))}
    first = manikin.solve_ik(sk, start, tg, restarts=2)
    fast = manikin.solve_ik(sk, start, tg, restarts=2)
    assert type(first) is IKResult and isinstance(fast, IKResult)
    for f in dataclasses.fields(IKResult):
        a, b = getattr(first, f.name), getattr(fast, f.name)
        if isinstance(a, np.ndarray):
            np.testing.assert_array_equal(a, b)
        elif f.name == "pose":
            np.testing.assert_array_equal(a.rotations, b.rotations)
            np.testing.assert_array_equal(a.root_position, b.root_position)
            assert b.translations is None
        else:
            assert a == b, f.name
    assert repr(first) == repr(fast)
    again = pickle.loads(pickle.dumps(manikin.solve_ik(sk, start, tg, restarts=2)))
    np.testing.assert_array_equal(again.pose.rotations, first.pose.rotations)
    moved = dataclasses.replace(manikin.solve_ik(sk, start, tg, restarts=2), method="x")
    assert moved.method == "x" and moved.iterations == first.iterations
    np.testing.assert_array_equal(moved.position_errors, first.position_errors)
    np.testing.assert_array_equal(moved.pose.rotations, first.pose.rotations)


def test_prepared_solves_live_with_their_skeleton():
    sk = arm7()
    tg = {"hand": Target(position=(0.1, -0.4, 0.2))}
    manikin.solve_ik(sk, sk.rest_pose(), tg)
    assert len(sk._cache["ik.solve.prepared"]) == 1
    manikin.solve_ik(sk, sk.rest_pose(), tg)  # the same options: the same entry
    assert len(sk._cache["ik.solve.prepared"]) == 1
    other = arm7()  # an equal but new skeleton starts empty
    assert "ik.solve.prepared" not in other._cache
