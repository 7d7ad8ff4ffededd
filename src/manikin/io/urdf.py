"""URDF import: a robot description (links and joints) as a manikin ``Skeleton``.

Mapping (one skeleton joint per URDF link, named after the link):

- the root link (the one link that is no joint's child) is the skeleton's root, kind ``"fixed"``,
  or ``"free"`` with ``load_urdf(path, floating_base=True)``;
- every other link carries the URDF joint that leads into it: ``revolute`` → ``"hinge"`` about the
  joint's axis with its lower/upper limits (radians); ``continuous`` → ``"hinge"`` without
  limits; ``prismatic`` → ``"prismatic"`` along the axis with limits in metres; ``fixed`` →
  ``"fixed"``. ``<axis>`` defaults to ``1 0 0`` as in the URDF specification and is normalised.
- ``<origin xyz rpy>``: ``xyz`` is the joint's offset in the parent link's frame; ``rpy`` is the
  rest rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF: fixed axes X, then Y, then Z).

Convention (the URDF one): ``T_parent_child(q) = [R_rpy | xyz] · motion(q)`` with the joint axis
expressed in the joint frame (after ``rpy``). So a hinge's local rotation is
``rest * exp(q axis)`` (manikin's ``Joint(rest=...)``), and a prismatic joint at ``q`` has the
local translation ``xyz + R_rpy @ (axis * q)`` in its parent's frame, rotation ``rest``.
``pose_from_configuration`` / ``joint_arrays`` build exactly these arrays from joint values.

Axes and units are the file's own (URDF robots are usually +Z up, metres); nothing is converted.

Unsupported content fails with ``ParseError`` naming the file, the line and the joint or link:
``floating`` and ``planar`` joints, ``mimic`` joints, a link with two parents, a joint naming an
unknown link, several root links, cycles, malformed XML, unexpanded xacro, missing or
non-numeric attributes. Visual, collision, inertial, transmission and gazebo elements are ignored.

The skeleton's ``metadata`` holds ``"format": "urdf"``, ``"robot"`` (the robot's name),
``"urdf_joints"`` (link name → URDF joint name), ``"urdf_joint_types"`` (link → URDF type) and
``"up": "Z"``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParseError, ShapeError, SkeletonError, UnknownJointError
from ..skeleton import Joint, Pose, Skeleton
from ._joint_values import joint_values
from ._limits import check_skeleton
from ._xml import parse_tree

__all__ = [
    "load_urdf",
    "parse_urdf",
    "quat_from_rpy",
    "joint_arrays",
    "pose_from_configuration",
    "configuration_from_pose",
    "configuration_names",
]

_KIND = {"revolute": "hinge", "continuous": "hinge", "prismatic": "prismatic", "fixed": "fixed"}
_UNSUPPORTED = {
    "floating": "floating joints are not supported inside a tree (use floating_base=True for a "
                "free root)",
    "planar": "planar joints are not supported",
}


# ---- a tiny element tree that remembers line numbers ------------------------------------------
@dataclass
class _Node:
    tag: str
    attrib: dict
    line: int
    children: list = field(default_factory=list)

    def find_all(self, tag: str) -> list[_Node]:
        return [c for c in self.children if c.tag == tag]


def _parse_xml(data: bytes | str, source: str) -> _Node:
    return parse_tree(data, source, _Node)


# ---- attribute parsing ------------------------------------------------------------------------
def _numbers(text: str, n: int, what: str, source: str, line: int) -> tuple[float, ...]:
    parts = text.split()
    if len(parts) != n:
        raise ParseError(f"{what}: expected {n} numbers, got {text!r}", source, line)
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ParseError(f"{what}: expected {n} numbers, got {text!r}", source, line) from None
    if not all(math.isfinite(v) for v in values):
        raise ParseError(f"{what}: values must be finite, got {text!r}", source, line)
    return values


def _number(text: str, what: str, source: str, line: int) -> float:
    return _numbers(text, 1, what, source, line)[0]


def _required(node: _Node, attr: str, what: str, source: str) -> str:
    value = node.attrib.get(attr)
    if value is None or not value.strip():
        raise ParseError(f"{what}: <{node.tag}> needs a {attr!r} attribute", source, node.line)
    return value.strip()


def _single(node: _Node, tag: str, what: str, source: str) -> _Node | None:
    found = node.find_all(tag)
    if len(found) > 1:
        raise ParseError(f"{what}: more than one <{tag}> element", source, found[1].line)
    return found[0] if found else None


def quat_from_rpy(rpy) -> np.ndarray:
    """wxyz quaternion(s) ``(..., 4)`` of URDF roll-pitch-yaw angles ``(..., 3)`` (radians).

    Convention: fixed axes, roll about X first, then pitch about Y, then yaw about Z:
    ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (scipy ``Rotation.from_euler("xyz", rpy)``).
    """
    a = np.asarray(rpy, dtype=np.float64)
    if a.ndim < 1 or a.shape[-1] != 3:
        raise ShapeError(f"rpy: expected (..., 3), got {a.shape}")
    cr, sr = np.cos(a[..., 0] / 2), np.sin(a[..., 0] / 2)
    cp, sp = np.cos(a[..., 1] / 2), np.sin(a[..., 1] / 2)
    cy, sy = np.cos(a[..., 2] / 2), np.sin(a[..., 2] / 2)
    return np.stack([
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    ], axis=-1)


# ---- the loader -------------------------------------------------------------------------------
@dataclass
class _UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str
    xyz: tuple
    rpy: tuple
    axis: tuple
    lower: float | None
    upper: float | None
    line: int


def _read_joint(node: _Node, links: dict, source: str) -> _UrdfJoint:
    name = _required(node, "name", "joint", source)
    what = f"joint {name!r}"
    jtype = _required(node, "type", what, source)
    if jtype in _UNSUPPORTED:
        raise ParseError(f"{what}: {_UNSUPPORTED[jtype]}", source, node.line)
    if jtype not in _KIND:
        raise ParseError(f"{what}: unknown joint type {jtype!r}; valid types: revolute, "
                         f"continuous, prismatic, fixed", source, node.line)
    mimic = _single(node, "mimic", what, source)
    if mimic is not None:
        raise ParseError(f"{what}: mimic joints are not supported (it follows joint "
                         f"{mimic.attrib.get('joint', '?')!r}); remove <mimic> to make it an "
                         f"independent joint", source, mimic.line)
    ends = {}
    for end in ("parent", "child"):
        el = _single(node, end, what, source)
        if el is None:
            raise ParseError(f"{what}: missing <{end} link=...>", source, node.line)
        link = _required(el, "link", f"{what} <{end}>", source)
        if link not in links:
            raise ParseError(f"{what}: {end} link {link!r} is not a <link> of this robot",
                             source, el.line)
        ends[end] = link
    if ends["parent"] == ends["child"]:
        raise ParseError(f"{what}: parent and child are the same link {ends['parent']!r}",
                         source, node.line)
    xyz, rpy = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    origin = _single(node, "origin", what, source)
    if origin is not None:
        if "xyz" in origin.attrib:
            xyz = _numbers(origin.attrib["xyz"], 3, f"{what} origin xyz", source, origin.line)
        if "rpy" in origin.attrib:
            rpy = _numbers(origin.attrib["rpy"], 3, f"{what} origin rpy", source, origin.line)
    axis = (1.0, 0.0, 0.0)
    ax = _single(node, "axis", what, source)
    if ax is not None and jtype != "fixed":
        axis = _numbers(_required(ax, "xyz", f"{what} axis", source), 3, f"{what} axis xyz",
                        source, ax.line)
        big = max(abs(v) for v in axis)  # scaled first: no overflow, no underflow
        norm = math.sqrt(sum((v / big) ** 2 for v in axis)) * big if big > 0 else 0.0
        if norm < 1e-12:
            raise ParseError(f"{what}: axis must be non-zero, got {ax.attrib['xyz']!r}",
                             source, ax.line)
        axis = tuple(v / norm for v in axis)
    lower = upper = None
    if jtype in ("revolute", "prismatic"):
        lim = _single(node, "limit", what, source)
        if lim is None:
            raise ParseError(f"{what}: a {jtype} joint needs a <limit lower=... upper=...> "
                             f"element (use type=\"continuous\" for an unlimited hinge)",
                             source, node.line)
        # URDF specification: lower and upper default to 0 when absent.
        lower = _number(lim.attrib.get("lower", "0"), f"{what} limit lower", source, lim.line)
        upper = _number(lim.attrib.get("upper", "0"), f"{what} limit upper", source, lim.line)
        if lower > upper:
            raise ParseError(f"{what}: limit lower {lower} > upper {upper}", source, lim.line)
    return _UrdfJoint(name, jtype, ends["parent"], ends["child"], xyz, rpy, axis, lower, upper,
                      node.line)


def parse_urdf(text: str | bytes, source: str = "<string>", *,
               floating_base: bool = False) -> Skeleton:
    """The ``Skeleton`` of a URDF document given as text; ``source`` names it in errors."""
    root = _parse_xml(text, source)
    if root.tag != "robot":
        raise ParseError(f"expected a <robot> root element, got <{root.tag}>", source, root.line)
    robot = root.attrib.get("name", "")
    for node in root.children:
        if node.tag.startswith("xacro:"):
            raise ParseError(f"unexpanded xacro element <{node.tag}>: run `xacro` on the file "
                             f"first", source, node.line)

    links: dict[str, _Node] = {}
    for node in root.find_all("link"):
        name = _required(node, "name", "link", source)
        if name in links:
            raise ParseError(f"duplicate link {name!r} (first defined on line "
                             f"{links[name].line})", source, node.line)
        links[name] = node
    if not links:
        raise ParseError("the robot has no <link>", source, root.line)

    joints: list[_UrdfJoint] = []
    joint_names: dict[str, int] = {}
    into: dict[str, _UrdfJoint] = {}
    for node in root.find_all("joint"):
        j = _read_joint(node, links, source)
        if j.name in joint_names:
            raise ParseError(f"duplicate joint {j.name!r} (first defined on line "
                             f"{joint_names[j.name]})", source, j.line)
        joint_names[j.name] = j.line
        if j.child in into:
            first = into[j.child]
            raise ParseError(f"link {j.child!r} has two parents: joint {first.name!r} (line "
                             f"{first.line}) and joint {j.name!r}; URDF describes a tree",
                             source, j.line)
        into[j.child] = j
        joints.append(j)

    roots = [n for n in links if n not in into]
    if len(roots) != 1:
        if not roots:
            raise ParseError("every link is some joint's child: the joints form a cycle",
                             source, root.line)
        lines = ", ".join(f"{n!r} (line {links[n].line})" for n in roots)
        raise ParseError(f"expected one root link, got {len(roots)}: {lines}; every other link "
                         f"must be the child of a joint", source, links[roots[1]].line)
    base = roots[0]
    # everything must hang from the root (a cycle elsewhere leaves links unreachable)
    children: dict[str, list[str]] = {n: [] for n in links}
    for j in joints:
        children[j.parent].append(j.child)
    seen, stack = set(), [base]
    while stack:
        n = stack.pop()
        seen.add(n)
        stack.extend(c for c in children[n] if c not in seen)
    lost = [n for n in links if n not in seen]
    if lost:
        j = into[lost[0]]
        raise ParseError(f"joints form a cycle through links {lost}", source, j.line)

    out = [Joint(base, None, (0.0, 0.0, 0.0), kind="free" if floating_base else "fixed")]
    for j in joints:
        kind = _KIND[j.kind]
        kw = {}
        if kind != "fixed":
            kw["axes"] = j.axis
            if j.lower is not None:
                kw["lower"], kw["upper"] = (j.lower,), (j.upper,)
        rest = tuple(float(v) for v in quat_from_rpy(j.rpy))
        out.append(Joint(j.child, j.parent, j.xyz, kind=kind, rest=rest, **kw))
    meta = {
        "format": "urdf",
        "robot": robot,
        "up": "Z",
        "urdf_joints": {j.child: j.name for j in joints},
        "urdf_joint_types": {j.child: j.kind for j in joints},
    }
    try:
        skeleton = Skeleton(tuple(out), (), robot, meta)
    except SkeletonError as exc:  # pragma: no cover - everything is checked above
        raise ParseError(str(exc), source) from None
    return check_skeleton(skeleton, source)


def load_urdf(path, *, floating_base: bool = False) -> Skeleton:
    """Read a URDF file as a ``Skeleton`` (one joint per link, named after the link).

    floating_base: make the root link a ``"free"`` joint (6 DOF) instead of ``"fixed"``.
    Raises ``ParseError`` (file, line, joint/link) for anything unsupported; see the module doc.
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    return parse_urdf(data, path, floating_base=floating_base)


