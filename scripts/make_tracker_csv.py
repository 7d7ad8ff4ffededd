"""Make ``tests/data/trackers/cmu_12_01_walk_trackers.csv``: tracker points recorded from a
real capture, for ``manikin studio --drive``.

    PYTHONPATH=src python scripts/make_tracker_csv.py

CMU subject 12 trial 1 (a steady walk, 120 fps; ``tests/data/bvh/cmu_12_01_walk.bvh``, see its
README) is fitted onto the studio's adult (the LOA2 humanoid of 1.75 m) by
``manikin.batch.fit_motion``; every 2nd frame (60 Hz) after the first (frame 0 of the
cgspeed conversion is a T-pose for calibration, not part of the walk) gives the world position
and orientation of the six tracked joints (``manikin.studio.live.TRACKERS``: head = skull
base, hands = wrists, pelvis = root, feet = ankles). The walk's forward travel is taken out
(the straight line fitted to the pelvis' x and z over time is subtracted from every point's x
and z: walking on the spot, as on a treadmill), so the avatar walks where it stands; heights
and orientations are the capture's. Deterministic for a given version of manikin.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import manikin
from manikin.batch.fit import fit_motion
from manikin.kinematics import forward_kinematics
from manikin.studio.live import TRACKERS, TrackerRecording, save_tracker_csv

ROOT = Path(__file__).resolve().parents[1]
SOURCE = "tests/data/bvh/cmu_12_01_walk.bvh"
OUT = ROOT / "tests/data/trackers/cmu_12_01_walk_trackers.csv"
STEP = 2  # 120 fps -> 60 Hz
STATURE = 1.75  # the studio's adult (studio.app.default_family)


def recording() -> TrackerRecording:
    motion = manikin.load_bvh(ROOT / SOURCE)
    fit = fit_motion(motion, stature=STATURE)
    m = fit.motion
    sk = m.skeleton
    R, P = m.rotations[1::STEP], m.root_positions[1::STEP]  # frame 0: a T-pose
    WQ, WP = forward_kinematics(sk, R, P)
    times = np.arange(len(R)) * motion.frame_time * STEP
    root = WP[:, sk.index(TRACKERS["pelvis"])]
    travel = np.zeros((len(R), 3))
    for axis in (0, 2):  # the straight line through the pelvis' x(t) and z(t)
        slope, intercept = np.polyfit(times, root[:, axis], 1)
        travel[:, axis] = slope * times + intercept
    positions, orientations = {}, {}
    for tracker, joint in TRACKERS.items():
        j = sk.index(joint)
        positions[tracker] = WP[:, j] - travel
        q = WQ[:, j] * np.where(WQ[:, j, :1] < 0, -1.0, 1.0)  # w >= 0: one sign per row
        orientations[tracker] = q
    return TrackerRecording(times, positions, orientations, SOURCE)


def main() -> None:
    rec = recording()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    save_tracker_csv(OUT, rec, comments=(
        "tracker points of CMU 12_01 (steady walk) fitted onto the LOA2 adult of 1.75 m",
        f"by manikin.batch.fit_motion; {SOURCE} every {STEP}nd frame from frame 1 (60 Hz);",
        "forward travel removed (walking on the spot); metres, +Y up, wxyz; made by "
        "scripts/make_tracker_csv.py",
        "CMU acknowledgment: data from mocap.cs.cmu.edu, created with funding from NSF "
        "EIA-0196217",
    ))
    print(f"wrote {OUT.relative_to(ROOT)}: {len(rec)} rows, {rec.period:.2f} s")


if __name__ == "__main__":
    main()
