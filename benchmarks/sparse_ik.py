"""Sparse-point pose reconstruction: whole-body poses from 6 or 3 tracked points, against real
captured poses, natural IK vs today's dls, in one run.

Run: ``make bench`` (``benchmarks/run_all.py``) or ``python benchmarks/sparse_ik.py [--quick]
[--write]``. One core (NUMBA_NUM_THREADS=1 before numba loads).

- Ground truth: the captures ``TEST`` (real CMU captures in tests/data/bvh, left out of the pose
  prior, ``scripts/make_pose_prior.py``), every 10th frame, fitted onto the LOA2 humanoid by
  ``manikin.batch.fit_motion``: a pose of that humanoid, so an exact answer exists.
- Inputs (``manikin.ik.sparse.PROTOCOLS``): "6 points": world position and orientation of the
  pelvis, head, both wrists and both ankles; "3 points": head and both wrists (position and
  orientation, as a VR headset and controllers give), the pelvis free.
- Each frame solved by ``solve_ik(..., move_root=True)`` with ``method="natural"`` (posture
  toward the prior, ``max_iterations`` 6 with 6 points, 15 with 3: ``ITERATIONS``) and with
  ``method="dls"`` (the previous default, same targets, defaults);
  cold: every frame from the rest pose; warm: from the previous frame's answer.
- Measured over the joints ``fit_motion`` maps (the capture's body joints): MPJPE (cm), mean
  joint angle error of their local rotations (degrees), jitter (mean norm of the third
  difference of the joint positions / dt³, m/s³, dt = 10 capture frames) against the ground
  truth's own, and the median / mean CPU time of one ``solve_ik`` call per frame (ms, this
  thread's ``time.thread_time``: what the solve costs on one core, whatever else the machine
  runs).
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import machine_markdown, publish, table  # noqa: E402

import manikin  # noqa: E402
from manikin.batch.fit import fit_motion  # noqa: E402
from manikin.ik.sparse import PROTOCOLS, pose_errors, reconstruct  # noqa: E402
from manikin.motion import Motion  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TEST = ("tests/data/bvh/cmu_12_01_walk.bvh", "tests/data/bvh/cmu_131_02_maxfriendly.bvh")
STEP = 10
# natural's iterations per frame (the default 40 mostly runs out while the posture settles):
# 3 points 15 (as accurate as 40, ~2.5x less CPU); 6 points 6: with the pelvis placed on its
# target and the legs solved in closed form, only the trunk and arms iterate (docs/ik.md,
# "Time": 0.95 / 0.79 cm cold / warm with 15, 1.22 / 0.81 with 6, 1.40 / 0.84 with 5)
METHODS = {"natural": {"method": "natural", "posture": "prior"}, "dls": {"method": "dls"}}
ITERATIONS = {"6 points": 6, "3 points": 15}


def options(label: str, protocol: str) -> dict:
    """``solve_ik`` options of a method on a protocol."""
    opts = dict(METHODS[label])
    if label == "natural":
        opts["max_iterations"] = ITERATIONS[protocol]
    return opts
TARGETS = {"6 points": (0.02, 1e-3), "3 points": (0.07, 2e-3)}  # MPJPE m, s per frame


def ground_truth(path, step: int = STEP, frames: int | None = None):
    """``(skeleton, rotations, roots, dt, joints)``: the capture fitted onto LOA2 every
    ``step``-th frame (the first ``frames`` of those)."""
    m = manikin.load_bvh(path)
    sl = slice(0, None if frames is None else frames * step, step)
    sub = Motion(m.skeleton, m.rotations[sl], m.root_positions[sl],
                 None if m.translations is None else m.translations[sl], m.frame_time * step,
                 m.name)
    fit = fit_motion(sub)
    sk = fit.motion.skeleton
    joints = [n for n in fit.targets if n in sk.names]
    return sk, fit.motion.rotations, fit.motion.root_positions, sub.frame_time, joints


def evaluate(truths, protocol: str, label: str, warm: bool) -> dict:
    """Errors and times of one method on one protocol over all ``truths``."""
    opts = options(label, protocol)
    rows = {"mpjpe": [], "angle": [], "jitter": [], "jitter_truth": [], "seconds": [],
            "converged": []}
    for sk, R, P, dt, joints in truths:
        r, p, sec, conv = reconstruct(sk, R, P, protocol, warm=warm, **opts)
        e = pose_errors(sk, joints, R, P, r, p, dt)
        n = len(R)
        for k in ("mpjpe", "angle", "jitter", "jitter_truth"):
            rows[k].append((e[k], n))
        rows["seconds"].extend(sec[1:] if len(sec) > 1 else sec)  # frame 0 compiles/caches
        rows["converged"].extend(conv)

    def avg(k):
        v = np.array(rows[k])
        return float(np.sum(v[:, 0] * v[:, 1]) / np.sum(v[:, 1]))

    sec = np.array(rows["seconds"])
    return {"mpjpe": avg("mpjpe"), "angle": avg("angle"), "jitter": avg("jitter"),
            "jitter_truth": avg("jitter_truth"), "median": float(np.median(sec)),
            "mean": float(sec.mean()), "converged": float(np.mean(rows["converged"]))}


def main(write: bool = False, quick: bool = False) -> str:
    frames = 12 if quick else None
    tests = TEST[:1] if quick else TEST
    truths = [ground_truth(ROOT / t, frames=frames) for t in tests]
    n = sum(len(t[1]) for t in truths)
    # compile / warm the caches once (not timed)
    sk, R, P, _, _ = truths[0]
    for label in METHODS:
        for prot in PROTOCOLS:
            reconstruct(sk, R[:2], P[:2], prot, **options(label, prot))
    rows = []
    results = {}
    for prot in PROTOCOLS:
        for label in METHODS:
            for warm in (False, True):
                r = evaluate(truths, prot, label, warm)
                results[(prot, label, warm)] = r
                goal_m, goal_s = TARGETS[prot]
                ok = ("✔" if r["mpjpe"] <= goal_m and r["mean"] <= goal_s
                      and r["jitter"] <= 1.5 * r["jitter_truth"] else "✘")
                rows.append([prot, label, "warm" if warm else "cold",
                             f"{r['mpjpe'] * 100:.2f}", f"{np.degrees(r['angle']):.1f}",
                             f"{r['jitter']:.1f} ({r['jitter'] / r['jitter_truth']:.2f}×)",
                             f"{r['median'] * 1e3:.2f} / {r['mean'] * 1e3:.2f}",
                             f"{r['converged'] * 100:.0f} %", ok if label == "natural" else ""])
                print(rows[-1], flush=True)
    jt = results[("6 points", "natural", True)]["jitter_truth"]
    md = "\n".join([
        "## Sparse-point pose reconstruction",
        "",
        "`python benchmarks/sparse_ik.py` — whole-body poses of the LOA2 humanoid from 6 points",
        "(pelvis, head, wrists, ankles: positions and orientations) or 3 points (head and wrists,",
        "positions and orientations, the pelvis free), against real captures fitted onto the",
        f"humanoid by `fit_motion` every {STEP}th frame ({', '.join(Path(t).name for t in tests)}:",
        f"{n} poses; both left out of the pose prior). MPJPE and joint angle error over the",
        "capture's mapped body joints; jitter = mean |Δ³p| / dt³ of those joints (ground truth:",
        f"{jt:.1f} m/s³; ratio to it in brackets); time = CPU time of one `solve_ik` call per",
        "frame (the Python call included; `time.thread_time`), median / mean; converged =",
        "every point within 1e-4 m / 1e-4 rad. Targets (issue 9): 6",
        "points ≤ 2 cm and ≤ 1 ms, 3 points ≤ 7 cm and ≤ 2 ms, jitter ≤ 1.5× the truth's",
        "(✔/✘ for natural). natural: `posture=\"prior\"`, `max_iterations` "
        f"{ITERATIONS['6 points']} (6 points) / {ITERATIONS['3 points']} (3 points); "
        "dls: defaults.",
        "",
        table(["protocol", "method", "start", "MPJPE (cm)", "angle error (°)", "jitter (m/s³)",
               "CPU time (ms)", "converged", "target"], rows),
        "",
        machine_markdown(),
        "",
    ])
    return publish("Sparse-point pose reconstruction", md, write)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    main(write=a.write, quick=a.quick)
