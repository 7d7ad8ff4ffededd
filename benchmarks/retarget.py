"""Retargeting quality and speed on every humanoid capture of tests/data and ../shared/data.

Per clip, onto the H-Anim adult (as ``manikin retarget``: limits free), onto the same figure
with its joint limits held (as ``manikin batch fit``), and onto the Unitree H1 (limits held):
mean / p95 segment-direction error (upper arm, forearm, thigh, shank, foot, trunk, neck; see
``manikin.retarget.quality``), foot sliding per contact frame beyond the capture's own, foot
height error in contact, and frames per second on one core (the clip retargeted once warm).
``python benchmarks/retarget.py [--no-write]``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from common import machine_markdown, publish, table  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = (ROOT / "tests" / "data" / "bvh", ROOT / "tests" / "data" / "rigs",
           ROOT.parent / "shared" / "data" / "bvh", Path("/work/shared/data/bvh"))
H1 = ROOT / "tests" / "data" / "urdf" / "unitree_h1.urdf"


def clips() -> list[Path]:
    seen, out = set(), []
    for folder in FOLDERS:
        for p in sorted(folder.glob("*.bvh")) if folder.is_dir() else ():
            if p.name not in seen:
                seen.add(p.name)
                out.append(p)
    return out


def measure(motion, target, **kw):
    from manikin.retarget import retarget
    from manikin.retarget.quality import summary

    retarget(motion, target, **kw)  # warm (numba kernels, caches)
    t0 = time.process_time()
    r = retarget(motion, target, **kw)
    cpu = time.process_time() - t0
    s = summary(r)
    s["fps"] = motion.n_frames / max(cpu, 1e-9)
    return r, s


def _fmt(x, nd=2):
    return "–" if x != x else f"{x:.{nd}f}"


def main(write: bool = True) -> str:
    import numpy as np

    import manikin
    from manikin.errors import ManikinError

    h1 = manikin.load_urdf(H1, floating_base=True)
    rows, skipped = [], []
    totals = {"adult": [], "limits": [], "h1": []}
    for path in clips():
        m = manikin.load_bvh(path)
        try:
            _, a = measure(m, "adult")
        except ManikinError as exc:
            skipped.append(f"`{path.name}`: {str(exc).split('.')[0]}")
            continue
        _, b = measure(m, "adult", limits=True)
        _, d = measure(m, "adult", proportions="capture")
        _, e = measure(m, "adult", proportions="capture", contacts=False)
        r, c = measure(m, h1)
        q = r.configuration
        lo = np.array([h1.lower[h1.index(n), 0] for n in _links(h1)])
        hi = np.array([h1.upper[h1.index(n), 0] for n in _links(h1)])
        inside = bool(np.all((q >= lo - 1e-9) & (q <= hi + 1e-9)))
        for key, s in (("adult", a), ("limits", b), ("h1", c)):
            totals[key].append((m.n_frames, s))
        rows.append([f"`{path.name}`", m.n_frames,
                     _fmt(a["direction_mean_deg"]), _fmt(a["direction_p95_deg"]),
                     _fmt(a["sliding_cm"], 3), _fmt(a["height_cm"]), f"{a['fps']:.0f}",
                     _fmt(b["direction_mean_deg"]), _fmt(b["direction_p95_deg"]),
                     _fmt(b["sliding_cm"], 3),
                     _fmt(c["direction_mean_deg"]), _fmt(c["direction_p95_deg"]),
                     _fmt(c["sliding_cm"], 3), "yes" if inside else "NO",
                     f"{1000 * d['joint_error_mean_m']:.1f}",
                     f"{1000 * e['joint_error_mean_m']:.1f}"])
    head = ["clip", "frames", "adult mean°", "p95°", "slide cm", "height cm", "fps",
            "fit (limits) mean°", "p95°", "slide cm", "H1 mean°", "p95°", "slide cm",
            "H1 in limits", "capture-proportions joint mm", "unpinned mm"]
    per_seg = {}
    for _, s in totals["adult"]:
        for k, v in s["per_segment_p95_deg"].items():
            per_seg.setdefault(k, []).append(v)
    seg_line = ", ".join(f"{k} {max(v):.1f}°" for k, v in per_seg.items())
    text = (
        "## Retargeting\n\n"
        "`benchmarks/retarget.py`: every humanoid capture of `tests/data/bvh`, the relabelled "
        "rig files of `tests/data/rigs` and `../shared/data/bvh`, retargeted automatically (no "
        "`--map`) onto the H-Anim adult at the capture's stature with its limits free (the "
        "`manikin retarget` default), with the figure's joint limits held (the `manikin batch "
        "fit` default), and onto the Unitree H1 (limits held). Segment-direction error: "
        "degrees between the same segment on capture and target (upper arm, forearm, thigh, "
        "shank, foot, trunk pelvis→neck base, neck), mean and 95th percentile over frames and "
        "segments; slide: the planted foot's horizontal motion per contact frame beyond the "
        "capture's own (scaled); height: its height error in contact; fps: frames per CPU "
        "second, one thread, warm; capture-proportions joint mm: with `--proportions capture`, "
        "the mean "
        "distance of the mapped joints from the capture's, feet pinned (the default) and "
        "unpinned (`--no-contacts`: the pins remove the capture's own foot drift in contact, "
        "which this measure counts as error). The position fit this "
        "replaces (damped-least-squares IK on joint positions) was measured in issue 10 at "
        "3-5° mean and 13° p95 segment-direction error.\n\n" + machine_markdown() + "\n\n"
        + table(head, rows) + "\n\n"
        f"Worst p95 per segment onto the adult: {seg_line}.\n\n"
        + ("Not retargeted (not humanoid): " + "; ".join(skipped) + ".\n" if skipped else ""))
    return publish("Retargeting", text, write)


def _links(sk):
    from manikin.io.urdf import configuration_names

    urdf = sk.metadata.get("urdf_joints", {})
    back = {v: k for k, v in urdf.items()}
    return [back.get(n, n) for n in configuration_names(sk)]


if __name__ == "__main__":
    main(write="--no-write" not in sys.argv)