# ---- joint values <-> pose arrays -------------------------------------------------------------
def _moving(skeleton: Skeleton) -> list[int]:
    return [i for i, k in enumerate(skeleton.kinds) if k in ("hinge", "prismatic")]


def configuration_names(skeleton: Skeleton) -> list[str]:
    """Names of the 1-DOF (hinge / prismatic) joints in skeleton order: the layout of the ``q``
    vectors that ``joint_arrays`` and ``configuration_from_pose`` use. URDF joint names when the
    skeleton came from a URDF, else skeleton joint names."""
    urdf = skeleton.metadata.get("urdf_joints", {})
    return [urdf.get(skeleton.names[i], skeleton.names[i]) for i in _moving(skeleton)]


def joint_arrays(skeleton: Skeleton, q):
    """Local rotations ``(..., J, 4)`` and translations ``(..., J, 3)`` from joint values.

    q: ``(..., n)`` values of the hinge and prismatic joints in ``configuration_names`` order
    (radians / metres). Other joints (fixed, the root) take their rest rotation and offset.
    Hinge: ``rest * exp(q axis)``; prismatic: translation ``offset + rest @ (axis q)``.
    """
    idx = _moving(skeleton)
    a, rot, trans = joint_values(skeleton, q, len(idx), "q")
    from ..rotations.quaternion import quat_apply, quat_multiply

    for k, i in enumerate(idx):
        axis = skeleton.axes[i, 0]
        if skeleton.kinds[i] == "hinge":
            half = 0.5 * a[..., k, None]
            motion = np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)
            rot[..., i, :] = quat_multiply(skeleton.rest_rotations[i], motion)
        else:
            trans[..., i, :] = skeleton.offsets[i] + quat_apply(
                skeleton.rest_rotations[i], a[..., k, None] * axis)
    return rot, trans


