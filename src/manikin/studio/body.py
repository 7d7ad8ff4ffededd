"""Bodies, not sticks: one ellipsoid per segment, drawn as one batched mesh per figure.

Every bone (a joint to its child joint or end site) gets an ellipsoid, fixed in the frame of the
joint that turns it. Its size comes from the segment's own length and the figure's stature ``H``
with the proportions of ``../shared/reference/anthropometry.md`` (Drillis & Contini via Winter:
foot breadth 0.055 H, hip width 0.191 H, shoulder width 0.259 H, head 0.130 H; limb girths as a
fraction of the segment's length). Since limbs are sized by their own length and the trunk by
the figure's own joint spacing, a child (shorter legs, bigger head) keeps its proportions. The
dog has a deep chest, a snout, ears and a tapering tail. Unknown skeletons (BVH, URDF) get the
limb rule from their joint names (``LeftUpLeg``, ``Spine``...) or a plain round segment.

``body_shapes(skeleton)`` is computed once per skeleton at its rest pose; each frame, an
ellipsoid's pose is its joint's world frame times its fixed offset (``scene.FigureView``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..rotations.quaternion import quat_apply, quat_inverse, quat_multiply


@dataclass(frozen=True)
class BodyShapes:
    """``N`` ellipsoids: the joint whose frame each is fixed in ``joint (N,)``, the centre
    ``offset (N, 3)`` and rotation ``rotation (N, 4)`` in that frame, the semi-axes
    ``semi (N, 3)`` (figure units), and for picking the joint a click selects ``pick (N,)``."""

    joint: np.ndarray
    offset: np.ndarray
    rotation: np.ndarray
    semi: np.ndarray
    pick: np.ndarray


# (pattern on the turning joint's name, rule). A rule gives the semi-axes across the segment
# (side to side, front to back) as ("L", f): f x the segment's length, or ("H", f): f x the
# stature; "along" stretches the segment's half length (overlap at the joints).
_HUMAN_RULES = [
    (r"^(humanoid_root|hips?|pelvis|root)$", {"across": (("H", 0.100), ("H", 0.070)),
                                              "along": 1.5, "min_half": ("H", 0.05)}),
    (r"sacroiliac$", {"across": (("H", 0.05), ("H", 0.05)), "along": 1.0}),
    (r"(hip|upleg|upperleg|thigh)$", {"across": (("L", 0.17), ("L", 0.17))}),
    (r"(knee|(?<!up)leg|shin|calf)$", {"across": (("L", 0.115), ("L", 0.115))}),
    (r"(talocrural|ankle|foot|tarsometatarsal)", {"across": (("H", 0.028), ("H", 0.017)),
                                                  "along": 1.2}),
    (r"(metatarsophalangeal|toe|tarsal_)", {"across": (("H", 0.025), ("H", 0.012))}),
    (r"^vl\d|lumbar|^spine$|abdomen", {"across": (("H", 0.078), ("H", 0.060)), "along": 3.0}),
    (r"^vt\d|thorac|spine\d|chest|torso", {"across": (("H", 0.088), ("H", 0.064)),
                                          "along": 2.6}),
    (r"^vc\d|neck|cervic", {"across": (("H", 0.030), ("H", 0.030)), "along": 1.2}),
    (r"(skullbase|head)$", {"head": True}),
    (r"(sternoclavicular|clavicle|collar)", {"across": (("H", 0.024), ("H", 0.024))}),
    (r"(acromioclavicular)", {"across": (("H", 0.030), ("H", 0.028))}),
    (r"(elbow|forearm)", {"across": (("L", 0.125), ("L", 0.115))}),
    (r"(shoulder|upperarm|arm$)", {"across": (("L", 0.15), ("L", 0.15))}),
    (r"(radiocarpal|carpometacarpal_\d+|wrist|hand)$", {"across": (("H", 0.006), ("H", 0.018)),
                                                    "flat_hand": True}),
    (r"(phalang|finger|thumb|index|middle|ring|pinky)", {"across": (("H", 0.0055),
                                                                     ("H", 0.0055))}),
]

_DOG_RULES = [
    (r"^pelvis$", {"across": (("H", 0.11), ("H", 0.12)), "along": 1.4,
                   "min_half": ("H", 0.08)}),
    (r"^lumbosacral$", {"across": (("H", 0.12), ("H", 0.14)), "along": 1.25}),
    (r"^thoracolumbar$", {"across": (("H", 0.135), ("H", 0.18)), "along": 1.25}),
    (r"^(cervicothoracic|midcervical)$", {"across": (("H", 0.065), ("H", 0.075)),
                                          "along": 1.3}),
    (r"^atlanto_occipital$", {"dog_head": True}),
    (r"^temporomandibular$", {"across": (("H", 0.035), ("H", 0.025))}),
    (r"(hip|shoulder)$", {"across": (("L", 0.28), ("L", 0.30))}),
    (r"(stifle|elbow)$", {"across": (("L", 0.15), ("L", 0.15))}),
    (r"(tarsus|carpus|metatarso|paw)", {"across": (("L", 0.18), ("L", 0.20))}),
    (r"scapula", {"across": (("H", 0.06), ("H", 0.09))}),
    (r"(sacrocaudal|caudal)", {"across": (("H", 0.03), ("H", 0.03)), "along": 1.15}),
]


def _is_dog(skeleton) -> bool:
    names = set(skeleton.names)
    return {"pelvis", "thoracolumbar", "atlanto_occipital"} <= names or \
        str(skeleton.name).lower().startswith("dog")


def _size(spec, length: float, stature: float) -> float:
    kind, f = spec
    return f * (length if kind == "L" else stature)


def _frame(direction: np.ndarray) -> np.ndarray:
    """wxyz turning +Z onto ``direction`` with +X as close as possible to the world's +X (the
    figure's side to side), so that "across" axes are side-to-side and front-to-back."""
    from ..rotations.matrix import quat_from_matrix

    z = direction / np.linalg.norm(direction)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 0.3:  # a bone along the side axis (an arm held out, a clavicle)
        x = np.array([0.0, 0.0, 1.0]) - z[2] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.asarray(quat_from_matrix(np.stack([x, y, z], axis=1)), dtype=np.float64)


