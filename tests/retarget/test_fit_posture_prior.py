"""``fit_motion(posture="prior")``: the humanoid joints no capture joint maps to (vertebrae
between matched ones, clavicles, neck) move toward the pose prior; the matched points stay."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.batch.fit import fit_motion
from manikin.constraints import coordinates_from_rotations
from manikin.errors import ManikinError
from manikin.ik import natural
from manikin.ik.posture import PosePrior

CLIP = Path(__file__).resolve().parent.parent / "data" / "bvh" / "cmu_12_01_walk.bvh"


def test_fit_motion_posture_prior_moves_unmatched_joints_toward_the_prior():
    m = manikin.load_bvh(CLIP)  # not one of the prior's clips
    m = replace(m, rotations=m.rotations[:60:3], root_positions=m.root_positions[:60:3])
    plain = fit_motion(m)
    settled = fit_motion(m, posture="prior")
    sk = plain.motion.skeleton
    matched = {p[1] for p in plain.retarget.pairs}
    prior = PosePrior.default()
    free = [n for n in prior.names if n not in matched and n in sk.names
            and not n.startswith(("l_carpal", "r_carpal", "l_metacarp", "r_metacarp",
                                  "l_tarsal", "r_tarsal", "l_tarsomet", "r_tarsomet"))]
    assert {"vl3", "vt6", "l_acromioclavicular"} <= set(free)

    mobility = natural._model(sk).mobility

    def distance(motion):
        """The natural solve's posture cost toward the prior: squared distance of the unmatched
        joints' coordinates from the prior's mean, weighted by stiffness (1 / mobility)."""
        C = coordinates_from_rotations(sk, motion.rotations)
        c = 0.0
        for n in free:
            k, j = prior.index[n], sk.index(n)
            a = int(prior.n_axes[k])
            c += float(np.sum((C[:, j, :a] - prior.mean[k, :a]) ** 2 / mobility[j, :a]))
        return c

    before, after = distance(plain.motion), distance(settled.motion)
    # a modest change on this capture (the retargeting already spreads the trunk's bend over
    # the vertebrae; the matched hips, vt1 and head leave a small null space): ~13 %
    assert after < 0.95 * before, (before, after)
    # the matched points stay where the retargeting put them (1 mm tolerance)
    moved = np.linalg.norm(settled.retarget.positions - plain.retarget.positions, axis=-1)
    assert moved.max() < 2e-3
    np.testing.assert_allclose(settled.errors, plain.errors, atol=2e-3)
    with pytest.raises(ManikinError, match="posture"):
        fit_motion(m, posture="comfy")
