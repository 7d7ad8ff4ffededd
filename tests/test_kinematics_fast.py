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
    assert r1 is r0 or np.shares_memory(r1, r0)  # the same buffers, overwritten
    np.testing.assert_array_equal(p1, wp[1])
    with pytest.raises(ShapeError, match="FKModel"):
        model(rot[0].astype(np.float32), root[0])
    with pytest.raises(ShapeError, match="FKModel"):
        model(rot[:2], root[0])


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
