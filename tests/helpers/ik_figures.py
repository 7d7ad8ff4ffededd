"""Test figures for the IK tests: small arms built with ``Joint`` and the built-in humanoid."""

from __future__ import annotations

import math

import numpy as np

from manikin.kinematics import end_site_positions, forward_kinematics
from manikin.skeleton import EndSite, Joint, Skeleton


def hand_position(sk, pose) -> np.ndarray:
    """World position ``(3,)`` of the end site ``hand`` (``arm7``) at ``pose``."""
    wr, wp = forward_kinematics(sk, pose.rotations, pose.root_position)
    return end_site_positions(sk, wr, wp)[sk.end_site_names.index("hand")]


def arm7() -> Skeleton:
    """A 7-DOF human arm (shoulder 3, elbow 1, forearm twist 1, wrist 2) with rough anatomical
    limits; the elbow range is negative (flexion is a negative angle about X)."""
    return Skeleton(
        [
            Joint("base", None, kind="fixed"),
            Joint("shoulder", "base", (0.0, 0.0, 0.0), kind="ball", axes="XZY",
                  lower=(-2.0, -0.5, -1.2), upper=(1.0, 2.0, 1.5)),
            Joint("elbow", "shoulder", (0.0, -0.30, 0.0), kind="hinge", axes="X",
                  lower=[-2.6], upper=[0.0]),
            Joint("forearm", "elbow", (0.0, -0.12, 0.0), kind="hinge", axes="Y",
                  lower=[-1.5], upper=[1.5]),
            Joint("wrist", "forearm", (0.0, -0.13, 0.0), kind="universal", axes="XZ",
                  lower=(-1.2, -0.4), upper=(1.2, 0.6)),
        ],
        [EndSite("hand", "wrist", (0.0, -0.08, 0.0))],
        name="arm7",
    )


def hard_arm() -> Skeleton:
    """Limits that break naive implementations: a swing cone + twist shoulder, an elbow whose
    rest rotation is near π, a hinge range across ±180° and one at exactly ±180°."""
    rest = (math.cos(0.5 * 3.1), 0.0, math.sin(0.5 * 3.1), 0.0)  # 177.6° about Y
    return Skeleton(
        [
            Joint("base", None, kind="fixed"),
            Joint("shoulder", "base", (0.0, 0.0, 0.0), kind="ball", swing=1.2,
                  twist=(-0.8, 0.6), twist_axis=(0.0, -1.0, 0.0)),
            Joint("elbow", "shoulder", (0.0, -0.3, 0.0), kind="hinge", axes="X",
                  lower=[-2.5], upper=[-0.1], rest=rest),
            Joint("forearm", "elbow", (0.0, -0.25, 0.0), kind="hinge", axes="Y",
                  lower=[2.6], upper=[3.6]),
            Joint("wrist", "forearm", (0.0, -0.05, 0.0), kind="hinge", axes="Z",
                  lower=[-math.pi], upper=[math.pi]),
        ],
        [EndSite("tip", "wrist", (0.0, -0.1, 0.0))],
        name="hard_arm",
    )


def free_chain() -> Skeleton:
    """Unlimited ball joints under a free root (BVH-like)."""
    return Skeleton(
        [
            Joint("hips", None, (0.0, 1.0, 0.0), kind="free"),
            Joint("a", "hips", (0.0, 0.2, 0.0), kind="ball"),
            Joint("b", "a", (0.1, 0.3, 0.0), kind="ball"),
            Joint("c", "b", (0.0, 0.25, 0.05), kind="hinge", axes=(1.0, 0.0, 1.0),
                  lower=[-1.0], upper=[2.0]),
            Joint("d", "hips", (0.2, 0.0, 0.0), kind="universal", axes="ZY"),
            Joint("e", "d", (0.0, -0.4, 0.0), kind="ball"),
        ],
        [EndSite("c_end", "c", (0.0, 0.1, 0.0))],
        name="free_chain",
    )


def humanoid():
    from manikin import models

    return models.humanoid()


BODY_EFFECTORS = ("l_radiocarpal", "r_radiocarpal", "l_talocrural", "r_talocrural", "skullbase")


def reachable(skeleton, n, seed, moved=None, keep_root=True):
    """``n`` random in-limit poses (FK targets come from them), root rotation kept at rest."""
    from manikin.constraints import random_rotations

    rng = np.random.default_rng(seed)
    rot = random_rotations(skeleton, n, seed=rng)
    rest = skeleton.rest_pose()
    if keep_root:
        rot[:, 0] = rest.rotations[0]
    return rot
