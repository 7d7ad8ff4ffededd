"""How faithful a retargeted clip is: the numbers of ``benchmarks/retarget.py`` and the tests.

- segment-direction error (degrees): the angle between the same anatomical segment on the
  capture and on the target, per frame: upper arm (shoulder → elbow), forearm (elbow → wrist),
  thigh (hip → knee), shank (knee → ankle), foot (ankle → toe), trunk (pelvis → neck base),
  neck (neck base → head), both sides;
- foot sliding (cm per contact frame): how far the target's planted foot point moves
  horizontally in a contact frame, beyond what the capture's own foot moves (scaled by the
  leg-length ratio), averaged over the contact frames;
- foot height error (cm): in contact frames, the target point's height against the capture's
  height above its floor (scaled) plus the target's own standing height of that point;
- joint position error (m): distance of each mapped point from ``RetargetResult.reference``
  (meaningful with ``proportions="capture"``, where the bodies are the same).
"""

from __future__ import annotations

import numpy as np

#: (label, proximal role, distal role); sided ones get both sides
SEGMENTS = (("upper arm", "shoulder", "elbow"), ("forearm", "elbow", "wrist"),
            ("thigh", "hip", "knee"), ("shank", "knee", "ankle"), ("foot", "ankle", "toe"),
            ("trunk", "pelvis", "neck_base"), ("neck", "neck_base", "head"))


def segment_errors(result) -> dict:
    """``{label: (T, k) degrees}`` per measured segment (k = 2 sides or 1)."""
    roles = [p[0] for p in result.pairs]
    pos = result.positions
    cap = result.capture
    smap = result.source_map.roles
    out = {}
    for label, a, b in SEGMENTS:
        cols = []
        for pre in (("l_", "r_") if a not in ("pelvis", "neck_base") else ("",)):
            ra, rb = pre + a, pre + b
            if ra not in roles or rb not in roles or smap.get(ra) == smap.get(rb):
                continue
            dt = pos[:, roles.index(rb)] - pos[:, roles.index(ra)]
            ds = cap[:, smap[rb]] - cap[:, smap[ra]]
            c = np.sum(dt * ds, -1) / np.maximum(np.linalg.norm(dt, axis=-1)
                                                 * np.linalg.norm(ds, axis=-1), 1e-300)
            cols.append(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))
        if cols:
            out[label] = np.stack(cols, axis=1)
    return out


def foot_contact_quality(result) -> dict:
    """``{"sliding_cm", "height_cm", "contact_frames"}`` over both feet's contact frames."""
    up = result.up_axis
    roles = [p[0] for p in result.pairs]
    smap = result.source_map.roles
    slide, height, n = [], [], 0
    for side in "lr":
        which = result.planted[side]
        pts = [r for r in (f"{side}_ankle", f"{side}_toe") if r in roles and r in smap]
        for q, role in enumerate(pts):
            mask = which == q
            both = mask[1:] & mask[:-1]
            if not both.any():
                continue
            X = result.positions[:, roles.index(role)]
            S = result.capture[:, smap[role]]
            Xh = X - (X @ up)[:, None] * up
            Sh = S - (S @ up)[:, None] * up
            dX = np.linalg.norm(np.diff(Xh, axis=0), axis=-1)[both]
            dS = np.linalg.norm(np.diff(Sh, axis=0), axis=-1)[both] * result.ratio
            slide.append(np.maximum(dX - dS, 0.0))
            n += int(mask.sum())
            height.append(np.abs(X[mask] @ up - _expected_height(result, role, up)[mask]))
    if not slide:
        return {"sliding_cm": float("nan"), "height_cm": float("nan"), "contact_frames": 0}
    return {"sliding_cm": 100 * float(np.concatenate(slide).mean()),
            "height_cm": 100 * float(np.concatenate(height).mean()), "contact_frames": n}


def _expected_height(result, role, up):
    info = result.heights[role]
    S = result.capture[:, result.source_map.roles[role]] @ up
    return info["target"] + result.ratio * np.maximum(S - result.floor - info["capture"], 0.0)


def summary(result) -> dict:
    """Every number of the module docstring for one retargeted clip."""
    seg = segment_errors(result)
    allv = np.concatenate([v.ravel() for v in seg.values()]) if seg else np.zeros(1)
    feet = foot_contact_quality(result)
    err = np.linalg.norm(result.positions - result.reference, axis=-1)
    return {"direction_mean_deg": float(allv.mean()),
            "direction_p95_deg": float(np.percentile(allv, 95)),
            "per_segment_mean_deg": {k: float(v.mean()) for k, v in seg.items()},
            "per_segment_p95_deg": {k: float(np.percentile(v, 95)) for k, v in seg.items()},
            "joint_error_mean_m": float(err.mean()), **feet}
