"""Compile every numba kernel once, so that first calls later load from numba's on-disk cache.

``python -m manikin._warmup`` (run by ``make`` after installing): a few small calls through the
public API that reach each compiled kernel with the argument types real use passes. Compiling
from an empty cache takes a few minutes on a small machine (most of it the IK kernels); loading
from the cache afterwards takes well under a second.
"""

from __future__ import annotations

import sys
import time


def compile_kernels(verbose: bool = False) -> float:
    """Run one small call of each compiled code path; returns the seconds it took."""
    import numpy as np

    import manikin
    from manikin import EndSite, Joint, Skeleton, animation, rotations

    t0 = time.perf_counter()

    def step(what: str) -> None:
        if verbose:
            print(f"  {time.perf_counter() - t0:6.1f} s  {what}", flush=True)

    sk = Skeleton(
        [Joint("root", None, (0, 1, 0), "free"),
         Joint("hip", "root", (0.1, 0, 0), "ball", axes="XZY",
               lower=(-2, -1, -1), upper=(1, 1, 1)),
         Joint("knee", "hip", (0, -0.4, 0), "hinge", axes="X", lower=(0,), upper=(2.2,)),
         Joint("ankle", "knee", (0, -0.4, 0), "universal", axes="XZ"),
         Joint("spine", "root", (0, 0.3, 0), "ball", swing=1.0, twist=(-0.5, 0.5)),
         Joint("hand", "spine", (0.3, 0.2, 0), "ball")],
        [EndSite("toe", "ankle", (0, 0, 0.1))],
    )
    for dtype in (np.float64, np.float32):
        q = np.tile(np.array([1.0, 0, 0, 0], dtype), (3, len(sk.names), 1))
        wr, wp = manikin.forward_kinematics(sk, q, np.zeros(3, dtype))
        manikin.end_site_positions(sk, wr, wp)
        manikin.forward_kinematics(sk, q[0], np.zeros(3, dtype))
        big = np.tile(q[:1], (1100, 1, 1))  # past two chunks: the threaded loops
        for threads in (None, 2):
            manikin.forward_kinematics(sk, big, np.zeros(3, dtype), threads=threads)
            manikin.forward_positions(sk, big, np.zeros(3, dtype), threads=threads)
        rng = np.random.default_rng(0)
        qs = rotations.quat_normalize(rng.normal(size=(4, 4)).astype(dtype))
        rotations.matrix_from_quat(qs)
        rotations.quat_from_matrix(rotations.matrix_from_quat(qs))
        rotations.euler_from_quat(qs, "ZXY")
        rotations.quat_from_euler(np.zeros((4, 3), dtype), "ZXY")
        rotations.rotvec_from_quat(qs)
        rotations.quat_from_rotvec(np.zeros((4, 3), dtype))
        rotations.quat_multiply(qs, qs)
        rotations.quat_apply(qs, np.ones((4, 3), dtype))
    manikin.FKModel(sk)
    step("forward kinematics and rotations")
    pose = sk.rest_pose()
    target = {"toe": manikin.Target(position=(0.15, 0.3, 0.15)),
              "hand": manikin.Target(position=(0.3, 1.4, 0.1), orientation=(1, 0, 0, 0))}
    for method in manikin.ik.METHODS:
        manikin.solve_ik(sk, pose, target, method=method, max_iterations=3, restarts=1)
        step(f"inverse kinematics: {method}")
    manikin.constraints.project_rotations(sk, np.tile(pose.rotations, (2, 1, 1)))
    # the joint coordinates the studio's sliders use (the kernels called one joint at a time)
    joints = np.arange(len(sk.names))
    manikin.constraints.nearest_coordinates(sk, joints, pose.rotations)
    manikin.constraints.clamp_coordinates(sk, joints, np.full((len(joints), 3), 7.0))
    times = np.array([0.0, 0.5, 1.0, 1.5])
    keys = rotations.quat_normalize(np.random.default_rng(1).normal(size=(4, 4)))
    for method in animation.ROTATION_METHODS:
        track = animation.RotationTrack("hip", times, keys, method)
        animation.Clip("warmup", [track], skeleton=sk).bake(fps=10)
    for method in animation.TRANSLATION_METHODS:
        animation.TranslationTrack("root", times, np.ones((4, 3)), method)(np.array([0.25]))
    step("animation")
    return time.perf_counter() - t0


def main() -> int:
    print("compiling manikin's kernels into numba's cache (once; minutes from an empty cache)")
    seconds = compile_kernels(verbose="-v" in sys.argv)
    print(f"done in {seconds:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
