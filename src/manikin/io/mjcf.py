"""MJCF (MuJoCo XML) import: the body tree of a MuJoCo model as a manikin ``Skeleton``.

One skeleton joint per MJCF ``<body>``, named after the body (``body<N>`` for an unnamed body,
``N`` being MuJoCo's body id); the skeleton's root is the one body under ``<worldbody>``, or a
fixed joint ``world`` when the worldbody holds several bodies. A body's ``pos`` is the joint's
offset and its orientation (``quat``, ``axisangle``, ``euler`` with the compiler's ``eulerseq``,
``xyaxes``, ``zaxis``) its rest rotation, so the skeleton's rest pose is the model's reference
configuration (``qpos0``): body world positions and orientations there equal MuJoCo's
``mj_kinematics`` at ``qpos0``. Sites become end sites (named after the site; ``<body>_site<k>``
when unnamed). Axes and units are the file's own (MuJoCo: +Z up, metres); nothing is converted.

How the MJCF joints of a body map onto one manikin joint (its kind and DOF):

=====================================================  ======================================
MJCF joints in the body                                manikin joint
=====================================================  ======================================
none                                                   ``fixed``
one ``hinge``                                          ``hinge`` about its axis, its range
one ``slide``                                          ``prismatic`` along its axis, its range
one ``ball``                                           ``ball``; a range ``r`` becomes a swing
                                                       cone ``r`` and twist ``±r`` (looser than
                                                       MuJoCo's total-angle limit)
``free`` / ``<freejoint>``                             ``free`` (6 DOF)
2 or 3 hinges along distinct body axes (``±X/Y/Z``)    ``universal`` / ``ball`` with those axis
                                                       letters in MJCF order (intrinsic, as
                                                       MuJoCo composes them) and their ranges
other hinge combinations                               ``ball`` (3 DOF, unlimited)
any other combination (slides with hinges, ...)        ``free`` (6 DOF, unlimited)
=====================================================  ======================================

Every MJCF joint is kept, in MuJoCo's order, in ``skeleton.metadata["mjcf_joints"]`` (name,
body, type, axis, pos, ref, range, qpos address), and ``pose_from_qpos`` turns a MuJoCo ``qpos``
vector into the exact manikin pose (local rotations and, where a joint's anchor ``pos`` is not
the body origin or a slide moves, local translations). A hinge's manikin angle is ``q - ref``;
a negative body axis (``0 -1 0``) in a multi-hinge body flips the angle's sign.

Read: ``<compiler angle eulerseq autolimits>``, ``<default>`` classes (nested, ``class``,
``childclass``), ``<include file>`` (relative to the including file, never outside the main
file's folder), ``<frame>`` (its pose composed onto its bodies and sites), ``joint`` ``type pos
axis range limited ref``. Ignored without a word: geoms, assets, actuators, sensors, contacts,
options, visual, keyframes, lights, cameras, inertials. Ignored with a warning (they change
kinematics or add bodies manikin does not build): ``<tendon>``, ``<equality>``, ``<composite>``,
``<flexcomp>``, ``<flex>``, ``<skin>``, ``<plugin>``; the warning lists them with their lines and
``metadata["mjcf_ignored"]`` keeps the list. Fails with ``ParseError`` (file and line):
malformed XML, a DTD, ``<replicate>`` and ``<attach>``, ``coordinate="global"``, bad numbers,
two orientations on one element, an unknown class, a free joint below a top-level body, repeated
names, include cycles, files outside the folder, and inputs past the size bounds below.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParseError, ShapeError, SkeletonError
from ..rotations.matrix import quat_from_matrix
from ..rotations.quaternion import quat_apply, quat_from_axis_angle, quat_multiply
from ..skeleton import EndSite, Joint, Pose, Skeleton
from ._joint_values import joint_values
from ._xml import parse_tree

__all__ = ["load_mjcf", "parse_mjcf", "pose_from_qpos", "qpos_size", "reference_qpos",
           "save_mjcf", "format_mjcf", "save_qpos", "qpos_from_motion"]

#: bounds on hostile input
MAX_BYTES = 64 * 1024 * 1024  # one file
MAX_ELEMENTS = 1_000_000  # all files together
MAX_DEPTH = 512  # XML nesting
MAX_INCLUDES = 256  # included files in all
MAX_INCLUDE_DEPTH = 16

_WARN_TAGS = {"tendon", "equality", "composite", "flexcomp", "flex", "skin", "plugin"}
_FAIL_TAGS = {
    "replicate": "<replicate> is not supported: expand it (MuJoCo's mj_saveLastXML) first",
    "attach": "<attach> is not supported: expand it (MuJoCo's mj_saveLastXML) first",
}
_JOINT_TYPES = ("free", "ball", "slide", "hinge")
_QPOS_SIZE = {"free": 7, "ball": 4, "slide": 1, "hinge": 1}


# ---- XML with line numbers, includes expanded ---------------------------------------------------
@dataclass
class _Node:
    tag: str
    attrib: dict
    line: int
    source: str
    children: list = field(default_factory=list)


class _Counter:
    def __init__(self, allow_external: bool = True):
        self.elements = 0
        self.includes = 0
        self.allow_external = allow_external


def _read_bytes(path: str, source: str, line: int | None) -> bytes:
    try:
        size = os.path.getsize(path)
        if size > MAX_BYTES:
            raise ParseError(f"file is {size} bytes, more than the {MAX_BYTES} manikin reads",
                             path)
        with open(path, "rb") as f:
            return f.read(MAX_BYTES + 1)
    except OSError as exc:
        raise ParseError(f"cannot read {path!r}: {exc.strerror or exc}", source, line) from None


def _parse_xml(data: bytes | str, source: str, counter: _Counter) -> _Node:
    def check(line, depth):
        counter.elements += 1
        if counter.elements > MAX_ELEMENTS:
            raise ParseError(f"more than {MAX_ELEMENTS} XML elements", source, line)
        if depth >= MAX_DEPTH:
            raise ParseError(f"XML nested deeper than {MAX_DEPTH} elements", source, line)

    return parse_tree(data, source, lambda tag, attrib, line: _Node(tag, attrib, line, source),
                      check=check, no_doctype="a DTD (<!DOCTYPE>) is not allowed in MJCF")


def _expand_includes(node: _Node, folder: str, counter: _Counter, chain: tuple) -> None:
    """Replace every ``<include file>`` below ``node`` by the children of the included file's
    ``<mujoco>`` element (depth bounded, cycles refused, files kept inside ``folder``)."""
    todo = [node]
    while todo:
        n = todo.pop()
        out = []
        for c in n.children:
            if c.tag != "include":
                out.append(c)
                todo.append(c)
                continue
            out.extend(_included(c, folder, counter, chain))
        n.children = out


def _included(node: _Node, folder: str, counter: _Counter, chain: tuple) -> list[_Node]:
    name = node.attrib.get("file", "").strip()
    if not name:
        raise ParseError("<include> needs a 'file' attribute", node.source, node.line)
    if not counter.allow_external:
        raise ParseError(f"<include file={name!r}>: this file may reference no other file "
                         "(allow_external=False)", node.source, node.line)
    if len(chain) > MAX_INCLUDE_DEPTH:
        raise ParseError(f"includes nested deeper than {MAX_INCLUDE_DEPTH}", node.source,
                         node.line)
    counter.includes += 1
    if counter.includes > MAX_INCLUDES:
        raise ParseError(f"more than {MAX_INCLUDES} included files", node.source, node.line)
    base = os.path.dirname(os.path.realpath(node.source))
    path = os.path.realpath(os.path.join(base, name))
    if os.path.commonpath([path, folder]) != folder:
        raise ParseError(f"<include file={name!r}> points outside the model's folder "
                         f"{folder!r}; manikin reads only files inside it", node.source,
                         node.line)
    if path in chain:
        raise ParseError(f"<include file={name!r}> includes itself (cycle through "
                         f"{' -> '.join(os.path.basename(c) for c in chain + (path,))})",
                         node.source, node.line)
    if not os.path.isfile(path):
        raise ParseError(f"<include file={name!r}>: no such file", node.source, node.line)
    root = _parse_xml(_read_bytes(path, node.source, node.line), path, counter)
    if root.tag != "mujoco":
        raise ParseError(f"an included file must have a <mujoco> root element, got "
                         f"<{root.tag}>", path, root.line)
    _expand_includes(root, folder, counter, chain + (path,))
    return root.children


# ---- numbers and orientations -------------------------------------------------------------------
def _numbers(text: str, n: int | None, what: str, node: _Node) -> tuple[float, ...]:
    parts = text.split()
    want = "" if n is None else f"{n} "
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise ParseError(f"{what}: expected {want}numbers, got {text!r}", node.source,
                         node.line) from None
    if (n is not None and len(values) != n) or not values:
        raise ParseError(f"{what}: expected {want}numbers, got {text!r}", node.source, node.line)
    if not all(math.isfinite(v) for v in values):
        raise ParseError(f"{what}: values must be finite, got {text!r}", node.source, node.line)
    return values


def _unit(v, what: str, node: _Node) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(a))
    if n < 1e-12:
        raise ParseError(f"{what}: must be non-zero, got {' '.join(map(str, v))!r}",
                         node.source, node.line)
    return a / n


@dataclass(frozen=True)
class _Compiler:
    degree: bool = True
    eulerseq: str = "xyz"
    autolimits: bool = True

    def angle(self, value: float) -> float:
        return math.radians(value) if self.degree else value


_ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")


def _orientation(attrs: dict, comp: _Compiler, what: str, node: _Node) -> np.ndarray:
    """The wxyz rotation an element's orientation attributes describe (identity when none)."""
    given = [k for k in _ORIENTATIONS if k in attrs]
    if len(given) > 1:
        raise ParseError(f"{what}: more than one orientation ({', '.join(given)}); give one",
                         node.source, node.line)
    if not given:
        return np.array([1.0, 0.0, 0.0, 0.0])
    kind = given[0]
    text = attrs[kind]
    if kind == "quat":
        return _unit(_numbers(text, 4, f"{what} quat", node), f"{what} quat", node)
    if kind == "axisangle":
        v = _numbers(text, 4, f"{what} axisangle", node)
        return quat_from_axis_angle(_unit(v[:3], f"{what} axisangle axis", node), comp.angle(v[3]))
    if kind == "euler":
        v = _numbers(text, 3, f"{what} euler", node)
        q = np.array([1.0, 0.0, 0.0, 0.0])
        for letter, angle in zip(comp.eulerseq, v, strict=True):
            axis = np.eye(3)["xyz".index(letter.lower())]
            r = quat_from_axis_angle(axis, comp.angle(angle))
            # MuJoCo: lowercase axes move with the frame (intrinsic), uppercase stay fixed
            q = quat_multiply(q, r) if letter.islower() else quat_multiply(r, q)
        return q / np.linalg.norm(q)
    if kind == "xyaxes":
        v = _numbers(text, 6, f"{what} xyaxes", node)
        x = _unit(v[:3], f"{what} xyaxes x", node)
        y = np.asarray(v[3:]) - x * float(np.dot(x, v[3:]))
        y = _unit(y, f"{what} xyaxes y (after removing its x part)", node)
        return quat_from_matrix(np.column_stack([x, y, np.cross(x, y)]))
    z = _unit(_numbers(text, 3, f"{what} zaxis", node), f"{what} zaxis", node)
    # MuJoCo's mju_quatZ2Vec: the shortest rotation taking +Z to z
    axis = np.cross([0.0, 0.0, 1.0], z)
    s = float(np.linalg.norm(axis))
    if s < 1e-10:
        return np.array([1.0, 0.0, 0.0, 0.0]) if z[2] > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    return quat_from_axis_angle(axis / s, math.atan2(s, z[2]))


