"""The positions-only ``forward_positions`` (equal to ``forward_kinematics``'s positions up to
rounding) and batches split over threads (``threads=``: the same bits as one thread)."""

import numpy as np
import pytest

from manikin import forward_kinematics, forward_positions, models
from manikin.constraints import random_rotations
from manikin.errors import ShapeError


@pytest.fixture(scope="module")
def figure():
    sk = models.humanoid(loa=2)
    rot = random_rotations(sk, 1300, seed=3)  # three tasks of 512 poses over two threads
    root = np.random.default_rng(3).normal(size=(1300, 3))
    return sk, rot, root


@pytest.mark.parametrize("threads", [None, 1, 2])
def test_positions_only_and_threads(figure, threads):
    sk, rot, root = figure
    wr, wp = forward_kinematics(sk, rot, root)
    one = forward_positions(sk, rot, root)
    np.testing.assert_allclose(one, wp, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(forward_positions(sk, rot, root, threads=threads), one)
    tr, tp = forward_kinematics(sk, rot, root, threads=threads)
    np.testing.assert_array_equal(tr, wr)
    np.testing.assert_array_equal(tp, wp)
    trans = np.broadcast_to(sk.offsets * 1.1, rot.shape[:1] + sk.offsets.shape)
    np.testing.assert_array_equal(forward_positions(sk, rot, root, trans, threads=threads),
                                  forward_positions(sk, rot, root, trans))
    np.testing.assert_allclose(forward_positions(sk, rot, root, trans),
                               forward_kinematics(sk, rot, root, trans)[1], rtol=0, atol=1e-13)
    out = np.empty_like(wp)
    forward_positions(sk, rot, root, out=out, threads=threads)
    np.testing.assert_array_equal(out, one)


def test_a_split_batch_is_computed_whole(figure):
    sk, rot, root = figure
    out = np.full((1300, len(sk.names), 3), np.nan)
    forward_positions(sk, rot, root, out=out, threads=2)
    assert not np.isnan(out).any()  # every task ran, up to the last short one
    r32 = rot.astype(np.float32)
    np.testing.assert_array_equal(forward_positions(sk, r32, root, threads=2),
                                  forward_positions(sk, r32, root))


def test_bad_thread_counts_are_refused(figure):
    sk, rot, root = figure
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ShapeError, match="threads"):
            forward_positions(sk, rot[:3], root[:3], threads=bad)
