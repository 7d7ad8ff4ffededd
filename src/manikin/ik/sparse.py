"""Whole-body poses from a few tracked points, and how close they come to the real ones.

Two protocols (``PROTOCOLS``), each a set of H-Anim joints whose world position and orientation
are given, the rest of the body left to the solver (``move_root=True``):

- ``"6 points"``: the pelvis (``humanoid_root``), the head (``skullbase``), both wrists and both
  ankles: a full-body tracker suit;
- ``"3 points"``: the head and both wrists, the pelvis free: a VR headset and two controllers
  (both give orientations too).

``reconstruct`` solves every frame of a motion on the LOA2 humanoid from its own points, cold
(each frame from the rest pose) or warm (from the previous frame's answer); ``pose_errors``
compares the result with the motion: MPJPE, mean joint angle error and jitter. The benchmark
``benchmarks/sparse_ik.py`` runs both protocols on real captures fitted with
``batch.fit_motion``.
"""

from __future__ import annotations

import time

import numpy as np

from ..kinematics import forward_kinematics
from ..rotations import quat_angle_between
from ..skeleton import Pose
from .solve import solve_ik
from .targets import Target

PROTOCOLS = {
    "6 points": ("humanoid_root", "skullbase", "l_radiocarpal", "r_radiocarpal",
                 "l_talocrural", "r_talocrural"),
    "3 points": ("skullbase", "l_radiocarpal", "r_radiocarpal"),
}


def frame_targets(names, world_rotations, world_positions, skeleton) -> dict:
    """``{joint: Target(position, orientation)}`` for one frame's world arrays ``(J, 4)``,
    ``(J, 3)``."""
    return {n: Target(position=world_positions[skeleton.index(n)],
                      orientation=world_rotations[skeleton.index(n)]) for n in names}


def reconstruct(skeleton, rotations, root_positions, protocol: str, method: str | None = None,
                warm: bool = True, **options):
    """Solve every frame of ``rotations (T, J, 4)``, ``root_positions (T, 3)`` from the points of
    ``protocol``. Returns ``(rotations (T, J, 4), root_positions (T, 3), seconds (T,),
    converged (T,))`` (``seconds``: the CPU time of each solve, this thread's); ``options``
    go to ``solve_ik`` (``move_root=True`` always)."""
    names = PROTOCOLS[protocol]
    WQ, WP = forward_kinematics(skeleton, rotations, root_positions)
    T = rotations.shape[0]
    out_r = np.empty_like(rotations)
    out_p = np.empty_like(root_positions)
    seconds = np.empty(T)
    conv = np.zeros(T, bool)
    rest = skeleton.rest_pose()
    rest = Pose(np.array(rest.rotations, dtype=np.float64),
                np.array(rest.root_position, dtype=np.float64))
    pose = rest
    if method in (None, "natural") and protocol == "3 points":
        options.setdefault("pin_feet", False)  # no feet tracked: nothing to pin them to
    for f in range(T):
        targets = frame_targets(names, WQ[f], WP[f], skeleton)
        start = pose if (warm and f) else rest
        t0 = time.thread_time()
        res = solve_ik(skeleton, start, targets, method=method, move_root=True, **options)
        seconds[f] = time.thread_time() - t0
        pose = res.pose
        out_r[f] = pose.rotations
        out_p[f] = pose.root_position
        conv[f] = res.converged
    return out_r, out_p, seconds, conv


def jitter(positions: np.ndarray, dt: float) -> float:
    """Mean norm of the third finite difference of ``positions (T, K, 3)`` over ``dt³`` (m/s³):
    how much the joints' acceleration changes from frame to frame."""
    if positions.shape[0] < 4:
        return float("nan")
    d3 = np.diff(positions, n=3, axis=0) / dt ** 3
    return float(np.linalg.norm(d3, axis=-1).mean())


def pose_errors(skeleton, joints, truth_rotations, truth_roots, rotations, roots,
                dt: float) -> dict:
    """MPJPE (m), mean joint angle error (rad) of the local rotations, and jitter (m/s³) of the
    solution and of the truth, over the joints named in ``joints`` (the root's world rotation
    counts as its local one)."""
    idx = [skeleton.index(n) for n in joints]
    _, P_true = forward_kinematics(skeleton, truth_rotations, truth_roots)
    _, P = forward_kinematics(skeleton, rotations, roots)
    mpjpe = float(np.linalg.norm(P[:, idx] - P_true[:, idx], axis=-1).mean())
    ang = quat_angle_between(rotations[:, idx], truth_rotations[:, idx])
    return {"mpjpe": mpjpe, "angle": float(np.mean(ang)),
            "jitter": jitter(P[:, idx], dt), "jitter_truth": jitter(P_true[:, idx], dt)}