def _vec3(attrs: dict, key: str, default, what: str, node: _Node) -> np.ndarray:
    if key not in attrs:
        return np.asarray(default, dtype=np.float64)
    return np.asarray(_numbers(attrs[key], 3, f"{what} {key}", node))


def _bool(attrs: dict, key: str, default: str, what: str, node: _Node) -> str:
    value = attrs.get(key, default).strip().lower()
    if value not in ("true", "false", "auto"):
        raise ParseError(f"{what}: {key} must be true, false or auto, got {value!r}",
                         node.source, node.line)
    return value


# ---- defaults -----------------------------------------------------------------------------------
def _read_defaults(model: _Node) -> dict[str, dict[str, dict]]:
    """class name -> element tag -> attributes (inherited from the enclosing classes)."""
    classes: dict[str, dict[str, dict]] = {"main": {}}
    lines: dict[str, tuple] = {}
    tops = [c for c in model.children if c.tag == "default"]
    todo = [(d, None) for d in reversed(tops)]
    while todo:
        node, parent = todo.pop()
        name = node.attrib.get("class")
        if parent is None:
            name = name or "main"
            base = classes.get(name, {})
        else:
            if not name:
                raise ParseError("a nested <default> needs a 'class' attribute", node.source,
                                 node.line)
            base = classes[parent]
        if parent is not None and name in lines:
            first = lines[name]
            raise ParseError(f"repeated default class {name!r} (first on {first[0]}:{first[1]})",
                             node.source, node.line)
        lines[name] = (node.source, node.line)
        own = {tag: dict(attrs) for tag, attrs in base.items()}
        for child in node.children:
            if child.tag == "default":
                continue
            merged = dict(own.get(child.tag, {}))
            merged.update(child.attrib)
            own[child.tag] = merged
        classes[name] = own
        todo.extend((d, name) for d in reversed([c for c in node.children
                                                  if c.tag == "default"]))
    return classes


