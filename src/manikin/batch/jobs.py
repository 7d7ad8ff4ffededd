"""The batch jobs, as plain functions on one clip: read it, compute, write its outputs.

Each ``*_clip`` function takes the clip's path, the output folder and the clip's key (its name
in the outputs: the file stem, or the path below an input folder without the extension), writes
every output atomically (a temporary file in the same folder, then ``os.replace``) and returns
the clip's row of the summary table. ``run_clip`` wraps them for the runner: it never raises for
a bad clip but returns a failure record with the reader's message, writes a completion marker
``<key>.<job>.json`` last, and is idempotent (running it twice writes the same bytes), so a task
that Dask reschedules after a worker died does no harm.

Outputs per clip (``<key>`` below; see ``docs/batch.md``):

- ``positions``: ``<key>.positions.npz`` with ``positions (T, N, 3)`` world positions of the
  joints then the end sites (file units and axes), ``names (N,)``, ``parents (N,)`` (−1 for the
  root; an end site's parent is its joint), ``end_site (N,)`` bool, ``frame_time ()`` seconds.
- ``convert``: ``<key>.<format>``.
- ``fit``: ``<key>.fit.bvh`` (the H-Anim humanoid, metres, +Y up) and ``<key>.fit_errors.csv``
  (one row per frame: ``frame``, ``time``; then per mapped H-Anim joint, named after it, the
  metres from the fitted joint to the capture's joint scaled about its hips by the leg-length
  ratio; then ``dir:<segment>[:l|:r]``, the degrees between the capture's and the humanoid's
  segment; then ``contact:l`` / ``contact:r``, 1 where the capture plants that foot).
- ``stats``: ``<key>.stats.csv`` (one row per joint and axis: range used, limits, frames outside;
  ``method`` ``euler`` for clips on an H-Anim skeleton, ``geometry`` for other captures).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from .._files import atomic_save, atomic_write_bytes, atomic_write_text
from ..errors import ManikinError

JOBS = ("positions", "convert", "fit", "stats")

#: columns of the summary table of each job
SUMMARY_COLUMNS = {
    "positions": ("clip", "joints", "end_sites", "frames", "frame_time", "duration", "height"),
    "convert": ("clip", "output", "joints", "frames", "frame_time", "duration"),
    "fit": ("clip", "output", "frames", "name_map", "targets", "scale", "units", "stature",
            "up", "mean_error", "max_error", "worst_joint", "converged_frames",
            "direction_mean_deg", "direction_p95_deg", "sliding_cm", "contact_frames"),
    "stats": ("clip", "frames", "source", "joints", "axes", "axes_outside", "worst_joint",
              "worst_axis", "worst_fraction", "method"),
}

#: version of the stats screen (in its options digest: a rerun redoes an older screen's clips)
STATS_SCREEN = "geometry-1"

STATS_COLUMNS = ("clip", "joint", "axis", "frames", "min_deg", "max_deg", "range_deg",
                 "lower_deg", "upper_deg", "frames_below", "frames_above", "frames_outside",
                 "fraction_outside", "method", "measure")


# ------------------------------------------------------------------------------ writing
def _fmt(value) -> str:
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return "" if math.isnan(v) else repr(v)
    return str(value)


def csv_text(columns, rows) -> str:
    """CSV text (``\\n`` line ends, floats written exactly) of dict ``rows``."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_fmt(r.get(c, "")) for c in columns])
    return buf.getvalue()


# ------------------------------------------------------------------------------ jobs
def _load(path):
    from ..io.formats import load, to_motion

    return to_motion(load(path))


def _height(motion) -> float:
    return float(motion.skeleton.height())


