"""Make the pictures of docs/ik.md's natural-solve section (matplotlib, PNG in docs/img/).

    PYTHONPATH=src python scripts/ik_pictures.py

- ``ik_natural_raise.png``: the LOA2 adult's right hand raised 45 cm and pulled 20 cm forward
  from the rest pose, ``method="dls"`` (before) and the default natural method (after), front
  and side views;
- ``ik_natural_sparse.png``: a real captured pose (CMU 12_01, fitted by ``fit_motion``) and its
  reconstruction from 3 points (head and wrists) by dls and by the natural method;
- ``ik_natural_balance.png``: a far forward reach with the pelvis free, without and with
  ``balance=True`` (side view, the centre of mass and the feet's support on the ground).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import manikin  # noqa: E402
from manikin import Target, forward_kinematics  # noqa: E402
from manikin.models import humanoid  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "img"


def draw(ax, sk, pose, view: str, color: str, marks=()):
    _, P = forward_kinematics(sk, np.asarray(pose.rotations), np.asarray(pose.root_position))
    h, v = (0, 1) if view == "front" else (2, 1)
    for j, p in enumerate(sk.parents):
        if p >= 0:
            ax.plot([P[p, h], P[j, h]], [P[p, v], P[j, v]], color=color, lw=2)
    for m in marks:
        ax.plot(m[h], m[v], "o", color="crimson", ms=7)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def raise_hand():
    sk = humanoid()
    rest = sk.rest_pose()
    _, P = forward_kinematics(sk, rest.rotations, rest.root_position)
    goal = P[sk.index("r_radiocarpal")] + [0.0, 0.45, 0.2]
    t = {"r_radiocarpal": Target(position=goal)}
    poses = {"dls (before)": manikin.solve_ik(sk, rest, t, method="dls").pose,
             "natural (after, the default)": manikin.solve_ik(sk, rest, t).pose}
    fig, axes = plt.subplots(1, 4, figsize=(12, 5))
    for k, (label, pose) in enumerate(poses.items()):
        for i, view in enumerate(("front", "side")):
            ax = axes[2 * k + i]
            draw(ax, sk, rest, view, "0.85")
            draw(ax, sk, pose, view, "tab:blue" if k else "tab:orange", [goal])
            ax.set_title(f"{label}\n{view}", fontsize=10)
    fig.suptitle("Right hand raised 45 cm and forward 20 cm (grey: the start pose)")
    fig.tight_layout()
    fig.savefig(OUT / "ik_natural_raise.png", dpi=80)


def sparse():
    from manikin.batch.fit import fit_motion
    from manikin.ik.sparse import PROTOCOLS, frame_targets
    from manikin.motion import Motion

    m = manikin.load_bvh(ROOT / "tests/data/bvh/cmu_12_01_walk.bvh")
    sub = Motion(m.skeleton, m.rotations[0:400:10], m.root_positions[0:400:10], None,
                 m.frame_time * 10, m.name)
    fit = fit_motion(sub)
    sk = fit.motion.skeleton
    f = 30
    truth = manikin.Pose(fit.motion.rotations[f], fit.motion.root_positions[f])
    WQ, WP = forward_kinematics(sk, fit.motion.rotations[f], fit.motion.root_positions[f])
    names = PROTOCOLS["3 points"]
    t = frame_targets(names, WQ, WP, sk)
    rest = sk.rest_pose()
    marks = [WP[sk.index(n)] for n in names]
    fig, axes = plt.subplots(1, 3, figsize=(10, 5))
    for ax, (label, method, kw) in zip(axes, (("dls", "dls", {}),
                                              ("natural (posture='prior')", "natural",
                                               {"posture": "prior", "pin_feet": False}),
                                              ("natural, start pose", "natural",
                                               {"pin_feet": False})), strict=True):
        r = manikin.solve_ik(sk, rest, t, method=method, move_root=True, **kw)
        draw(ax, sk, truth, "side", "0.7")
        draw(ax, sk, r.pose, "side", "tab:blue", marks)
        ax.set_title(label, fontsize=10)
    fig.suptitle("3 points (head, wrists) of a captured walk, cold start; grey: the capture")
    fig.tight_layout()
    fig.savefig(OUT / "ik_natural_sparse.png", dpi=80)


def balance():
    from manikin.ik.balance import centre_of_mass, support_polygon

    sk = humanoid()
    rest = sk.rest_pose()
    _, P = forward_kinematics(sk, rest.rotations, rest.root_position)
    goal = P[sk.index("r_radiocarpal")] + [0.0, 0.5, 0.9]
    t = {"r_radiocarpal": Target(position=goal)}
    poly = support_polygon(sk, rest)
    fig, axes = plt.subplots(1, 2, figsize=(8, 5))
    for ax, bal in zip(axes, (False, True), strict=True):
        r = manikin.solve_ik(sk, rest, t, move_root=True, balance=bal)
        draw(ax, sk, rest, "side", "0.85")
        draw(ax, sk, r.pose, "side", "tab:blue" if bal else "tab:orange", [goal])
        com = centre_of_mass(sk, r.pose)
        ax.plot([poly[:, 1].min(), poly[:, 1].max()], [0.0, 0.0], color="black", lw=5,
                solid_capstyle="butt", label="support (feet)")
        ax.plot([com[2], com[2]], [0.0, com[1]], ":", color="crimson")
        ax.plot(com[2], com[1], "s", color="crimson", ms=7, label="centre of mass")
        ax.set_title("balance=True (after)" if bal else "without balance (before)", fontsize=10)
        ax.legend(loc="lower right", fontsize=8)
    fig.suptitle("Reaching 90 cm forward, pelvis free (side view; grey: the start pose)")
    fig.tight_layout()
    fig.savefig(OUT / "ik_natural_balance.png", dpi=80)


if __name__ == "__main__":
    raise_hand()
    sparse()
    balance()
    print("wrote docs/img/ik_natural_raise.png, ik_natural_sparse.png, ik_natural_balance.png")