def _attrs(node: _Node, classes: dict, childclass: str, tag: str | None = None) -> dict:
    cls = node.attrib.get("class", childclass)
    if cls not in classes:
        raise ParseError(f"<{node.tag}>: unknown default class {cls!r}; defined: "
                         f"{', '.join(sorted(classes))}", node.source, node.line)
    out = dict(classes[cls].get(tag or node.tag, {}))
    out.update(node.attrib)
    return out


# ---- the body tree ------------------------------------------------------------------------------
@dataclass
class _MJoint:
    name: str
    body: str
    type: str
    axis: tuple
    pos: tuple
    ref: float
    range: tuple | None
    qposadr: int
    line: int
    source: str


@dataclass
class _Body:
    name: str
    parent: str | None
    pos: np.ndarray
    quat: np.ndarray
    joints: list
    node: _Node


def _read_joint(node: _Node, attrs: dict, comp: _Compiler, body: str, index: int,
                qposadr: int) -> _MJoint:
    free = node.tag == "freejoint"
    name = attrs.get("name", "").strip()
    what = f"joint {name or index!r} of body {body!r}"
    jtype = "free" if free else attrs.get("type", "hinge").strip()
    if jtype not in _JOINT_TYPES:
        raise ParseError(f"{what}: unknown joint type {jtype!r}; valid: "
                         f"{', '.join(_JOINT_TYPES)}", node.source, node.line)
    pos = tuple(_vec3(attrs, "pos", (0, 0, 0), what, node)) if not free else (0.0, 0.0, 0.0)
    axis = (0.0, 0.0, 1.0)
    if jtype in ("hinge", "slide"):
        axis = tuple(_unit(_vec3(attrs, "axis", (0, 0, 1), what, node), f"{what} axis", node))
    angular = jtype in ("hinge", "ball")
    ref = 0.0
    if jtype in ("hinge", "slide") and "ref" in attrs:
        ref = _numbers(attrs["ref"], 1, f"{what} ref", node)[0]
        ref = comp.angle(ref) if angular else ref
    rng = None
    if not free and jtype != "free":
        limited = _bool(attrs, "limited", "auto", what, node)
        has_range = "range" in attrs
        if limited == "auto":
            if has_range and not comp.autolimits:
                raise ParseError(f"{what}: a range with limited='auto' needs "
                                 f"<compiler autolimits='true'> (or limited='true')",
                                 node.source, node.line)
            on = has_range
        else:
            on = limited == "true"
        if on:
            lo, hi = _numbers(attrs.get("range", "0 0"), 2, f"{what} range", node)
            if angular:
                lo, hi = comp.angle(lo), comp.angle(hi)
            if jtype == "ball":
                if hi < 0 or lo != 0:
                    raise ParseError(f"{what}: a ball joint's range must be '0 max', got "
                                     f"{attrs['range']!r}", node.source, node.line)
            elif lo >= hi:
                raise ParseError(f"{what}: range lower {lo} must be below upper {hi}",
                                 node.source, node.line)
            rng = (lo, hi)
    return _MJoint(name, body, jtype, axis, pos, ref, rng, qposadr, node.line, node.source)


def _letters(axes: list[tuple]) -> tuple[str, list[float]] | None:
    """Axis letters and signs when every axis is a distinct ±X/Y/Z, else ``None``."""
    letters, signs = "", []
    for a in axes:
        k = int(np.argmax(np.abs(a)))
        if abs(abs(a[k]) - 1.0) > 1e-12:
            return None
        letters += "XYZ"[k]
        signs.append(math.copysign(1.0, a[k]))
    if len(set(letters)) != len(letters):
        return None
    return letters, signs


def _manikin_joint(b: _Body) -> tuple[Joint, dict]:
    """The manikin joint of an MJCF body, and how its DOF relate to the MJCF joints."""
    base = dict(name=b.name, parent=b.parent, offset=tuple(b.pos), rest=tuple(b.quat))
    js = b.joints
    types = [j.type for j in js]
    if not js:
        return Joint(kind="fixed", **base), {"map": "fixed"}
    if types == ["free"]:
        return Joint(kind="free", **base), {"map": "free"}
    if types == ["hinge"] or types == ["slide"]:
        j = js[0]
        kw = {}
        if j.range is not None:
            kw = {"lower": (j.range[0] - j.ref,), "upper": (j.range[1] - j.ref,)}
        kind = "hinge" if j.type == "hinge" else "prismatic"
        return Joint(kind=kind, axes=j.axis, **kw, **base), {"map": kind}
    if types == ["ball"]:
        kw = {}
        if js[0].range is not None:
            r = min(js[0].range[1], math.pi)
            kw = {"swing": r, "twist": (-r, r)}
        return Joint(kind="ball", **kw, **base), {"map": "ball"}
    if all(t == "hinge" for t in types) and len(js) in (2, 3):
        found = _letters([j.axis for j in js])
        if found is not None:
            letters, signs = found
            lower, upper = [], []
            for j, s in zip(js, signs, strict=True):
                lo, hi = (-math.inf, math.inf) if j.range is None else j.range
                lo, hi = lo - j.ref, hi - j.ref
                lower.append(lo if s > 0 else -hi)
                upper.append(hi if s > 0 else -lo)
            kind = "universal" if len(js) == 2 else "ball"
            kw = {}
            if any(math.isfinite(v) for v in lower + upper):
                kw = {"lower": tuple(lower), "upper": tuple(upper)}
            return (Joint(kind=kind, axes=letters, **kw, **base),
                    {"map": kind, "signs": signs})
    if all(t in ("hinge", "ball") for t in types):
        return Joint(kind="ball", **base), {"map": "ball"}
    return Joint(kind="free", **base), {"map": "free"}


