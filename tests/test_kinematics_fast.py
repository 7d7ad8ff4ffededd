"""The fast FK paths give the same bits as ``forward_kinematics``: the prepared ``FKModel``,
the positions-only ``forward_positions`` and the threaded loops."""

import numpy as np
import pytest

from manikin import FKModel, forward_kinematics, forward_positions, models
from manikin.constraints import random_rotations
from manikin.errors import ShapeError


@pytest.fixture(scope="module")
def figure():
    sk = models.humanoid(loa=2)
    rot = random_rotations(sk, 1300, seed=3)  # more than two chunks of the threaded loops
    root = np.random.default_rng(3).normal(size=(1300, 3))
    return sk, rot, root


def test_prepared_model_matches_and_reuses_its_buffers(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    wr, wp = forward_kinematics(sk, rot[:2], root[:2])
    r0, p0 = model(np.ascontiguousarray(rot[0]), root[0].copy())
    np.testing.assert_array_equal(r0, wr[0])
    np.testing.assert_array_equal(p0, wp[0])
    r1, p1 = model(np.ascontiguousarray(rot[1]), root[1].copy())
    assert r1 is r0 and p1 is p0 and np.shares_memory(r0, model.world)  # overwritten
    np.testing.assert_array_equal(p1, wp[1])
    np.testing.assert_array_equal(model.world[:, 4:], wp[1])


def test_prepared_model_converts_other_arrays_and_refuses_bad_shapes(figure):
    sk, rot, root = figure
    model = FKModel(sk)
    wr, wp = forward_kinematics(sk, rot[1], root[1])
    readonly = np.ascontiguousarray(rot[1])
    readonly.setflags(write=False)
    for q in (readonly, rot[1].tolist(), np.asfortranarray(rot[1])):
        _, p = model(q, list(root[1]))
        np.testing.assert_array_equal(p, wp)
    _, p32 = model(rot[1].astype(np.float32), root[1])  # converted to float64
    np.testing.assert_allclose(p32, wp, atol=1e-6)
    model(np.ascontiguousarray(rot[0]), root[0].copy())
    before = model.world.copy()
    for q, r in ((rot[:2], root[0]), (rot[0][:, :3], root[0]), (rot[0], root[0][:2])):
        with pytest.raises(ShapeError, match="FKModel: expected rotations"):
            model(np.ascontiguousarray(q), np.ascontiguousarray(r))
    np.testing.assert_array_equal(model.world, before)  # a refused call writes nothing
    with pytest.raises(ShapeError, match="FKModel: rotations"):
        model(np.full((len(sk.names), 4), "x"), root[0])


@pytest.mark.parametrize("threads", [None, 1, 2])
def test_positions_only_and_threads_give_the_same_bits(figure, threads):
    sk, rot, root = figure
    wr, wp = forward_kinematics(sk, rot, root)
    np.testing.assert_array_equal(forward_positions(sk, rot, root, threads=threads), wp)
    tr, tp = forward_kinematics(sk, rot, root, threads=threads)
    np.testing.assert_array_equal(tr, wr)
    np.testing.assert_array_equal(tp, wp)
    trans = np.broadcast_to(sk.offsets * 1.1, rot.shape[:1] + sk.offsets.shape)
    np.testing.assert_array_equal(forward_positions(sk, rot, root, trans, threads=threads),
                                  forward_kinematics(sk, rot, root, trans)[1])
    out = np.empty_like(wp)
    assert forward_positions(sk, rot, root, out=out, threads=threads) is not None
    np.testing.assert_array_equal(out, wp)


def test_bad_thread_counts_are_refused(figure):
    sk, rot, root = figure
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ShapeError, match="threads"):
            forward_positions(sk, rot[:3], root[:3], threads=bad)
