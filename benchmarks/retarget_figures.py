"""Pictures for docs/retargeting.md: a clip on the capture and on the target side by side.

One picture per rig family tested (the relabelled rigs of tests/data/rigs, real CMU and PyMO
captures), onto the H-Anim adult, and the CMU walk onto the Unitree H1 and the CMU-style MuJoCo
humanoid, with the planted-foot frames marked. ``python benchmarks/retarget_figures.py``
writes ``docs/img/retarget-*.png``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
OUT = ROOT / "docs" / "img"

CASES = (
    ("cmu", DATA / "bvh" / "cmu_12_01_walk.bvh", "adult"),
    ("cmu-3dsmax", DATA / "bvh" / "cmu_131_02_maxfriendly.bvh", "adult"),
    ("pymo", DATA / "bvh" / "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", "adult"),
    ("mixamo", DATA / "rigs" / "mixamo_walk.bvh", "adult"),
    ("rigify", DATA / "rigs" / "rigify_walk.bvh", "child"),
    ("unreal", DATA / "rigs" / "unreal_walk.bvh", "adult"),
    ("smpl", DATA / "rigs" / "smpl_walk.bvh", "adult"),
    ("vrm", DATA / "rigs" / "vrm_walk.bvh", "adult"),
    ("lafan1", DATA / "rigs" / "lafan1_walk.bvh", "adult"),
    ("bandai", DATA / "rigs" / "bandai_walk.bvh", "adult"),
    ("h1", DATA / "bvh" / "cmu_12_01_walk.bvh", DATA / "urdf" / "unitree_h1.urdf"),
    ("mujoco-cmu", DATA / "bvh" / "cmu_12_01_walk.bvh",
     DATA / "mjcf" / "cmu_style_humanoid.xml"),
)


def _bones(parents):
    return [(i, int(p)) for i, p in enumerate(parents) if p >= 0]


def _to_view(p, up):
    """(x, y, z) with +Y up → plot axes (x forward-ish, z up)."""
    if up[2] > 0.5:  # Z-up target
        return p[..., 0], p[..., 1], p[..., 2]
    return p[..., 2], p[..., 0], p[..., 1]


def draw(name, clip, target, frames=4):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import manikin
    from manikin.retarget import retarget
    from manikin.retarget.mapping import point_parents

    m = manikin.load_bvh(clip)
    r = retarget(m, str(target) if isinstance(target, Path) else target)
    T = m.n_frames
    picks = np.linspace(0, min(T - 1, 120 if T > 120 else T - 1), frames).astype(int)
    cap = r.capture  # capture points in the target world (metres)
    cap_par = point_parents(m.skeleton)
    sk = r.skeleton
    wr, wp = r.motion.world()
    from manikin.kinematics import end_site_positions

    tgt = np.concatenate([wp, end_site_positions(sk, wr, wp)], axis=1)
    tgt_par = point_parents(sk)
    up = r.up_axis
    fig = plt.figure(figsize=(3.0 * frames, 6.0))
    for row, (pts, par, label) in enumerate(((cap, cap_par, f"capture ({r.source_map.family})"),
                                             (tgt, tgt_par, f"target: {r.target_label}"))):
        for k, f in enumerate(picks):
            ax = fig.add_subplot(2, frames, row * frames + k + 1, projection="3d")
            X, Y, Z = _to_view(pts[f], up)
            for i, p in _bones(par):
                ax.plot([X[i], X[p]], [Y[i], Y[p]], [Z[i], Z[p]], color="C0" if row else "C1",
                        lw=1.5)
            for side, colour in (("l", "red"), ("r", "green")):
                if r.contacts[side][f]:
                    role = f"{side}_ankle"
                    q = (r.positions[f, [p[0] for p in r.pairs].index(role)] if row else
                         cap[f, r.source_map.roles[role]])
                    x, y, z = _to_view(q, up)
                    ax.scatter([x], [y], [z], color=colour, s=25)
            c = np.array([X.mean(), Y.mean(), Z.mean()])
            span = 1.0
            ax.set_xlim(c[0] - span, c[0] + span)
            ax.set_ylim(c[1] - span, c[1] + span)
            ax.set_zlim(0, 2 * span)
            ax.set_box_aspect((1, 1, 1))
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_zticks([])
            ax.view_init(elev=10, azim=-60)
            ax.set_title(f"{label if k == 0 else ''}\nframe {f}", fontsize=8, loc="left")
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"retarget-{name}.png"
    fig.savefig(path, dpi=70)
    plt.close(fig)
    return path


def main():
    for name, clip, target in CASES:
        print(draw(name, clip, target))


if __name__ == "__main__":
    main()
