"""Target skeletons: which point of the target stands for which role.

``target_rig(target)`` accepts the H-Anim figures (``"adult"``, ``"child"``, a model name such
as ``"humanoid:stature=1.6"``, or a ``Skeleton`` from ``manikin.models``), a URDF robot or an
MJCF humanoid (a path or a loaded ``Skeleton``) with a preset from ``retarget/presets/``
(matched by its link names), or any other humanoid skeleton (a BVH or glTF character, mapped
automatically like a capture). A preset is JSON::

    {"name": "unitree_h1", "description": "...",
     "links": ["left_hip_yaw_link", "torso_link"],       # all present: the preset applies
     "points": {"pelvis": "pelvis",                       # role -> link
                "neck_base": ["torso_link", [0, 0, 0.45]], # or [link, offset in its frame]
                ...},
     "axial": ["pelvis", "neck_base", "head"]}            # roles from pelvis to head

Points given as an offset in a link's frame stand for places the robot has no link for (a toe,
a wrist); ``docs/retargeting.md`` says where each preset puts them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ParseError
from .mapping import REQUIRED, auto_map

PRESETS = ("unitree_h1", "cmu_humanoid_mjcf")


@dataclass(frozen=True, eq=False)
class TargetRig:
    """A target skeleton and its role points.

    points: role → ``(joint index, offset (3,) in that joint's frame)``.
    axial: roles (or ``"#k"`` for the k-th unnamed axial joint) from the pelvis to the head.
    axial_points: ``[(joint, offset)]`` in the same order.
    up: ``(3,)`` the target world's up axis. label: what the target is (for reports).
    names: role → the target's name for that point.
    """

    skeleton: object
    points: dict
    axial_points: tuple
    up: np.ndarray
    label: str
    names: dict = field(default_factory=dict)
    preset: str = ""
    humanoid: bool = False

    def rest_position(self, point, rest_world) -> np.ndarray:
        """World position ``(3,)`` of ``(joint, offset)`` in the rest pose."""
        wr, wp = rest_world
        from ..rotations import quat_apply

        j, off = point
        return wp[j] + quat_apply(wr[j], off)


def _points_from_map(skeleton, rig) -> tuple[dict, tuple, dict]:
    J = len(skeleton.names)

    def point(i):
        if i < J:
            return (int(i), np.zeros(3))
        k = i - J
        return (int(skeleton.end_site_parents[k]), np.array(skeleton.end_site_offsets[k]))

    pts = {r: point(i) for r, i in rig.roles.items()}
    axial = tuple(point(i) for i in rig.axial)
    names = {r: rig.names[i] for r, i in rig.roles.items()}
    return pts, axial, names


def _load_preset(name: str) -> dict:
    text = resources.files("manikin.retarget").joinpath("presets", f"{name}.json")
    return json.loads(text.read_text("utf-8"))


def preset_for(skeleton) -> str | None:
    """The preset whose ``links`` are all in ``skeleton`` (``None`` if none)."""
    for name in PRESETS:
        data = _load_preset(name)
        if all(link in skeleton for link in data["links"]):
            return name
    return None


def rig_from_preset(skeleton, data: dict, label: str) -> TargetRig:
    """A ``TargetRig`` from a preset's JSON data (see the module docstring). A point may name a
    link (joint), an end site (MJCF site) or ``[link, offset]``; ``axial`` lists roles or
    link/site names."""
    sites = {n: k for k, n in enumerate(skeleton.end_site_names)}

    def resolve(spec, what):
        if not isinstance(spec, str):
            link, off = spec
        elif spec in sites:
            k = sites[spec]
            return ((int(skeleton.end_site_parents[k]),
                     np.asarray(skeleton.end_site_offsets[k], dtype=np.float64)), spec)
        else:
            link, off = spec, (0.0, 0.0, 0.0)
        if link not in skeleton:
            raise ParseError(f"preset {what}: no link {link!r} in the target", label)
        name = link if isinstance(spec, str) else f"{link}+{list(off)}"
        return (skeleton.index(link), np.asarray(off, dtype=np.float64)), name

    pts, names = {}, {}
    for role, spec in data["points"].items():
        pts[role], names[role] = resolve(spec, f"point {role!r}")
    missing = [r for r in REQUIRED if r not in pts]
    if missing:
        raise ParseError(f"preset lacks the roles {', '.join(missing)}", label)
    axial = tuple(pts[r] if r in pts else resolve(r, "axial point")[0] for r in data["axial"])
    up = _up_of(skeleton)
    return TargetRig(skeleton, pts, axial, up, label, names, data.get("name", label))


def _up_of(skeleton) -> np.ndarray:
    up = str(skeleton.metadata.get("up", "Y")).upper()
    return {"Y": np.array([0.0, 1.0, 0.0]), "Z": np.array([0.0, 0.0, 1.0])}.get(
        up, np.array([0.0, 1.0, 0.0]))


def _figure(name: str, stature: float | None):
    from ..models import humanoid, load_model

    if name in ("adult", "child"):
        default = 1.75 if name == "adult" else 1.15
        return humanoid(stature or default, loa=2, age=name)
    sk = load_model(name)
    if stature is not None and sk.metadata.get("model") == "humanoid":
        meta = sk.metadata
        return humanoid(stature, loa=meta["loa"], age=meta["age"])
    return sk


def target_rig(target="adult", *, stature: float | None = None) -> TargetRig:
    """The ``TargetRig`` for ``target`` (see the module docstring).

    stature: metres, for the H-Anim figures (default 1.75 adult, 1.15 child).
    """
    from ..io.formats import READ_FORMATS
    from ..skeleton import Skeleton

    label = (target.name or "skeleton") if isinstance(target, Skeleton) else Path(str(target)).name
    if isinstance(target, Skeleton):
        sk = target
    elif isinstance(target, (str, Path)) and Path(target).suffix.lower() in READ_FORMATS:
        sk = _load_target_file(Path(target))
    else:
        sk = _figure(str(target), stature)
    preset = preset_for(sk)
    if preset is not None:
        return rig_from_preset(sk, _load_preset(preset), f"{label} (preset {preset})")
    rig = auto_map(sk)
    pts, axial, names = _points_from_map(sk, rig)
    return TargetRig(sk, pts, axial, _up_of(sk), label, names, rig.method,
                     humanoid=sk.metadata.get("model") == "humanoid")


def _load_target_file(path: Path):
    if not path.exists():
        raise ManikinError(f"{path}: no such target file")
    ext = path.suffix.lower()
    if ext == ".urdf":
        from ..io.urdf import load_urdf

        return load_urdf(path, floating_base=True)
    if ext in (".xml", ".mjcf"):
        from ..io.mjcf import load_mjcf

        return load_mjcf(path)
    from ..io.formats import load

    obj = load(path)
    return getattr(obj, "skeleton", obj)