def _walk(world: _Node, classes: dict, comp: _Compiler, ignored: list):
    """Bodies (MuJoCo's depth-first order), MJCF joints and sites below ``<worldbody>``."""
    bodies: list[_Body] = []
    joints: list[_MJoint] = []
    sites: list[tuple] = []
    names: dict[str, _Node] = {}
    joint_names: dict[str, _MJoint] = {}
    qposadr = 0
    # stack items: (node, parent body name or None for world, frame pos, frame quat, childclass)
    stack = [(c, None, np.zeros(3), np.array([1.0, 0, 0, 0]), "main")
             for c in reversed(world.children)]
    site_count: dict[str | None, int] = {}
    while stack:
        node, parent, fpos, fquat, cls = stack.pop()
        tag = node.tag
        if tag in _FAIL_TAGS:
            raise ParseError(_FAIL_TAGS[tag], node.source, node.line)
        if tag in _WARN_TAGS:
            ignored.append((tag, node.source, node.line))
            continue
        if tag == "frame":
            attrs = _attrs(node, classes, cls)
            what = "<frame>"
            pos = fpos + quat_apply(fquat, _vec3(attrs, "pos", (0, 0, 0), what, node))
            quat = quat_multiply(fquat, _orientation(attrs, comp, what, node))
            sub = node.attrib.get("childclass", cls)
            if sub not in classes:
                raise ParseError(f"<frame>: unknown childclass {sub!r}", node.source, node.line)
            for c in reversed(node.children):
                if c.tag in ("joint", "freejoint"):
                    raise ParseError("a <frame> cannot hold joints", c.source, c.line)
                stack.append((c, parent, pos, quat, sub))
            continue
        if tag == "site":
            attrs = _attrs(node, classes, cls)
            k = site_count.get(parent, 0)
            site_count[parent] = k + 1
            name = attrs.get("name", "").strip() or f"{parent or 'world'}_site{k}"
            pos = fpos + quat_apply(fquat, _vec3(attrs, "pos", (0, 0, 0), f"site {name!r}",
                                                   node))
            sites.append((name, parent, pos, node))
            continue
        if tag != "body":
            continue
        body_index = len(bodies) + 1  # MuJoCo's body id (0 is the world)
        name = node.attrib.get("name", "").strip() or f"body{body_index}"
        what = f"body {name!r}"
        if name in names or name == "world":
            first = names.get(name)
            where = f" (first on {first.source}:{first.line})" if first is not None else ""
            raise ParseError(f"repeated body name {name!r}{where}", node.source, node.line)
        names[name] = node
        sub = node.attrib.get("childclass", cls)
        if sub not in classes:
            raise ParseError(f"{what}: unknown childclass {sub!r}; defined: "
                             f"{', '.join(sorted(classes))}", node.source, node.line)
        pos = fpos + quat_apply(fquat, _vec3(node.attrib, "pos", (0, 0, 0), what, node))
        quat = quat_multiply(fquat, _orientation(node.attrib, comp, what, node))
        quat = quat / np.linalg.norm(quat)
        body = _Body(name, parent, pos, quat, [], node)
        bodies.append(body)
        for c in node.children:
            if c.tag not in ("joint", "freejoint"):
                continue
            attrs = dict(c.attrib) if c.tag == "freejoint" else _attrs(c, classes, sub)
            j = _read_joint(c, attrs, comp, name, len(joints), qposadr)
            if j.type == "free" and parent is not None:
                raise ParseError(f"joint {j.name or len(joints)!r}: a free joint must be in a "
                                 f"top-level body (a child of <worldbody>), not in {name!r}",
                                 c.source, c.line)
            if j.type == "free" and body.joints:
                raise ParseError(f"body {name!r}: a free joint cannot share its body with "
                                 f"other joints", c.source, c.line)
            if j.name:
                if j.name in joint_names:
                    first = joint_names[j.name]
                    raise ParseError(f"repeated joint name {j.name!r} (first on "
                                     f"{first.source}:{first.line})", c.source, c.line)
                joint_names[j.name] = j
            body.joints.append(j)
            joints.append(j)
            qposadr += _QPOS_SIZE[j.type]
        if any(j.type == "free" for j in body.joints) and len(body.joints) > 1:
            c = body.joints[1]
            raise ParseError(f"body {name!r}: a free joint cannot share its body with other "
                             f"joints", c.source, c.line)
        for c in reversed(node.children):
            if c.tag not in ("joint", "freejoint"):
                stack.append((c, name, np.zeros(3), np.array([1.0, 0, 0, 0]), sub))
    return bodies, joints, sites


def _compiler(model: _Node) -> _Compiler:
    degree, seq, auto = True, "xyz", True
    for c in model.children:
        if c.tag != "compiler":
            continue
        a = c.attrib
        if "coordinate" in a and a["coordinate"].strip() != "local":
            raise ParseError("coordinate='global' is not supported (MuJoCo 2.3.3 removed it)",
                             c.source, c.line)
        if "angle" in a:
            v = a["angle"].strip()
            if v not in ("degree", "radian"):
                raise ParseError(f"<compiler> angle must be degree or radian, got {v!r}",
                                 c.source, c.line)
            degree = v == "degree"
        if "eulerseq" in a:
            v = a["eulerseq"].strip()
            if len(v) != 3 or any(ch not in "xyzXYZ" for ch in v):
                raise ParseError(f"<compiler> eulerseq must be 3 letters of xyzXYZ, got {v!r}",
                                 c.source, c.line)
            seq = v
        if "autolimits" in a:
            v = a["autolimits"].strip().lower()
            if v not in ("true", "false"):
                raise ParseError(f"<compiler> autolimits must be true or false, got {v!r}",
                                 c.source, c.line)
            auto = v == "true"
    return _Compiler(degree, seq, auto)