def positions_clip(path, out_dir, key: str) -> dict:
    """World positions of every frame: ``<key>.positions.npz`` (see the module docstring)."""
    m = _load(path)
    sk = m.skeleton
    pos = m.positions(end_sites=True)
    names = np.array(list(sk.names) + list(sk.end_site_names))
    parents = np.concatenate([sk.parents, sk.end_site_parents]).astype(np.int64)
    end = np.zeros(len(names), bool)
    end[len(sk.names):] = True
    buf = io.BytesIO()
    np.savez(buf, positions=pos, names=names, parents=parents, end_site=end,
             frame_time=np.float64(m.frame_time))
    out = Path(out_dir) / f"{key}.positions.npz"
    atomic_write_bytes(out, buf.getvalue())
    return {"clip": key, "joints": len(sk.names), "end_sites": len(sk.end_site_names),
            "frames": m.n_frames, "frame_time": m.frame_time, "duration": m.duration,
            "height": _height(m), "_outputs": [out.name]}


def convert_clip(path, out_dir, key: str, to: str = "bvh", scale: float | None = None,
                 up: str = "Y") -> dict:
    """``<key>.<to>`` by ``manikin.io.formats.convert`` (axis change, then scale)."""
    from ..io.formats import WRITE_FORMATS, convert

    ext = "." + str(to).lower().lstrip(".")
    if ext not in WRITE_FORMATS:
        raise ManikinError(f"--to {to!r}: cannot write that format; writable: "
                           f"{', '.join(e[1:] for e in WRITE_FORMATS)}")
    out = Path(out_dir) / f"{key}{ext}"
    written = []
    atomic_save(out, lambda tmp: written.append(convert(path, tmp, scale=scale, up=up)))
    m = written[0]
    return {"clip": key, "output": out.name, "joints": len(m.skeleton.names),
            "frames": m.n_frames, "frame_time": m.frame_time, "duration": m.duration,
            "_outputs": [out.name]}


def fit_clip(path, out_dir, key: str, map=None, scale: float | None = None,  # noqa: A002
             up: str | None = None, stature: float | None = None, limits: bool = True,
             proportions: str = "target", keep=(), contacts: bool = True) -> dict:
    """Retarget to the H-Anim humanoid: ``<key>.fit.bvh`` and ``<key>.fit_errors.csv``."""
    from ..io.bvh import format_bvh
    from ..retarget.quality import foot_contact_quality
    from .fit import fit_motion

    m = _load(path)
    r = fit_motion(m, map, scale=scale, up=up, stature=stature, limits=limits,
                   proportions=proportions, keep=tuple(keep or ()), contacts=contacts)
    bvh = Path(out_dir) / f"{key}.fit.bvh"
    atomic_write_text(bvh, format_bvh(r.motion))
    dir_cols = []
    for seg, v in r.directions.items():
        sides = ("",) if v.shape[1] == 1 else (":l", ":r")
        dir_cols += [(f"dir:{seg}{s}", v[:, k]) for k, s in enumerate(sides)]
    cols = ("frame", "time") + r.targets + tuple(c for c, _ in dir_cols) + ("contact:l",
                                                                            "contact:r")
    rows = []
    for f in range(r.errors.shape[0]):
        row = {"frame": f, "time": f * m.frame_time}
        row.update(zip(r.targets, r.errors[f].tolist(), strict=True))
        row.update({c: float(v[f]) for c, v in dir_cols})
        row.update({f"contact:{s}": int(r.retarget.contacts[s][f]) for s in "lr"})
        rows.append(row)
    err = Path(out_dir) / f"{key}.fit_errors.csv"
    atomic_write_text(err, csv_text(cols, rows))
    mean = r.errors.mean(axis=0)
    allv = np.concatenate([v.ravel() for v in r.directions.values()])
    feet = foot_contact_quality(r.retarget)
    return {"clip": key, "output": bvh.name, "frames": m.n_frames, "name_map": r.name_map,
            "targets": len(r.targets), "scale": r.scale, "units": r.units,
            "stature": r.stature, "up": r.up, "mean_error": float(r.errors.mean()),
            "max_error": float(r.errors.max()), "worst_joint": r.targets[int(np.argmax(mean))],
            "converged_frames": int(r.converged.sum()),
            "direction_mean_deg": float(allv.mean()),
            "direction_p95_deg": float(np.percentile(allv, 95)),
            "sliding_cm": feet["sliding_cm"], "contact_frames": feet["contact_frames"],
            "_outputs": [bvh.name, err.name]}


