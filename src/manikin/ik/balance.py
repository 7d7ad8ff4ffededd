"""Balance for the natural solve (``solve_ik(..., method="natural", balance=True)``): the
centre of mass kept over the support polygon of the feet.

- Centre of mass: Dempster's segment mass fractions as adapted by Winter
  (``../shared/reference/anthropometry.md`` §2a; the same table as ``io.mjcf``), each segment
  a point between two H-Anim joints at the tabulated distance from the proximal end: upper arm,
  forearm, hand, thigh, shank, foot, head and neck, and the trunk (hips centre to shoulders
  centre, 0.497 at its middle).
- Support polygon: the convex hull, on the ground plane (x, z), of each foot's ankle, ball
  (metatarsophalangeal joint) and toe tip.
- The solve: after a natural solve with the root free (``move_root=True``, feet pinned), when
  the centre of mass lies outside the polygon, the pelvis gets a soft position target moved by
  the horizontal gap (to a point ``MARGIN`` inside the polygon) and the solve runs again from
  its pose, up to ``ROUNDS`` times. The user's targets keep their weights; the pelvis target
  has weight ``WEIGHT``, so a far reach is met by leaning back while the hips move over the
  feet.
"""

from __future__ import annotations

import numpy as np

#: (proximal joint, distal joint or end site, mass fraction, CM share from the proximal end)
SEGMENTS = tuple(
    [(f"{s}_shoulder", f"{s}_elbow", 0.028, 0.436) for s in "lr"]
    + [(f"{s}_elbow", f"{s}_radiocarpal", 0.016, 0.430) for s in "lr"]
    + [(f"{s}_radiocarpal", f"{s}_metacarpophalangeal_3", 0.006, 0.506) for s in "lr"]
    + [(f"{s}_hip", f"{s}_knee", 0.100, 0.433) for s in "lr"]
    + [(f"{s}_knee", f"{s}_talocrural", 0.0465, 0.433) for s in "lr"]
    + [(f"{s}_talocrural", f"{s}_metatarsophalangeal_2", 0.0145, 0.5) for s in "lr"]
    + [("skullbase", "skull_tip", 0.081, 0.0)])
TRUNK = 0.497  # at the middle of the hips centre - shoulders centre line
FOOT_POINTS = tuple(f"{s}_{p}" for s in "lr" for p in ("talocrural", "metatarsophalangeal_2",
                                                       "forefoot_tip"))
MARGIN = 0.02  # metres inside the polygon
ROUNDS = 4
WEIGHT = 0.3


def _points(skeleton, pose, names):
    from .posture import point_positions

    return point_positions(skeleton, np.asarray(pose.rotations), np.asarray(pose.root_position),
                           pose.translations, list(names))


def centre_of_mass(skeleton, pose) -> np.ndarray:
    """World centre of mass ``(3,)`` of an H-Anim humanoid's pose (Dempster / Winter)."""
    names = sorted({n for s in SEGMENTS for n in s[:2]}
                   | {"l_hip", "r_hip", "l_shoulder", "r_shoulder"})
    P = dict(zip(names, _points(skeleton, pose, names), strict=True))
    com = np.zeros(3)
    for a, b, m, c in SEGMENTS:
        com += m * (P[a] + c * (P[b] - P[a]))
    hips = 0.5 * (P["l_hip"] + P["r_hip"])
    shoulders = 0.5 * (P["l_shoulder"] + P["r_shoulder"])
    com += TRUNK * 0.5 * (hips + shoulders)
    return com / (TRUNK + sum(s[2] for s in SEGMENTS))


def support_polygon(skeleton, pose) -> np.ndarray:
    """``(K, 2)`` convex hull (x, z), counter-clockwise, of the feet's ankle, ball and toe tip."""
    p = _points(skeleton, pose, FOOT_POINTS)[:, [0, 2]]
    pts = sorted(map(tuple, p))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for q in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    for q in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    return np.array(lower[:-1] + upper[:-1])


def outside(polygon, point, margin: float = 0.0) -> np.ndarray:
    """The horizontal ``(2,)`` move that brings ``point`` (x, z) ``margin`` inside the convex,
    counter-clockwise ``polygon`` (zero when it is already there)."""
    depth = np.inf  # distance inside (negative: outside) of the nearest edge
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        e = b - a
        n = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward
        depth = min(depth, -float((point - a) @ n))
    if depth >= margin:
        return np.zeros(2)
    best = None
    for i in range(len(polygon)):
        a, b = polygon[i], polygon[(i + 1) % len(polygon)]
        e = b - a
        q = a + np.clip((point - a) @ e / (e @ e), 0.0, 1.0) * e
        if best is None or np.linalg.norm(q - point) < np.linalg.norm(best - point):
            best = q
    c = polygon.mean(axis=0)
    inward = (c - best) / max(np.linalg.norm(c - best), 1e-12)
    return best + margin * inward - point


def balanced(solve, skeleton, pose, targets: dict, result, tolerance: float,
             orientation_tolerance: float):
    """Re-solve ``result`` (a natural solve with the root free) until the centre of mass is
    over the support polygon of the feet where they stood in ``pose`` (see the module
    docstring). ``solve(pose, targets)`` runs one natural solve. The user's pelvis target, if
    any, wins: nothing is done."""
    from .result import IKResult
    from .targets import Target

    root = skeleton.root
    if root in targets:
        return result
    polygon = support_polygon(skeleton, pose)
    iterations = result.iterations
    for _ in range(ROUNDS):
        move = outside(polygon, centre_of_mass(skeleton, result.pose)[[0, 2]], 0.5 * MARGIN)
        if not move.any():
            break
        goal = np.array(result.pose.root_position, float)
        goal[[0, 2]] += move + 0.5 * MARGIN * move / np.linalg.norm(move)
        r = solve(result.pose, {**targets, root: Target(position=goal, weight=WEIGHT)})
        pe, oe = r.position_errors[:-1], r.orientation_errors[:-1]
        iterations += r.iterations
        result = IKResult(
            pose=r.pose, converged=bool(np.all(~(pe > tolerance))
                                        and np.all(~(oe > orientation_tolerance))),
            iterations=iterations, effectors=result.effectors, positions=r.positions[:-1],
            position_errors=pe, orientation_errors=oe, at_limit=r.at_limit, method="natural")
    return result