def pose_from_configuration(skeleton: Skeleton, q, root_position=None,
                            root_rotation=None) -> Pose:
    """A ``Pose`` from joint values.

    q: a mapping from joint name (URDF joint name or link name) to value, missing joints at 0;
        or a ``(n,)`` vector in ``configuration_names`` order.
    root_position, root_rotation: ``(3,)`` and wxyz ``(4,)`` of the root link in the world
        (default: origin, identity); for a fixed base leave them at their defaults to match the
        URDF world frame.
    ``Pose.translations`` is set only when the skeleton has prismatic joints.
    """
    names = configuration_names(skeleton)
    if isinstance(q, Mapping):
        vec = np.zeros(len(names))
        slot = {n: k for k, n in enumerate(names)}
        links = [skeleton.names[i] for i in _moving(skeleton)]
        slot.update({n: k for k, n in enumerate(links)})
        for name, value in q.items():
            if name not in slot:
                raise UnknownJointError(name, names, what="moving joint")
            try:
                vec[slot[name]] = float(value)
            except (TypeError, ValueError):
                raise ShapeError(f"q[{name!r}]: expected a number, got {value!r}") from None
    else:
        vec = np.asarray(q, dtype=np.float64)
        if vec.shape != (len(names),):
            raise ShapeError(f"q: expected ({len(names)},) joint values, got {vec.shape}")
    rot, trans = joint_arrays(skeleton, vec)
    root = np.zeros(3) if root_position is None else np.asarray(root_position, np.float64)
    if root.shape != (3,) or not np.all(np.isfinite(root)):
        raise ShapeError(f"root_position: expected 3 finite numbers, got {root_position!r}")
    if root_rotation is not None:
        r = np.asarray(root_rotation, np.float64)
        if r.shape != (4,) or not np.all(np.isfinite(r)) or abs(np.linalg.norm(r) - 1) > 1e-6:
            raise ShapeError(f"root_rotation: expected a unit wxyz quaternion, got "
                             f"{root_rotation!r}")
        rot[0] = r
    has_prismatic = "prismatic" in skeleton.kinds
    return Pose(rot, root, trans if has_prismatic else None)


def configuration_from_pose(skeleton: Skeleton, pose: Pose) -> np.ndarray:
    """Joint values ``(n,)`` (``configuration_names`` order) of a pose: the inverse of
    ``pose_from_configuration`` for hinge angles in ``(-π, π]`` and prismatic displacements."""
    from ..rotations.quaternion import quat_apply, quat_conjugate, quat_multiply

    idx = _moving(skeleton)
    out = np.zeros(len(idx))
    rest = skeleton.rest_rotations
    for k, i in enumerate(idx):
        axis = skeleton.axes[i, 0]
        if skeleton.kinds[i] == "hinge":
            m = quat_multiply(quat_conjugate(rest[i]), pose.rotations[i])
            angle = 2.0 * math.atan2(float(np.dot(m[1:], axis)), float(m[0]))
            out[k] = math.remainder(angle, 2 * math.pi)
        else:
            t = skeleton.offsets[i] if pose.translations is None else pose.translations[i]
            local = quat_apply(quat_conjugate(rest[i]), t - skeleton.offsets[i])
            out[k] = float(np.dot(local, axis))
    return out