def _build(model: _Node, source: str, notes: list[str]) -> Skeleton:
    """The skeleton of a parsed ``<mujoco>`` tree; warnings go to ``notes``."""
    if model.tag != "mujoco":
        raise ParseError(f"expected a <mujoco> root element, got <{model.tag}>", source,
                         model.line)
    comp = _compiler(model)
    classes = _read_defaults(model)
    ignored: list[tuple] = []
    worlds = [c for c in model.children if c.tag == "worldbody"]
    for c in model.children:
        if c.tag in _WARN_TAGS:
            ignored.append((c.tag, c.source, c.line))
        elif c.tag in _FAIL_TAGS:
            raise ParseError(_FAIL_TAGS[c.tag], c.source, c.line)
    world = _Node("worldbody", {}, worlds[0].line if worlds else model.line, source,
                  [c for w in worlds for c in w.children])
    bodies, mjoints, sites = _walk(world, classes, comp, ignored)
    if not bodies:
        raise ParseError("the model has no <body> under <worldbody>", source, world.line)

    out, maps = [], {}
    tops = [b for b in bodies if b.parent is None]
    if len(tops) > 1:
        out.append(Joint("world", None, (0.0, 0.0, 0.0), kind="fixed"))
        for b in tops:
            b.parent = "world"
    for b in bodies:
        try:
            joint, how = _manikin_joint(b)
        except SkeletonError as exc:  # pragma: no cover - checked while reading
            raise ParseError(str(exc), b.node.source, b.node.line) from None
        out.append(joint)
        maps[b.name] = how
    body_names = {j.name for j in out}
    end_sites, seen = [], set()
    for name, parent, pos, node in sites:
        if parent is None:
            if "world" not in body_names:
                continue  # a site on the world is not attached to the figure
            parent = "world"
        base, k = name, 1
        while name in body_names or name in seen:
            name = f"{base}_site" if k == 1 else f"{base}_site{k}"
            k += 1
        if name != base:
            notes.append(f"{node.source}:{node.line}: site {base!r} shares its name with a "
                         f"body or site; its end site is called {name!r}")
        seen.add(name)
        end_sites.append(EndSite(name, parent, tuple(pos)))
    if ignored:
        listed = ", ".join(f"<{t}> ({os.path.basename(s)}:{ln})" for t, s, ln in ignored[:10])
        more = f" and {len(ignored) - 10} more" if len(ignored) > 10 else ""
        notes.append(f"{source}: ignored {listed}{more}: manikin reads the body tree only")
    meta = {
        "format": "mjcf",
        "model": model.attrib.get("model", ""),
        "up": "Z",
        "mjcf_joints": [
            {"name": j.name, "body": j.body, "type": j.type, "axis": j.axis, "pos": j.pos,
             "ref": j.ref, "range": j.range, "qposadr": j.qposadr} for j in mjoints],
        "mjcf_body_map": maps,
        "mjcf_ignored": [f"<{t}> {s}:{ln}" for t, s, ln in ignored],
    }
    try:
        return Skeleton(tuple(out), tuple(end_sites), model.attrib.get("model", ""), meta)
    except SkeletonError as exc:
        raise ParseError(str(exc), source) from None


def _parse(text: str | bytes, source: str, notes: list[str],
           allow_external: bool = True) -> Skeleton:
    if len(text) > MAX_BYTES:
        raise ParseError(f"document is longer than the {MAX_BYTES} bytes manikin reads", source)
    counter = _Counter(allow_external)
    root = _parse_xml(text, source, counter)
    folder = os.path.dirname(os.path.realpath(source))
    _expand_includes(root, folder, counter, (os.path.realpath(source),))
    return _build(root, source, notes)


def parse_mjcf(text: str | bytes, source: str = "<string>") -> Skeleton:
    """The ``Skeleton`` of an MJCF document given as text (``<include>`` is resolved relative
    to ``source``'s folder when ``source`` is a file path)."""
    notes: list[str] = []
    sk = _parse(text, source, notes)
    for note in notes:
        warnings.warn(note, UserWarning, stacklevel=2)
    return sk


def load_mjcf(path, *, allow_external: bool = True) -> Skeleton:
    """Read an MJCF (MuJoCo XML) file as a ``Skeleton``: one joint per body, named after it,
    the rest pose being the model's reference configuration. See the module doc for the
    mapping; raises ``ParseError`` (file, line) for anything broken or unsupported and warns
    (``UserWarning``) about what it ignored. ``allow_external=False`` refuses ``<include>``
    (for files from strangers)."""
    path = os.fspath(path)
    notes: list[str] = []
    sk = _parse(_read_bytes(path, path, None), path, notes, allow_external)
    for note in notes:
        warnings.warn(note, UserWarning, stacklevel=2)
    return sk


# ---- MuJoCo qpos -> manikin pose ----------------------------------------------------------------
def _mjcf_joints(skeleton: Skeleton) -> list[dict]:
    js = skeleton.metadata.get("mjcf_joints") if isinstance(skeleton.metadata, dict) else None
    if js is None:
        raise ShapeError("the skeleton did not come from an MJCF file (no 'mjcf_joints' in its "
                         "metadata)")
    return js


def qpos_size(skeleton: Skeleton) -> int:
    """MuJoCo's ``nq`` for a skeleton read by ``load_mjcf``."""
    return sum(_QPOS_SIZE[j["type"]] for j in _mjcf_joints(skeleton))


def reference_qpos(skeleton: Skeleton) -> np.ndarray:
    """MuJoCo's ``qpos0`` ``(nq,)``: hinge/slide ``ref``, free joints at the body's pose."""
    q = np.zeros(qpos_size(skeleton))
    for j in _mjcf_joints(skeleton):
        a = j["qposadr"]
        if j["type"] in ("hinge", "slide"):
            q[a] = j["ref"]
        elif j["type"] == "ball":
            q[a] = 1.0
        else:
            i = skeleton.index(j["body"])
            q[a:a + 3] = skeleton.offsets[i]
            q[a + 3:a + 7] = skeleton.rest_rotations[i]
    return q


