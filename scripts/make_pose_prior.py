"""Make ``src/manikin/models/data/pose_prior.json``: the natural IK solve's pose prior.

    PYTHONPATH=src python scripts/make_pose_prior.py [--step 4]

Fits real captures (below) onto the LOA2 humanoid with ``manikin.batch.fit_motion`` (every
``step``-th frame) and stores per joint coordinate the mean and standard deviation over all
frames (``manikin.ik.posture.prior_from_motions``). The captures of the sparse-point benchmark's
test set (``benchmarks/sparse_ik.py``: cmu_12_01_walk, cmu_131_02) are left out so the benchmark
measures poses the prior has not seen. Deterministic: the same captures give the same file.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import manikin
from manikin.batch.fit import fit_motion
from manikin.ik.posture import prior_from_motions
from manikin.models import humanoid
from manikin.motion import Motion

ROOT = Path(__file__).resolve().parents[1]
TRAIN = (  # (path, what) real captures, attribution in tests/data/bvh/README.md
    ("tests/data/bvh/cmu_131_01_maxfriendly.bvh", "CMU 131_01 start-walk-stop"),
    ("tests/data/bvh/cmu_131_03_maxfriendly_meters.bvh", "CMU 131_03 start-hop-stop"),
    ("tests/data/bvh/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", "PyMO expressive walk"),
    ("tests/data/bvh/pybvh_bvh_test1_mixed_orders.bvh", "pybvh test 1"),
    ("tests/data/bvh/pybvh_bvh_test3_fingers.bvh", "pybvh test 3"),
)
OUT = ROOT / "src/manikin/models/data/pose_prior.json"


def subsample(motion, step: int):
    return Motion(motion.skeleton, motion.rotations[::step], motion.root_positions[::step],
                  None if motion.translations is None else motion.translations[::step],
                  motion.frame_time * step, motion.name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=int, default=4)
    args = ap.parse_args()
    model = humanoid()
    frames = []
    sources = []
    for rel, what in TRAIN:
        m = subsample(manikin.load_bvh(ROOT / rel), args.step)
        fit = fit_motion(m)
        frames.append(fit.motion.rotations)
        sources.append({"file": rel, "what": what, "frames": int(len(fit.motion.rotations))})
        print(f"{rel}: {len(fit.motion.rotations)} frames, fit residual "
              f"{fit.errors.mean() * 100:.1f} cm")
    R = np.concatenate(frames)
    meta = {"made_by": "scripts/make_pose_prior.py", "step": args.step, "sources": sources,
            "model": "humanoid(loa=2)", "units": "radians, joint coordinates"}
    prior = prior_from_motions(model, R, meta)
    OUT.write_text(json.dumps(prior.to_dict(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT.relative_to(ROOT)}: {len(prior.names)} joints from {len(R)} poses")


if __name__ == "__main__":
    main()