def body_shapes(skeleton) -> BodyShapes:
    """The ellipsoids of a figure at its rest pose (see the module docstring), made once per
    skeleton (``skeleton.cached``) and shared by the figure's view, its onion skins and the IK
    chain highlight."""
    from ..skeleton import cached

    return cached(skeleton, "studio.body.shapes", lambda: _body_shapes(skeleton))


def _body_shapes(skeleton) -> BodyShapes:
    from ..kinematics import end_site_positions, forward_kinematics

    sk = skeleton
    rest = sk.rest_pose()
    wr, wp = forward_kinematics(sk, rest.rotations, rest.root_position, rest.translations)
    ep = end_site_positions(sk, wr, wp) if len(sk.end_site_names) else np.zeros((0, 3))
    pts = np.concatenate([wp, ep])
    stature = float(max(pts[:, 1].max() - pts[:, 1].min(), 1e-6))
    dog = _is_dog(sk)
    rules = _DOG_RULES if dog else _HUMAN_RULES
    if dog:
        stature = float(max(pts[:, 1].max() - pts[:, 1].min(), 1e-6))
    J = len(sk.names)
    kids = np.flatnonzero(sk.parents >= 0)
    starts = np.concatenate([sk.parents[kids], sk.end_site_parents]).astype(int)
    ends = np.concatenate([kids, J + np.arange(len(sk.end_site_names))]).astype(int)
    end_names = list(sk.names) + list(sk.end_site_names)
    out: list[tuple] = []  # (joint, world centre, world rotation, semi, pick)
    for s, e in zip(starts, ends, strict=True):
        a, b = pts[s], pts[e]
        d = b - a
        length = float(np.linalg.norm(d))
        name = sk.names[s].lower()
        rule = next((r for pat, r in rules if re.search(pat, name)), None)
        if rule is None:
            rule = {"across": (("L", 0.14), ("L", 0.14))}
        if rule.get("head"):
            out += _human_head(s, a, d, length, stature)
            continue
        if rule.get("dog_head"):
            out += _dog_head(s, a, b, end_names[e], stature)
            continue
        if "min_half" in rule:
            half = max(0.5 * length, _size(rule["min_half"], length, stature))
            if length < 1e-9:
                d = np.array([0.0, 1.0, 0.0])
        elif length < 1e-6 * stature:
            continue
        else:
            half = 0.5 * length
        half *= rule.get("along", 1.1)
        sx, sy = (_size(spec, length, stature) for spec in rule["across"])
        if rule.get("flat_hand"):  # a hand hangs with its palm to the thigh: thin side to side
            sx, sy = _size(("H", 0.007), length, stature), _size(("H", 0.016), length, stature)
        lo = 0.006 * stature  # nothing thinner than a finger
        semi = np.array([max(sx, lo), max(sy, lo), max(half, lo)])
        out.append((s, 0.5 * (a + b) if length > 1e-9 else a, _frame(d), semi, s))
    joint = np.array([o[0] for o in out], dtype=np.int64)
    centre = np.array([o[1] for o in out], dtype=np.float64).reshape(-1, 3)
    rot = np.array([o[2] for o in out], dtype=np.float64).reshape(-1, 4)
    inv = quat_inverse(wr[joint])
    return BodyShapes(joint, quat_apply(inv, centre - wp[joint]), quat_multiply(inv, rot),
                      np.array([o[3] for o in out], dtype=np.float64).reshape(-1, 3),
                      np.array([o[4] for o in out], dtype=np.int64))