def pose_from_qpos(skeleton: Skeleton, qpos) -> Pose:
    """The manikin pose of MuJoCo joint values, exactly as ``mj_kinematics`` places the bodies.

    qpos: ``(..., nq)`` in MuJoCo's order (hinge/slide values, ball ``wxyz``, free ``xyz wxyz``;
        angles in radians whatever the file's compiler angle). Returns a ``Pose`` with
        ``rotations (..., J, 4)``, ``root_position (..., 3)`` and ``translations (..., J, 3)``
        (always set: anchors and slides move bodies), ready for ``forward_kinematics``.
    """
    js = _mjcf_joints(skeleton)
    nq = qpos_size(skeleton)
    q, rot, trans = joint_values(skeleton, qpos, nq, "qpos")
    for j in js:
        i = skeleton.index(j["body"])
        a = j["qposadr"]
        R, t = rot[..., i, :], trans[..., i, :]
        if j["type"] == "free":
            t[...] = q[..., a:a + 3]
            quat = q[..., a + 3:a + 7]
            R[...] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
            continue
        if j["type"] == "slide":
            t += quat_apply(R, np.asarray(j["axis"])) * (q[..., a, None] - j["ref"])
            continue
        pos = np.asarray(j["pos"], dtype=np.float64)
        anchor = t + quat_apply(R, pos)
        if j["type"] == "hinge":
            half = 0.5 * (q[..., a, None] - j["ref"])
            local = np.concatenate([np.cos(half), np.sin(half) * np.asarray(j["axis"])], -1)
        else:
            local = q[..., a:a + 4]
            norm = np.linalg.norm(local, axis=-1, keepdims=True)
            if np.any(norm < 1e-12):
                raise ShapeError(f"qpos: ball joint {j['name']!r} has a zero quaternion")
            local = local / norm
        R[...] = quat_multiply(R, local)
        t[...] = anchor - quat_apply(R, pos)
    return Pose(rot, trans[..., 0, :].copy(), trans)


# ---- export: a manikin figure as a MuJoCo model -------------------------------------------------
#: Y-up figures (H-Anim, BVH, glTF) are turned Z-up for MuJoCo by this rotation of the root:
#: x -> y, y -> z, z -> x (120° about (1, 1, 1)), so a figure facing +Z faces +X in MuJoCo, as
#: MuJoCo's own humanoid does. Skeletons that record ``metadata["up"] == "Z"`` are not turned.
Y_UP_TO_Z_UP = (0.5, 0.5, 0.5, 0.5)

#: Dempster's segment mass fractions as adapted by Winter (../shared/reference/anthropometry.md
#: §2a), keyed by the H-Anim segment each one covers: total arm 0.050 = upper arm 0.028 +
#: forearm 0.016 + hand 0.006; total leg 0.161 = thigh 0.100 + shank 0.0465 + foot 0.0145.
SEGMENT_MASS_FRACTIONS = {"head_neck": 0.081, "trunk": 0.497, "upper_arm": 0.028,
                          "forearm": 0.016, "hand": 0.006, "thigh": 0.100, "shank": 0.0465,
                          "foot": 0.0145}
#: body density (kg/m³) for figures that are not H-Anim humanoids (the dog, robots, BVH files)
DENSITY = 1000.0


def _mass_class(segment: str) -> str:
    s = segment.lower()
    side = s[:2] if s[:2] in ("l_", "r_") else ""
    s = s[len(side):]
    if s == "thigh":
        return side + "thigh"
    if s == "calf":
        return side + "shank"
    if s in ("talus", "navicular", "cuboid", "calcaneus", "metatarsal") or s.startswith(
            ("tarsal", "metatarsal_", "cuneiform")):
        return side + "foot"
    if s == "upperarm":
        return side + "upper_arm"
    if s == "forearm":
        return side + "forearm"
    if s.startswith(("carpal", "metacarpal", "trapezium", "trapezoid", "capitate", "hamate",
                     "scaphoid", "lunate", "triquetrum", "pisiform")):
        return side + "hand"
    if s == "skull" or (len(s) >= 2 and s[0] == "c" and s[1:].isdigit()) or s in (
            "jaw", "eyeball", "eyebrow", "eyelid"):
        return "head_neck"
    return "trunk"


@dataclass
class _ExportJoint:
    name: str
    type: str  # hinge, slide, ball, free
    axis: tuple = (0.0, 0.0, 1.0)
    range: tuple | None = None


def _export_layout(sk: Skeleton) -> list[list[_ExportJoint]]:
    """The MuJoCo joints of every skeleton joint, in MuJoCo's order."""
    from ..constraints import MODE_EULER, joint_modes

    modes, _ = joint_modes(sk)
    used: set[str] = set()

    def unique(name: str) -> str:
        base, k = name, 2
        while name in used:
            name = f"{base}_{k}"
            k += 1
        used.add(name)
        return name

    def rng(i: int, k: int, angular: bool = True):
        lo, hi = float(sk.lower[i, k]), float(sk.upper[i, k])
        if not (math.isfinite(lo) or math.isfinite(hi)):
            return None
        # one open side: MuJoCo needs both; an angle cannot usefully pass ±π there
        if angular:
            lo, hi = (lo if math.isfinite(lo) else -math.pi), (hi if math.isfinite(hi) else
                                                                math.pi)
        else:
            lo, hi = (lo if math.isfinite(lo) else -1e3), (hi if math.isfinite(hi) else 1e3)
        return (lo, hi) if lo < hi else None

    out = []
    for i, kind in enumerate(sk.kinds):
        name = sk.names[i]
        js: list[_ExportJoint] = []
        n = int(sk.n_axes[i])
        if kind == "free" and i == 0:
            js.append(_ExportJoint(unique(name), "free"))
        elif kind == "prismatic":
            js.append(_ExportJoint(unique(name), "slide", tuple(sk.axes[i, 0]), rng(i, 0, False)))
        elif kind != "fixed":
            if kind == "free":
                for k, c in enumerate("xyz"):
                    js.append(_ExportJoint(unique(f"{name}_t{c}"), "slide",
                                           tuple(np.eye(3)[k])))
            if modes[i] == MODE_EULER:
                letters = sk.joints[i].axes if isinstance(sk.joints[i].axes, str) else None
                for k in range(n):
                    label = name if n == 1 else f"{name}_{(letters or 'xyz')[k].lower()}"
                    js.append(_ExportJoint(unique(label), "hinge", tuple(sk.axes[i, k]),
                                           rng(i, k)))
            else:
                r = None
                lim = [sk.swing[i], -sk.twist_lower[i], sk.twist_upper[i]]
                finite = [abs(float(v)) for v in lim if math.isfinite(v)]
                if math.isfinite(sk.swing[i]):
                    # MuJoCo limits a ball's total rotation angle: allow swing plus twist
                    r = (0.0, min(math.pi, sum(finite)))
                js.append(_ExportJoint(unique(name), "ball", range=r))
        out.append(js)
    return out