def _hanim_rotations(motion):
    """``(model, rotations (T, J_model, 4), joint indices)`` of a clip on an H-Anim skeleton:
    the humanoid of the lowest LOA that has every joint of the clip (joints the clip lacks stay
    at rest); ``None`` if the clip is not H-Anim."""
    from ..models import humanoid

    sk = motion.skeleton
    if np.abs(sk.rest_rotations - np.array([1.0, 0.0, 0.0, 0.0])).max() > 1e-9:
        return None
    for loa in (1, 2, 3):
        model = humanoid(1.75, loa=loa)
        if all(n in model for n in sk.names):
            break
    else:
        return None
    present = list(sk.names)
    rot = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (motion.n_frames, len(model.names), 1))
    idx = model.indices(present)
    rot[:, idx] = motion.rotations[:, sk.indices(present)]
    return model, rot, idx


def joint_angle_stats(model, rotations, joints, key: str) -> list[dict]:
    """Rows of the stats table: per joint in ``joints`` (indices) and rotational axis, the range
    of the angle (about the joint's own axes, relative to rest) and the frames past the limits."""
    from ..constraints import coordinates_from_rotations

    coords = coordinates_from_rotations(model, rotations)  # (T, J, 3)
    T = coords.shape[0]
    # a 3-axis joint's angles have two solutions, (a, b, c) and (a + π, π − b, c + π): use the
    # one nearer the joint's box in each frame, as the limit projection does
    alt = np.stack([coords[..., 0] + np.pi, np.pi - coords[..., 1], coords[..., 2] + np.pi], -1)
    alt = (alt + np.pi) % (2 * np.pi) - np.pi
    lo_all = np.where(np.isfinite(model.lower), model.lower, -np.inf)
    hi_all = np.where(np.isfinite(model.upper), model.upper, np.inf)

    def excess(c):
        return (np.maximum(lo_all - c, 0) + np.maximum(c - hi_all, 0)).sum(axis=-1)

    three = (model.n_axes == 3)[None, :]
    use_alt = three & (excess(alt) < excess(coords) - 1e-12)
    coords = np.where(use_alt[..., None], alt, coords)
    rows = []
    for j in joints:
        j = int(j)
        kind = model.kinds[j]
        if kind in ("fixed", "free", "prismatic"):
            continue
        spec = model.joints[j].axes
        letters = spec if isinstance(spec, str) else "XYZ"
        for k in range(int(model.n_axes[j])):
            lo, hi = float(model.lower[j, k]), float(model.upper[j, k])
            a = coords[:, j, k]
            below = int(np.sum(a < lo - 1e-6)) if math.isfinite(lo) else 0
            above = int(np.sum(a > hi + 1e-6)) if math.isfinite(hi) else 0
            rows.append({
                "clip": key, "joint": model.names[j], "axis": letters[k], "frames": T,
                "min_deg": math.degrees(float(a.min())), "max_deg": math.degrees(float(a.max())),
                "range_deg": math.degrees(float(a.max() - a.min())),
                "lower_deg": math.degrees(lo) if math.isfinite(lo) else float("nan"),
                "upper_deg": math.degrees(hi) if math.isfinite(hi) else float("nan"),
                "frames_below": below, "frames_above": above, "frames_outside": below + above,
                "fraction_outside": (below + above) / T, "method": "euler",
                "measure": f"{model.names[j]} about {letters[k]}",
            })
    return rows