def _human_head(j, base, d, length, stature):
    """Skull (chin to vertex 0.130 H, breadth ~0.09 H) and a nose, so the face shows."""
    up = d / max(np.linalg.norm(d), 1e-12)
    head = 0.130 * stature
    rot = _frame(up)
    fwd = quat_apply(rot, np.array([0.0, 1.0, 0.0]))
    if fwd[2] < 0:
        fwd = -fwd
    centre = base + up * (0.32 * head) + fwd * (0.06 * head)
    skull = np.array([0.36 * head, 0.44 * head, 0.56 * head])
    nose_c = centre + fwd * (0.42 * head) - up * (0.05 * head)
    nose = np.array([0.07 * head, 0.08 * head, 0.12 * head])
    return [(j, centre, rot, skull, j), (j, nose_c, rot, nose, j)]


def _dog_head(j, base, tip, tip_name, stature):
    """The dog's cranium (to ``skull_tip``), snout (to ``nose_tip``) and two ears."""
    d = tip - base
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return []
    rot = _frame(d)
    mid = 0.5 * (base + tip)
    if "nose" in tip_name:  # the snout
        return [(j, mid, rot, np.array([0.05 * stature, 0.045 * stature, 0.55 * length]), j)]
    if "skull" not in tip_name:
        return [(j, mid, rot, np.array([0.03, 0.03, 0.55]) * [stature, stature, length], j)]
    out = [(j, base + 0.4 * d, _frame(np.array([0.0, 0.0, 1.0])),
            np.array([0.075, 0.075, 0.09]) * stature, j)]
    for side in (1.0, -1.0):  # ears: flat, hanging at the sides of the cranium
        ear_c = base + 0.5 * d + np.array([side * 0.07, -0.01, -0.02]) * stature
        ear_rot = _frame(np.array([side * 0.35, -1.0, -0.1]))
        out.append((j, ear_c, ear_rot, np.array([0.012, 0.045, 0.07]) * stature, j))
    return out