def _up_quat(sk: Skeleton, up: str | None) -> np.ndarray:
    up = str(up or (sk.metadata.get("up", "Y") if isinstance(sk.metadata, dict) else "Y"))
    up = up.upper().lstrip("+")
    if up == "Z":
        return np.array([1.0, 0.0, 0.0, 0.0])
    if up != "Y":
        raise ShapeError(f"up: expected 'Y' or 'Z', got {up!r}")
    return np.array(Y_UP_TO_Z_UP)


def qpos_from_motion(skeleton: Skeleton, rotations, root_positions, translations=None, *,
                     up: str | None = None) -> np.ndarray:
    """MuJoCo ``qpos`` ``(..., nq)`` of poses, for the model ``format_mjcf(skeleton)`` writes.

    rotations ``(..., J, 4)``, root_positions ``(..., 3)``, translations ``(..., J, 3)`` or
    ``None``: as ``forward_kinematics`` takes them. Hinges get the joint's Euler angles about
    its axes (``constraints.coordinates_from_rotations``), balls the motion quaternion
    ``rest⁻¹ · rotation``, a free root its world position and rotation (turned Z-up like the
    model). A root that is not ``free`` stays at its offset in the model.
    """
    from ..constraints import coordinates_from_rotations
    from ..rotations.quaternion import quat_conjugate

    sk = skeleton
    layout = _export_layout(sk)
    rot = np.asarray(rotations, dtype=np.float64)
    J = len(sk.names)
    if rot.ndim < 2 or rot.shape[-2:] != (J, 4):
        raise ShapeError(f"rotations: expected (..., {J}, 4), got {rot.shape}")
    batch = rot.shape[:-2]
    rot = rot / np.linalg.norm(rot, axis=-1, keepdims=True)
    root = np.broadcast_to(np.asarray(root_positions, dtype=np.float64), (*batch, 3))
    coords = coordinates_from_rotations(sk, rot)
    up_q = _up_quat(sk, up)
    cols = []
    for i, js in enumerate(layout):
        rest_inv = quat_conjugate(sk.rest_rotations[i])
        k = 0
        for j in js:
            if j.type == "free":
                cols += [quat_apply(up_q, root), quat_multiply(up_q, rot[..., i, :])]
            elif j.type == "slide":
                t = (sk.offsets[i] if translations is None
                     else np.asarray(translations, dtype=np.float64)[..., i, :])
                local = quat_apply(rest_inv, t - sk.offsets[i])
                cols.append(np.sum(local * np.asarray(j.axis), axis=-1, keepdims=True))
            elif j.type == "hinge":
                cols.append(coords[..., i, k:k + 1])
                k += 1
            else:
                cols.append(quat_multiply(rest_inv, rot[..., i, :]))
    if not cols:
        return np.zeros((*batch, 0))
    return np.concatenate([np.broadcast_to(c, (*batch, c.shape[-1])) for c in cols], axis=-1)


def _num(v: float) -> str:
    v = float(v)
    if v == 0:
        return "0"
    return repr(v)


def _nums(values) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=np.float64).reshape(-1))


def _segment_geoms(sk: Skeleton, radius_scale: float) -> list[list[tuple]]:
    """Capsules ``(from, to, radius)`` per joint: to each child and end site; a sphere
    ``(point, None, radius)`` where a joint has no segment."""
    height = max(sk.height(), float(np.ptp(sk.rest_points(), axis=0).max()), 1e-3)
    r_min, r_max = 0.004 * height, 0.05 * height
    geoms: list[list[tuple]] = [[] for _ in sk.names]
    ends = [[sk.offsets[c] for c in np.flatnonzero(sk.parents == i)] for i in range(len(sk))]
    for e, p in enumerate(sk.end_site_parents):
        ends[int(p)].append(sk.end_site_offsets[e])
    for i, pts in enumerate(ends):
        for p in pts:
            length = float(np.linalg.norm(p))
            if length > 1e-4 * height:
                r = float(np.clip(radius_scale * length, r_min, r_max))
                geoms[i].append((np.zeros(3), np.asarray(p, dtype=np.float64), r))
        if not geoms[i]:
            geoms[i].append((np.zeros(3), None, 2 * r_min))
    return geoms


def _volume(g) -> float:
    a, b, r = g
    length = 0.0 if b is None else float(np.linalg.norm(b - a))
    return math.pi * r * r * length + 4.0 / 3.0 * math.pi * r ** 3


def _body_masses(sk: Skeleton, geoms, total_mass: float | None) -> np.ndarray:
    volumes = np.array([sum(_volume(g) for g in gs) for gs in geoms])
    segments = sk.metadata.get("segments") if isinstance(sk.metadata, dict) else None
    if not isinstance(segments, dict) or not segments:
        masses = volumes * DENSITY
        if total_mass is not None:
            masses *= total_mass / masses.sum()
        return masses
    if total_mass is None:
        stature = float(sk.metadata.get("stature", sk.height()))
        total_mass = 70.0 * (stature / 1.75) ** 3
    classes = [_mass_class(str(segments.get(n, n))) for n in sk.names]
    masses = np.zeros(len(sk.names))
    present = set(classes)
    for cls in present:
        idx = [i for i, c in enumerate(classes) if c == cls]
        base = cls[2:] if cls[:2] in ("l_", "r_") else cls
        share = SEGMENT_MASS_FRACTIONS[base] * total_mass
        masses[idx] = share * volumes[idx] / volumes[idx].sum()
    # a class the figure lacks (a LOA1 figure has no separate hands) goes to the parent classes
    return masses * (total_mass / masses.sum())