def stats_clip(path, out_dir, key: str, map=None, scale: float | None = None,  # noqa: A002
               up: str | None = None, stature: float | None = None) -> dict:
    """Ergonomics screen: ``<key>.stats.csv``.

    An H-Anim clip (a fitted clip, an X3D file) is measured as it is: each joint's Euler angles
    against its limits (``method`` ``euler``). Any other capture is measured from its joint
    positions (``method`` ``geometry``, ``manikin.batch.geometry``): knee and elbow flexion,
    hip and shoulder flexion and abduction in the pelvis and thorax frames, trunk flexion,
    lateral bend and rotation, neck flexion and bend, against the LOA1 humanoid's limits of the
    corresponding joint and axis. ``map`` finds the capture joints and ``up`` says which way
    is up; ``scale`` and ``stature`` are accepted for the command line's sake (angles need no
    units and no fit) and ignored.
    """
    m = _load(path)
    got = _hanim_rotations(m)
    if got is not None:
        model, rot, idx = got
        source = f"hanim loa{model.metadata.get('loa')}"
        rows = joint_angle_stats(model, rot, idx, key)
        method = "euler"
    else:
        from .geometry import geometry_stats

        rows, info = geometry_stats(m, key, map, up)
        source = f"geometry ({info['name_map']}, up {info['up']})"
        method = "geometry"
    out = Path(out_dir) / f"{key}.stats.csv"
    atomic_write_text(out, csv_text(STATS_COLUMNS, rows))
    worst = max(rows, key=lambda r: r["fraction_outside"], default=None)
    if worst is not None and worst["frames_outside"] == 0:
        worst = None
    return {"clip": key, "frames": m.n_frames, "source": source,
            "joints": len({r["joint"] for r in rows}), "axes": len(rows),
            "axes_outside": sum(1 for r in rows if r["frames_outside"]),
            "worst_joint": worst["joint"] if worst else "",
            "worst_axis": worst["axis"] if worst else "",
            "worst_fraction": worst["fraction_outside"] if worst else 0.0,
            "method": method, "_outputs": [out.name]}


_FUNCTIONS = {"positions": positions_clip, "convert": convert_clip, "fit": fit_clip,
              "stats": stats_clip}


def check_job(job: str) -> None:
    if job not in _FUNCTIONS:
        raise ManikinError(f"unknown batch job {job!r}; jobs: {', '.join(JOBS)}")


def options_token(job: str, options: dict) -> str:
    """A short digest of the job and its options (a rerun with other options redoes clips)."""
    if job == "stats":  # the screen's method: outputs of an older screen are redone
        options = {**options, "_screen": STATS_SCREEN}
    text = json.dumps([job, {k: options[k] for k in sorted(options)}], default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def marker_path(out_dir, key: str, job: str) -> Path:
    return Path(out_dir) / f"{key}.{job}.json"


def completed(out_dir, key: str, job: str, options: dict) -> dict | None:
    """The record of a clip whose outputs are complete for these options, else ``None``."""
    p = marker_path(out_dir, key, job)
    try:
        rec = json.loads(p.read_text("utf-8"))
    except (OSError, ValueError):
        return None
    if rec.get("options_token") != options_token(job, options):
        return None
    folder = p.parent
    if not all((folder / name).is_file() for name in rec.get("outputs", ())):
        return None
    return rec


def run_clip(job: str, path: str, out_dir: str, key: str, options: dict) -> dict:
    """Run ``job`` on one clip; returns a JSON-able record and never raises for a bad clip.

    ``{"ok": True, "clip", "path", "frames", "row", "outputs", "seconds", "worker"}`` or
    ``{"ok": False, "clip", "path", "error", "error_type", ...}``.
    """
    check_job(job)
    t0 = time.perf_counter()
    c0 = time.process_time()
    base = {"clip": key, "path": str(path), "job": job, "worker": os.getpid()}
    try:
        row = _FUNCTIONS[job](path, out_dir, key, **options)
    except (ManikinError, OSError, ValueError, KeyError, IndexError) as exc:
        msg = str(exc) or type(exc).__name__
        return {**base, "ok": False, "error": msg, "error_type": type(exc).__name__,
                "seconds": time.perf_counter() - t0}
    outputs = row.pop("_outputs")
    rec = {**base, "ok": True, "frames": int(row.get("frames", 0)), "row": row,
           "outputs": outputs, "options_token": options_token(job, options)}
    # the marker comes last: its presence means every output above is complete
    atomic_write_text(marker_path(out_dir, key, job),
                      json.dumps({k: v for k, v in rec.items() if k != "worker"},
                                 indent=1, default=float))
    rec["seconds"] = time.perf_counter() - t0
    rec["cpu_seconds"] = time.process_time() - c0
    return rec
