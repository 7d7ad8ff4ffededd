"""Joint-name normalisation and the vocabulary of the humanoid rigs people use.

``normalise("mixamorig:LeftUpLeg")`` gives ``Name(side="l", base="upleg", number=None,
end=False)``: namespaces (``mixamorig:``, ``|``), rig prefixes (``DEF-``, ``Bip01``,
``J_Bip_``, ``CC_Base_``, ``joint_``...), sides in any spelling (``.L``, ``_l``, ``Left``,
``L_``, ``LThumb``, ``lhand``) and numbering (``spine.001``, ``Spine2``, ``spine_03``) are taken
apart, so that one table of words per anatomical role covers every rig in ``RIG_FAMILIES``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

#: words of each anatomical role (after normalisation: lower case, no side, no number)
ROLE_WORDS = {
    "knee": ("leg", "knee", "shin", "calf", "lowerleg", "shank", "crus", "kneejoint"),
    "elbow": ("forearm", "lowerarm", "elbow"),
    "wrist": ("hand", "wrist", "palm"),
    "ankle": ("foot", "ankle", "talocrural"),
    "toe": ("toe", "toes", "toebase", "ball", "forefoot", "foot", "metatarsophalangeal"),
    "clavicle": ("shoulder", "collar", "clavicle", "clav", "sternoclavicular"),
    "head": ("head", "skullbase", "skull"),
    "neck": ("neck", "lowerneck", "neckbase", "vc7", "vc4"),
    "heel": ("heel", "calcaneous", "calcaneus"),
    "hand_tip": ("handmiddle", "middle", "middlefinger", "fingermiddle", "handindex", "index",
                 "fingers", "fingerbase", "hand", "metacarpophalangeal", "carpometacarpal"),
}

#: bones that ride along a limb without being its joint (twist, roll, helper, IK and pole bones)
HELPER_WORDS = ("twist", "roll", "helper", "share", "ik", "pole", "target", "corrective",
                "mch", "bend", "scale", "offset")

#: rig families and names characteristic of them (for the report, not for the mapping itself)
RIG_FAMILIES = {
    "H-Anim": ("humanoid_root", "sacroiliac", "l_hip", "l_knee", "l_talocrural", "vt1",
               "skullbase", "l_shoulder", "l_elbow", "l_radiocarpal"),
    "CMU (cgspeed MotionBuilder)": ("Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot",
                                    "LeftToeBase", "LowerBack", "Spine1", "Neck1",
                                    "LeftFingerBase"),
    "CMU (cgspeed 3dsMax)": ("Hips", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe",
                             "lowerback", "Chest2", "lowerneck", "LeftCollar", "LFingers"),
    "Mixamo": ("mixamorig:Hips", "mixamorig:LeftUpLeg", "mixamorig:Spine2",
               "mixamorig:HeadTop_End", "mixamorig:LeftHandIndex1", "mixamorig:LeftToe_End"),
    "Blender Rigify": ("spine", "spine.001", "spine.004", "spine.006", "thigh.L", "shin.L",
                       "foot.L", "toe.L", "shoulder.L", "upper_arm.L", "forearm.L", "hand.L",
                       "DEF-thigh.L", "pelvis"),
    "Unreal mannequin": ("root", "pelvis", "spine_01", "spine_03", "neck_01", "clavicle_l",
                         "upperarm_l", "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l",
                         "ball_l", "calf_twist_01_l"),
    "LAFAN1 (Ubisoft)": ("Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "Spine2",
                         "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"),
    "Bandai-Namco": ("joint_Root", "Hips", "Spine", "Chest", "Neck", "Head", "Shoulder_L",
                     "UpperArm_L", "LowerArm_L", "Hand_L", "UpperLeg_L", "LowerLeg_L",
                     "Foot_L", "Toes_L"),
    "SMPL / SMPL-X": ("pelvis", "left_hip", "left_knee", "left_ankle", "left_foot", "spine1",
                      "spine3", "left_collar", "left_shoulder", "left_elbow", "left_wrist",
                      "left_hand", "left_index1", "jaw"),
    "VRM humanoid": ("hips", "spine", "chest", "upperChest", "neck", "head", "leftShoulder",
                     "leftUpperArm", "leftLowerArm", "leftHand", "leftUpperLeg", "leftLowerLeg",
                     "leftFoot", "leftToes"),
}

_PREFIXES = ("valvebiped", "mixamorig", "bip001", "bip01", "bip", "def", "org", "jbip",
             "ccbase", "joint", "jnt", "bone", "bn", "b", "j", "c", "sk", "cc")
_SIDE = {"l": "l", "left": "l", "lft": "l", "lf": "l", "r": "r", "right": "r", "rgt": "r",
         "rt": "r"}
#: words a glued side letter may precede (``lhand``, ``rthumb``, ``lhipjoint``)
_GLUED = ("hand", "hip", "collar", "foot", "thumb", "fingers", "finger", "shoulder", "arm",
          "leg", "knee", "elbow", "wrist", "ankle", "toe", "clavicle", "upleg", "forearm",
          "uparm", "shin", "thigh", "calf", "heel", "ball", "hipjoint")


@dataclass(frozen=True)
class Name:
    """A joint name taken apart: ``side`` ``"l"``/``"r"``/``None``, ``base`` (lower case, no
    side, no number, no separators), ``number`` (``spine.001`` → 1), ``end`` (an end site)."""

    side: str | None
    base: str
    number: int | None
    end: bool

    @property
    def helper(self) -> bool:
        """A twist, roll, IK or helper bone (never a joint of the limb chain)."""
        return any(w in self.base for w in HELPER_WORDS if len(w) > 2) or self.base in (
            "ik", "mch")


def _tokens(text: str) -> list[str]:
    text = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", text)  # camelCase → camel Case
    text = re.sub(r"([A-Z])([A-Z][a-z])", r"\1 \2", text)  # LThumb → L Thumb
    return [t for t in re.split(r"[\s._\-]+", text.lower()) if t]


def normalise(name: str) -> Name:
    """Take a joint name apart (see the module docstring)."""
    raw = str(name)
    raw = raw.replace("|", ":").rsplit(":", 1)[-1]
    toks = _tokens(raw)
    end = False
    while toks and toks[-1] in ("end", "tip", "nub", "site", "endsite"):
        if toks[-1] in ("end", "nub", "site", "endsite"):
            end = True
        toks = toks[:-1] if len(toks) > 1 else toks
        if len(toks) == 1:
            break
    while len(toks) > 1 and toks[0] in _PREFIXES:
        toks = toks[1:]
    side = None
    rest = []
    for t in toks:
        if side is None and t in _SIDE:
            side = _SIDE[t]
            continue
        rest.append(t)
    if side is None and rest:
        t = rest[0]
        for s in ("left", "right"):  # 'leftupleg' written in one word
            if t.startswith(s) and len(t) > len(s):
                side, rest[0] = s[0], t[len(s):]
                break
        else:
            if t[0] in "lr" and t[1:] in _GLUED:
                side, rest[0] = t[0], t[1:]
    number = None
    base = "".join(rest)
    m = re.match(r"^(.*?)(\d+)$", base)
    if m and m.group(1):
        base, number = m.group(1), int(m.group(2))
    return Name(side, base, number, end)


def family_of(names) -> str:
    """The rig family whose characteristic names the skeleton shares most (``"unknown"`` when
    fewer than three match)."""
    names = [str(n) for n in names]
    if any(n.lower().startswith("mixamorig") for n in names):
        return "Mixamo"
    have = {normalise(n) for n in names}
    best, score = "unknown", 2
    for fam, typical in RIG_FAMILIES.items():
        s = sum(normalise(t) in have for t in typical)
        if s > score:
            best, score = fam, s
    return best