def format_mjcf(obj, *, mass: float | None = None, up: str | None = None,
                keyframes: bool = True, radius_scale: float = 0.12) -> str:
    """An MJCF document of a ``Skeleton`` or a ``Motion``'s figure (see ``save_mjcf``)."""
    from xml.sax.saxutils import quoteattr

    from ..motion import Motion
    from .formats import to_motion

    motion = to_motion(obj) if not isinstance(obj, Skeleton) else None
    sk = obj if isinstance(obj, Skeleton) else motion.skeleton
    if not (mass is None or (isinstance(mass, (int, float)) and mass > 0 and math.isfinite(mass))):
        raise ShapeError(f"mass: expected a positive number of kilograms, got {mass!r}")
    layout = _export_layout(sk)
    geoms = _segment_geoms(sk, radius_scale)
    masses = _body_masses(sk, geoms, mass)
    up_q = _up_quat(sk, up)
    skip_world = (sk.names[0] == "world" and sk.kinds[0] == "fixed"
                  and not np.any(sk.offsets[0]) and np.allclose(sk.rest_rotations[0],
                                                               [1, 0, 0, 0]))
    if "world" in sk.names[1 if skip_world else 0:]:
        raise ShapeError("a joint named 'world' cannot be written: MuJoCo reserves the name "
                         "for its world body")
    q = quoteattr
    lines = [f"<mujoco model={q(sk.name or 'manikin')}>",
             "  <!-- written by manikin: one body per joint, capsule geoms per segment -->",
             '  <compiler angle="radian" autolimits="true"/>',
             '  <option timestep="0.002"/>',
             "  <default>",
             '    <joint damping="0.5" armature="0.01"/>',
             '    <geom contype="1" conaffinity="0" condim="3" friction="1 0.1 0.01"/>',
             "  </default>",
             "  <worldbody>"]
    rest_world = quat_apply(up_q, sk.rest_points())
    floor = float(rest_world[:, 2].min()) - min(g[2] for gs in geoms for g in gs)
    lines.append(f'    <geom name="floor" type="plane" size="0 0 0.05" pos="0 0 {_num(floor)}" '
                 'contype="1" conaffinity="1"/>')
    sites_of: dict[int, list[int]] = {}
    for e, p in enumerate(sk.end_site_parents):
        sites_of.setdefault(int(p), []).append(e)
    depth_of = {}
    open_stack: list[int] = []
    for i in range(len(sk.names)):
        parent = int(sk.parents[i])
        while open_stack and open_stack[-1] != parent:
            open_stack.pop()
            lines.append("  " * (len(open_stack) + 2) + "</body>")
        if i == 0 and skip_world:
            open_stack.append(0)
            depth_of[0] = 0
            continue
        ind = "  " * (len(open_stack) + 2)
        pos, quat = sk.offsets[i], sk.rest_rotations[i]
        if parent < 0 or (parent == 0 and skip_world):
            pos, quat = quat_apply(up_q, pos), quat_multiply(up_q, quat)
        lines.append(f'{ind}<body name={q(sk.names[i])} pos="{_nums(pos)}" '
                     f'quat="{_nums(quat)}">')
        for j in layout[i]:
            if j.type == "free":
                lines.append(f"{ind}  <freejoint name={q(j.name)}/>")
                continue
            attrs = f'name={q(j.name)} type="{j.type}"'
            if j.type != "ball":
                attrs += f' axis="{_nums(j.axis)}"'
            if j.range is not None:
                attrs += f' range="{_nums(j.range)}"'
            lines.append(f"{ind}  <joint {attrs}/>")
        body_volume = sum(_volume(g) for g in geoms[i])
        for a, b, r in geoms[i]:
            m = masses[i] * _volume((a, b, r)) / body_volume
            if b is None:
                lines.append(f'{ind}  <geom type="sphere" size="{_num(r)}" mass="{_num(m)}"/>')
            else:
                lines.append(f'{ind}  <geom type="capsule" fromto="{_nums(np.concatenate([a, b]))}"'
                             f' size="{_num(r)}" mass="{_num(m)}"/>')
        for e in sites_of.get(i, []):
            lines.append(f'{ind}  <site name={q(sk.end_site_names[e])} '
                         f'pos="{_nums(sk.end_site_offsets[e])}"/>')
        open_stack.append(i)
    while open_stack:
        i = open_stack.pop()
        if not (i == 0 and skip_world):
            lines.append("  " * (len(open_stack) + 2) + "</body>")
    lines.append("  </worldbody>")
    if keyframes and isinstance(motion, Motion):
        qpos = qpos_from_motion(sk, motion.rotations, motion.root_positions,
                                motion.translations, up=up)
        if qpos.shape[-1]:
            lines.append("  <keyframe>")
            for t, row in enumerate(qpos):
                lines.append(f'    <key name="frame{t}" time="{_num(t * motion.frame_time)}" '
                             f'qpos="{_nums(row)}"/>')
            lines.append("  </keyframe>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def save_mjcf(obj, path, *, mass: float | None = None, up: str | None = None,
              keyframes: bool = True, radius_scale: float = 0.12) -> None:
    """Write a figure (a ``Skeleton``, or a ``Motion``/``Clip`` with its frames as
    ``<keyframe>`` keys) as an MJCF model MuJoCo loads and simulates (atomically).

    One body per joint, named after it (pos = offset, quat = rest rotation); joints by kind:
    hinge → ``hinge``; universal and Euler-box ball → one ``hinge`` per axis (``<name>_x`` ...)
    in the joint's intrinsic order with its ranges; other balls → ``ball`` (a cone limit
    becomes MuJoCo's total-angle range, swing + twist); prismatic → ``slide``; the free root →
    ``<freejoint>``; another free joint → three slides and its rotation joints. One-sided
    limits get ±π on the open side. Geoms: a capsule from each joint to each child and end
    site (radius ``radius_scale`` × length, clipped to 0.4–5 % of the figure's size), a small
    sphere where a joint has none; masses from Dempster's segment fractions (Winter) of
    ``mass`` (default 70 kg × (stature / 1.75 m)³) for H-Anim humanoids, else from a density of
    1000 kg/m³ (scaled to ``mass`` when given). Self-collisions are off; a floor plane sits
    under the rest pose. Y-up figures are turned Z-up (``Y_UP_TO_Z_UP``) unless ``up="Z"``.
    Frames as keys: ``qpos_from_motion``.
    """
    from .._files import atomic_write_text

    atomic_write_text(path, format_mjcf(obj, mass=mass, up=up, keyframes=keyframes,
                                        radius_scale=radius_scale))


def save_qpos(obj, path, *, up: str | None = None) -> None:
    """Write a motion's frames as MuJoCo ``qpos`` rows ``(T, nq)`` (``.npy``, float64) in the
    joint order of the model ``save_mjcf`` writes for the same figure."""
    import io as _io

    from .._files import atomic_write_bytes
    from .formats import to_motion

    m = to_motion(obj)
    qpos = qpos_from_motion(m.skeleton, m.rotations, m.root_positions, m.translations, up=up)
    buf = _io.BytesIO()
    np.save(buf, qpos)
    atomic_write_bytes(path, buf.getvalue())
