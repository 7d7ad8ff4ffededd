"""The positions-only ``forward_positions`` and the threaded loops (``threads=``) give the same
bits as one-thread ``forward_kinematics``."""

import numpy as np
import pytest

from manikin import forward_kinematics, forward_positions, models
from manikin.constraints import random_rotations
from manikin.errors import ShapeError


@pytest.fixture(scope="module")
def figure():
    sk = models.humanoid(loa=2)
    rot = random_rotations(sk, 1300, seed=3)  # more than two chunks of the threaded loops
    root = np.random.default_rng(3).normal(size=(1300, 3))
    return sk, rot, root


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
