"""Friendly joint names for people: ``l_carpal_proximal_interphalangeal_2`` -> "left index
finger, middle joint", shown beside the H-Anim (or file) name in the joint picker and in 3D."""

from __future__ import annotations

import re

_FINGERS = {"1": "thumb", "2": "index finger", "3": "middle finger", "4": "ring finger",
            "5": "little finger"}
_TOES = {"1": "big toe", "2": "second toe", "3": "third toe", "4": "fourth toe",
         "5": "little toe"}
#: H-Anim (and the dog's) joint names without side and number -> words
_WORDS = {
    "humanoid_root": "body root", "sacroiliac": "pelvis", "hip": "hip", "knee": "knee",
    "talocrural": "ankle", "talocalcaneonavicular": "heel joint", "radiocarpal": "wrist",
    "midcarpal": "mid wrist", "shoulder": "shoulder", "elbow": "elbow",
    "sternoclavicular": "collarbone, inner end", "acromioclavicular": "collarbone, outer end",
    "skullbase": "head (skull base)", "pelvis": "pelvis", "stifle": "knee (stifle)",
    "tarsus": "hock", "carpus": "wrist (carpus)", "scapula": "shoulder blade",
    "lumbosacral": "lower back", "thoracolumbar": "mid back",
    "cervicothoracic": "base of the neck", "midcervical": "neck",
    "atlanto_occipital": "head", "temporomandibular": "jaw", "sacrocaudal": "tail root",
    "metatarsophalangeal": "toes", "temporomandibular_joint": "jaw",
}
_DIGIT = [
    (r"carpometacarpal_(\d)", lambda n: f"{_FINGERS.get(n, 'finger ' + n)}, base in the palm"),
    (r"metacarpophalangeal_(\d)", lambda n: f"{_FINGERS.get(n, 'finger ' + n)}, knuckle"),
    (r"carpal_proximal_interphalangeal_(\d)",
     lambda n: f"{_FINGERS.get(n, 'finger ' + n)}, middle joint"),
    (r"carpal_distal_interphalangeal_(\d)",
     lambda n: f"{_FINGERS.get(n, 'finger ' + n)}, end joint"),
    (r"carpal_interphalangeal_(\d)", lambda n: f"{_FINGERS.get(n, 'finger ' + n)}, end joint"),
    (r"tarsometatarsal_(\d)", lambda n: f"midfoot ({_TOES.get(n, 'toe ' + n)})"),
    (r"metatarsophalangeal_(\d)", lambda n: f"{_TOES.get(n, 'toe ' + n)}, base"),
    (r"tarsal_(?:proximal_|distal_)?interphalangeal_(\d)",
     lambda n: f"{_TOES.get(n, 'toe ' + n)}, end joint"),
    (r"vl(\d+)", lambda n: f"lower back (L{n})"),
    (r"vt(\d+)", lambda n: f"upper back (T{n})"),
    (r"vc(\d+)", lambda n: f"neck (C{n})"),
    (r"caudal_(\d+)", lambda n: f"tail ({n})"),
]


def friendly_name(name: str) -> str:
    """Words for a joint name: H-Anim names by table, ``LeftForeArm``-style names split."""
    side = ""
    base = name
    m = re.match(r"^(l|r)_(.+)$", name)
    if m:
        side = "left " if m.group(1) == "l" else "right "
        base = m.group(2)
    if base in _WORDS:
        return side + _WORDS[base]
    for pattern, words in _DIGIT:
        m = re.fullmatch(pattern, base)
        if m:
            return side + words(m.group(1))
    if side:
        return side + base.replace("_", " ")
    # a BVH/glTF name: "LeftForeArm" -> "left fore arm", "mixamorig:Hips" -> "hips"
    base = base.split(":")[-1]
    words = re.sub(r"(?<=[a-z0-9])(?=[A-Z])", " ", base).replace("_", " ").replace(".", " ")
    return re.sub(r"\s+", " ", words).strip().lower() or name


def joint_option(name: str) -> str:
    """The joint picker's entry: friendly name, then the file's name."""
    friendly = friendly_name(name)
    return name if friendly == name.lower() else f"{friendly} · {name}"


def option_joint(option: str) -> str:
    """The joint name in a picker entry (``joint_option``'s inverse)."""
    return option.rsplit(" · ", 1)[-1]
