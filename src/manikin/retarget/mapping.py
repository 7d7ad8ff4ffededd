"""Which joint of a skeleton plays which anatomical role: found from names and topology.

A ``RigMap`` gives, for a skeleton's points (joints, then end sites, as
``Skeleton.rest_points``), the index of each role it has:

- centre: ``pelvis`` (the lowest common ancestor of the thighs), ``chest`` (of the upper arms),
  ``neck_base``, ``head``, ``head_top``;
- per side (``l_``/``r_``): ``clavicle``, ``shoulder`` (upper arm), ``elbow``, ``wrist``,
  ``hand_tip``, ``hip`` (thigh), ``knee``, ``ankle``, ``toe`` (ball), ``toe_tip``, ``heel``;
- ``axial``: the points from the pelvis up the spine and neck to the head (and its top).

How (``auto_map``): names are normalised (``vocabulary.normalise``); a limb is found from its
middle joint (a knee or elbow named in any of the rigs' words), the joint above it (skipping
twist and helper bones) is the thigh or upper arm, the chain below it gives the ankle, toe and
tip or the wrist and hand; clavicles, pelvis, chest, neck and head follow from the hierarchy.
Sides come from the names; a limb whose name has no side gets it from its position (left is
``up × forward``, forward from heel to toe). A rig missing a limb fails with a message listing
what is missing and the words looked for.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ManikinError
from .vocabulary import ROLE_WORDS, family_of, normalise

SIDED = ("clavicle", "shoulder", "elbow", "wrist", "hand_tip", "hip", "knee", "ankle", "toe",
         "toe_tip", "heel")
CENTRE = ("pelvis", "chest", "neck_base", "head", "head_top")
#: roles every humanoid must have
REQUIRED = ("pelvis", "l_hip", "l_knee", "l_ankle", "r_hip", "r_knee", "r_ankle", "l_shoulder",
            "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist")

#: H-Anim humanoid (LOA1-3) joint and site names per role
HANIM_ROLES = {
    "pelvis": "humanoid_root", "chest": "vt1", "neck_base": "vt1", "head": "skullbase",
    "head_top": "skull_tip",
    **{f"{s}_{k}": f"{s}_{v}" for s in "lr" for k, v in (
        ("clavicle", "sternoclavicular"), ("shoulder", "shoulder"), ("elbow", "elbow"),
        ("wrist", "radiocarpal"), ("hand_tip", "metacarpophalangeal_3"), ("hip", "hip"),
        ("knee", "knee"), ("ankle", "talocrural"), ("toe", "metatarsophalangeal_2"),
        ("toe_tip", "forefoot_tip"), ("heel", "calcaneous_post"))},
}


@dataclass(frozen=True)
class RigMap:
    """Roles of a skeleton's points (indices into ``names``: joints, then end sites).

    roles: role → point index. axial: point indices from the pelvis to the head (top).
    names: the skeleton's point names. family: the rig family the names look like.
    method: how the map was made (``"auto"``, ``"H-Anim"``, a preset or file name).
    notes: what the mapping decided that a user may want to know.
    """

    roles: dict
    axial: tuple
    names: tuple
    family: str = "unknown"
    method: str = "auto"
    notes: tuple = field(default=())

    def name(self, role: str) -> str:
        return self.names[self.roles[role]]

    def table(self) -> list[tuple[str, str]]:
        """``[(role, point name)]`` in a fixed order (for ``--show-map``)."""
        order = list(CENTRE) + [f"{s}_{r}" for s in "lr" for r in SIDED]
        return [(r, self.names[self.roles[r]]) for r in order if r in self.roles]


def point_parents(skeleton) -> np.ndarray:
    """Parent index of every point (joints then end sites)."""
    return np.concatenate([skeleton.parents, skeleton.end_site_parents]).astype(np.int64)


class _Tree:
    def __init__(self, skeleton):
        self.names = tuple(skeleton.names) + tuple(skeleton.end_site_names)
        self.parents = point_parents(skeleton)
        self.n_joints = len(skeleton.names)
        self.kids = [[] for _ in self.names]
        for i, p in enumerate(self.parents):
            if p >= 0:
                self.kids[p].append(i)
        self.info = [normalise(n) for n in self.names]
        size = np.ones(len(self.names), np.int64)
        for i in range(len(self.names) - 1, -1, -1):  # parents first: sum children upwards
            for k in self.kids[i]:
                size[i] += size[k]
        self.size = size

    def ancestors(self, i: int) -> list[int]:
        out = []
        while i >= 0:
            out.append(i)
            i = int(self.parents[i])
        return out

    def lca(self, a: int, b: int) -> int:
        sa = set(self.ancestors(a))
        for k in self.ancestors(b):
            if k in sa:
                return k
        return -1

    def is_word(self, i: int, role: str) -> bool:
        info = self.info[i]
        return not info.helper and info.base in ROLE_WORDS[role]

    def non_helper_parent(self, i: int) -> int:
        p = int(self.parents[i])
        while p >= 0 and self.info[p].helper:
            p = int(self.parents[p])
        return p

    def main_child(self, i: int, prefer: tuple = (), avoid: tuple = ()) -> int | None:
        """The child that continues the chain: a named one first, else the biggest subtree
        (helpers skipped, joints before end sites)."""
        kids = [k for k in self.kids[i] if not self.info[k].helper]
        if not kids:
            return None
        for role in prefer:
            named = [k for k in kids if self.is_word(k, role)]
            if named:
                return max(named, key=lambda k: (self.size[k], -k))
        kids = [k for k in kids if not any(self.is_word(k, r) for r in avoid)] or kids
        return max(kids, key=lambda k: (k < self.n_joints, self.size[k], -k))


def _side_by_position(tree, rest, chains, notes):
    """Sides of limb chains whose names do not tell: left = up × forward."""
    unknown = [c for c in chains if c["side"] is None]
    if not unknown:
        return
    known = [c for c in chains if c["side"] is not None]
    legs = [c for c in chains if c["kind"] == "leg"]
    if len(legs) < 2:
        raise ManikinError("cannot tell left from right: the limbs' names have no side and "
                           "fewer than two legs were found")
    pelvis = tree.lca(legs[0]["mid"], legs[1]["mid"])
    tops = [c["mid"] for c in chains if c["kind"] == "arm"]
    up = (np.mean(rest[tops], axis=0) if tops else rest[legs[0]["mid"]] * 0) - rest[pelvis]
    fwd = np.zeros(3)
    for c in legs:
        toe, ank = c.get("toe"), c.get("ankle")
        if toe is not None and ank is not None:
            fwd += rest[toe] - rest[ank]
    if np.linalg.norm(up) < 1e-9 or np.linalg.norm(fwd) < 1e-9:
        raise ManikinError("cannot tell left from right: the limbs' names have no side and "
                           "the rest pose shows no forward direction (no toes)")
    left = np.cross(up, fwd)
    for kind in ("leg", "arm"):
        group = [c for c in unknown if c["kind"] == kind]
        for c in group:
            x = float(np.dot(rest[c["mid"]] - rest[pelvis], left))
            c["side"] = "l" if x > 0 else "r"
        sides = [c["side"] for c in chains if c["kind"] == kind]
        if group and sorted(sides) != ["l", "r"]:
            raise ManikinError(f"cannot tell left from right {kind}s: found sides {sides}")
    if unknown:
        notes.append("sides of " + ", ".join(tree.names[c["mid"]] for c in unknown)
                     + " taken from their positions")
    del known


def _limbs(tree) -> list[dict]:
    chains = []
    for kind, role in (("leg", "knee"), ("arm", "elbow")):
        cands = [i for i in range(tree.n_joints) if tree.is_word(i, role)
                 and tree.kids[i] and tree.non_helper_parent(i) >= 0]
        # one per chain: a candidate below another candidate of the same role is not the joint
        tops = [i for i in cands if not any(a in cands for a in tree.ancestors(i)[1:])]
        for mid in tops:
            c = {"kind": kind, "mid": mid, "side": tree.info[mid].side}
            c["top"] = tree.non_helper_parent(mid)
            if kind == "leg":
                ank = tree.main_child(mid, prefer=("ankle",))
                c["ankle"] = ank
                toe = None if ank is None else tree.main_child(ank, prefer=("toe",),
                                                               avoid=("heel",))
                c["toe"] = toe
                c["toe_tip"] = None if toe is None else tree.main_child(toe)
                if ank is not None:
                    heel = [k for k in tree.kids[ank] if tree.is_word(k, "heel")]
                    c["heel"] = heel[0] if heel else None
            else:
                wr = tree.main_child(mid, prefer=("wrist",))
                c["wrist"] = wr
                tip = None
                if wr is not None:
                    kids = [k for k in tree.kids[wr] if not tree.info[k].helper]
                    for word in ("handmiddle", "middle", "middlefinger", "fingermiddle",
                                 "metacarpophalangeal", "carpometacarpal", "handindex", "index",
                                 "fingers", "fingerbase", "hand"):
                        named = [k for k in kids if tree.info[k].base == word]
                        if named:
                            tip = min(named, key=lambda k: (tree.info[k].number or 0, k))
                            break
                    if tip is None and kids:
                        tip = max(kids, key=lambda k: (tree.size[k], -k))
                c["hand_tip"] = tip
            chains.append(c)
    return chains


def auto_map(skeleton, rest=None) -> RigMap:
    """Map ``skeleton``'s points to roles from names and topology (see the module docstring).

    rest: ``(J + E, 3)`` rest points (default ``skeleton.rest_points()``), used for sides that
    the names do not give. Raises ``ManikinError`` listing the missing limbs.
    """
    names = tuple(skeleton.names) + tuple(skeleton.end_site_names)
    if all(v in names for k, v in HANIM_ROLES.items() if k in REQUIRED):
        return hanim_map(skeleton)
    tree = _Tree(skeleton)
    rest = skeleton.rest_points() if rest is None else np.asarray(rest, float)
    notes: list[str] = []
    chains = _limbs(tree)
    _side_by_position(tree, rest, chains, notes)
    roles: dict[str, int] = {}
    missing = []
    for kind in ("leg", "arm"):
        for side in "lr":
            found = [c for c in chains if c["kind"] == kind and c["side"] == side]
            label = f"{'left' if side == 'l' else 'right'} {kind}"
            if not found:
                words = ROLE_WORDS["knee" if kind == "leg" else "elbow"]
                missing.append(f"{label} (no joint named like {', '.join(words[:5])})")
                continue
            c = min(found, key=lambda c: c["mid"])
            if len(found) > 1:
                notes.append(f"{label}: {len(found)} candidates, used {names[c['mid']]}")
            if kind == "leg":
                keys = (("hip", c["top"]), ("knee", c["mid"]), ("ankle", c["ankle"]),
                        ("toe", c["toe"]), ("toe_tip", c["toe_tip"]), ("heel", c.get("heel")))
            else:
                keys = (("shoulder", c["top"]), ("elbow", c["mid"]), ("wrist", c["wrist"]),
                        ("hand_tip", c["hand_tip"]))
            for role, i in keys:
                if i is not None:
                    roles[f"{side}_{role}"] = int(i)
            end = "ankle" if kind == "leg" else "wrist"
            if c[end] is None:
                missing.append(f"{label} (no {end} below {names[c['mid']]})")
    if missing:
        raise ManikinError(
            "not a humanoid skeleton: cannot find the " + "; ".join(missing)
            + f". Joints: {', '.join(names[:60])}. Pass a JSON name map with --map")
    pelvis = tree.lca(roles["l_hip"], roles["r_hip"])
    chest = tree.lca(roles["l_shoulder"], roles["r_shoulder"])
    roles["pelvis"], roles["chest"] = pelvis, chest
    for side in "lr":
        sh = roles[f"{side}_shoulder"]
        p = int(tree.parents[sh])
        if p not in (chest, -1) and p != pelvis:
            roles[f"{side}_clavicle"] = p
    # head: a joint named like a head below the chest, off the arms; else the chest's main child
    arm_pts = {a for s in "lr" for a in tree.ancestors(roles[f"{s}_wrist"])}
    below = [i for i in range(tree.n_joints) if i not in arm_pts and chest in
             tree.ancestors(i)[1:] and not any(roles.get(f"{s}_clavicle") in tree.ancestors(i)
                                                for s in "lr")]
    heads = [i for i in below if tree.is_word(i, "head")]
    head = min(heads, key=lambda i: len(tree.ancestors(i))) if heads else None
    if head is None and below:
        head = max(below, key=lambda i: len(tree.ancestors(i)))
        notes.append(f"no joint named like a head: used {names[head]}, the end of the neck")
    if head is None:
        raise ManikinError("not a humanoid skeleton: nothing above the chest "
                           f"({names[chest]}) for a neck or head. Joints: "
                           f"{', '.join(names[:60])}")
    path = tree.ancestors(head)[::-1]  # root .. head
    path = path[path.index(pelvis):]
    after_chest = path[path.index(chest) + 1:] if chest in path else path[1:]
    if after_chest and after_chest[0] != head:
        roles["neck_base"] = after_chest[0]
        roles["head"] = head
    else:  # no neck joint: the head joint sits at the base of the neck
        roles["neck_base"] = head
        notes.append(f"no neck joint: {names[head]} taken as the base of the neck")
    top = tree.main_child(head)
    if top is not None:
        roles["head_top"] = int(top)
        path = path + [int(top)]
    return RigMap(roles, tuple(int(i) for i in path), names, family_of(names), "auto",
                  tuple(notes))


def hanim_map(skeleton) -> RigMap:
    """The map of an H-Anim humanoid (any LOA): the roles by their standard names."""
    names = tuple(skeleton.names) + tuple(skeleton.end_site_names)
    index = {n: i for i, n in enumerate(names)}
    roles = {k: index[v] for k, v in HANIM_ROLES.items() if v in index}
    tree = _Tree(skeleton)
    head = roles.get("head", roles.get("neck_base"))
    path = tree.ancestors(head)[::-1]
    if "head_top" in roles:
        path.append(roles["head_top"])
    return RigMap(roles, tuple(path), names, "H-Anim", "H-Anim")


def map_from_names(skeleton, joints: dict, label: str) -> RigMap:
    """A ``RigMap`` from an explicit ``{point name: role or H-Anim name}`` table (a name map
    preset or JSON file; H-Anim names are turned into roles, spine joints into the axis).
    Roles the table leaves out are completed from the topology when possible."""
    names = tuple(skeleton.names) + tuple(skeleton.end_site_names)
    index = {}
    for i, n in enumerate(names):
        index.setdefault(n, i)
        index.setdefault(n.rsplit(":", 1)[-1], i)
    by_hanim = {v: k for k, v in HANIM_ROLES.items() if k != "chest"}
    roles: dict[str, int] = {}
    for cap, target in joints.items():
        i = index.get(cap)
        if i is None:
            continue
        role = target if target in HANIM_ROLES else by_hanim.get(target)
        if role is not None:
            roles.setdefault(role, i)
    try:
        auto = auto_map(skeleton)
    except ManikinError:
        auto = None
    if auto is not None:
        for k, v in auto.roles.items():
            roles.setdefault(k, v)
    missing = [r for r in REQUIRED if r not in roles]
    if missing:
        raise ManikinError(f"name map {label}: no joint for {', '.join(missing)}")
    tree = _Tree(skeleton)
    if "chest" not in roles:
        roles["chest"] = tree.lca(roles["l_shoulder"], roles["r_shoulder"])
    head = roles.get("head", roles.get("neck_base"))
    if head is None:
        raise ManikinError(f"name map {label}: no joint for the head or neck")
    path = tree.ancestors(head)[::-1]
    path = path[path.index(roles["pelvis"]):] if roles["pelvis"] in path else path
    if "head_top" in roles:
        path.append(roles["head_top"])
    return RigMap(roles, tuple(path), names, family_of(names), label)
