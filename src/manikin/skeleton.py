"""The immutable description of an articulated figure: joints, hierarchy, rest pose, limits.

A ``Skeleton`` is built from ``Joint`` descriptions (any order; it sorts them parents-first) and
stores flat read-only arrays that the compiled kernels use directly. Poses live apart from it in
``Pose`` (one) and ``Motion`` (a clip).

Joint coordinates are relative to the rest pose: a joint's local rotation is
``rest_rotation * motion`` where ``motion`` is what its degrees of freedom describe, so limits are
ranges about the rest pose.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np

from .errors import SkeletonError, UnknownJointError

T = TypeVar("T")

#: Rotational / translational degrees of freedom of each kind of joint.
JOINT_KINDS: dict[str, int] = {
    "fixed": 0,  # no motion
    "hinge": 1,  # rotation about one axis
    "universal": 2,  # rotation about two axes (intrinsic order ``axes``)
    "ball": 3,  # any rotation; limits as an Euler box in ``axes`` order or a swing cone + twist
    "free": 6,  # ball + translation (a root, or a BVH joint with position channels)
    "prismatic": 1,  # translation along one axis
}

_AXIS_VECTORS = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_DEFAULT_ORDER = {"hinge": "X", "universal": "XZ", "ball": "XYZ", "free": "XYZ", "prismatic": "X",
                  "fixed": ""}


@dataclass(frozen=True)
class Joint:
    """One joint: its name, its parent's name (``None`` for the root) and how it moves.

    offset: ``(3,)`` rest translation of the joint in its parent's frame (metres or file units).
    kind: one of ``JOINT_KINDS``.
    axes: for ``hinge``/``prismatic`` a letter ``"X"``/``"Y"``/``"Z"`` or a ``(3,)`` vector; for
        ``universal``/``ball``/``free`` a string of distinct axis letters giving the intrinsic
        order of the per-axis angles (``"ZXY"`` means ``R = Rz Rx Ry``, as BVH channels).
    lower, upper: per-axis limits (radians; metres for ``prismatic``), one per rotational axis;
        ``None`` for no limit. ``-inf``/``inf`` entries leave one side open.
    swing: half-angle (radians) of the swing cone of a ``ball`` joint about ``twist_axis``.
    twist: ``(min, max)`` twist range (radians) of a ``ball`` joint about ``twist_axis``.
    twist_axis: ``(3,)`` the bone direction for swing-twist limits; default: the direction of the
        first child's offset, else +Y.
    rest: ``(4,)`` wxyz rest rotation (local rotation in the rest pose); default identity.
    """

    name: str
    parent: str | None
    offset: Sequence[float] = (0.0, 0.0, 0.0)
    kind: str = "ball"
    axes: str | Sequence[float] | None = None
    lower: Sequence[float] | None = None
    upper: Sequence[float] | None = None
    swing: float | None = None
    twist: tuple[float, float] | None = None
    twist_axis: Sequence[float] | None = None
    rest: Sequence[float] = (1.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class EndSite:
    """A point fixed to a joint (BVH End Site, H-Anim Site): ``offset`` in the joint's frame."""

    name: str
    parent: str
    offset: Sequence[float] = (0.0, 0.0, 0.0)


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _vector(value, where: str, n: int = 3) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise SkeletonError(f"{where}: expected {n} numbers, got {value!r}") from None
    if a.shape != (n,):
        raise SkeletonError(f"{where}: expected {n} numbers, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise SkeletonError(f"{where}: values must be finite, got {a.tolist()}")
    return a


@dataclass(frozen=True, eq=False)
class Pose:
    """One pose of a skeleton.

    rotations: ``(J, 4)`` local wxyz rotations (the full local rotation, rest included).
    root_position: ``(3,)`` world position of the root joint.
    translations: ``(J, 3)`` local translations replacing the offsets (prismatic and free
        joints), or ``None`` to use the skeleton's offsets.
    """

    rotations: np.ndarray
    root_position: np.ndarray
    translations: np.ndarray | None = None

    def copy(self) -> Pose:
        t = None if self.translations is None else self.translations.copy()
        return Pose(self.rotations.copy(), self.root_position.copy(), t)


@dataclass(frozen=True, eq=False)
class Skeleton:
    """An immutable articulated figure. Build it from ``Joint`` objects (``Skeleton(joints)``).

    Arrays (read-only, joints parents-first, index 0 the root):
      ``names`` (J names), ``parents (J,)`` (−1 for the root), ``offsets (J, 3)``,
      ``kinds`` (J strings), ``rest_rotations (J, 4)``, ``axes (J, 3, 3)`` (row k = axis of
      rotational DOF k), ``n_axes (J,)``, ``lower``/``upper (J, 3)`` (±inf where open),
      ``swing (J,)`` (inf where none), ``twist_lower``/``twist_upper (J,)``,
      ``twist_axes (J, 3)``; end sites in ``end_site_names``, ``end_site_parents``,
      ``end_site_offsets``.
    """

    joints: tuple[Joint, ...]
    end_sites: tuple[EndSite, ...] = ()
    name: str = ""
    metadata: dict = field(default_factory=dict, compare=False)
    # the arrays, built from the joints by ``__post_init__`` (not arguments; read-only)
    names: tuple[str, ...] = field(init=False, repr=False)
    parents: np.ndarray = field(init=False, repr=False)
    offsets: np.ndarray = field(init=False, repr=False)
    kinds: tuple[str, ...] = field(init=False, repr=False)
    rest_rotations: np.ndarray = field(init=False, repr=False)
    axes: np.ndarray = field(init=False, repr=False)
    n_axes: np.ndarray = field(init=False, repr=False)
    lower: np.ndarray = field(init=False, repr=False)
    upper: np.ndarray = field(init=False, repr=False)
    swing: np.ndarray = field(init=False, repr=False)
    twist_lower: np.ndarray = field(init=False, repr=False)
    twist_upper: np.ndarray = field(init=False, repr=False)
    twist_axes: np.ndarray = field(init=False, repr=False)
    dof: int = field(init=False, repr=False)
    end_site_names: tuple[str, ...] = field(init=False, repr=False)
    end_site_parents: np.ndarray = field(init=False, repr=False)
    end_site_offsets: np.ndarray = field(init=False, repr=False)
    _index: dict = field(init=False, repr=False)
    #: derived data, through ``cached`` only (see there)
    _cache: dict = field(init=False, repr=False)

    def __post_init__(self):
        joints = tuple(self.joints)
        if not joints:
            raise SkeletonError("a skeleton needs at least one joint")
        for j in joints:
            if not isinstance(j, Joint):
                raise SkeletonError(f"expected Joint objects, got {type(j).__name__}")
        ordered = _topological(joints)
        object.__setattr__(self, "joints", ordered)
        object.__setattr__(self, "end_sites", tuple(self.end_sites))
        _build_arrays(self)
        object.__setattr__(self, "_cache", {})

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_cache"] = {}  # derived data is rebuilt where it is needed, never pickled
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    # ---- names and indices -------------------------------------------------------------
    def index(self, name: str) -> int:
        """Index of joint ``name``; ``UnknownJointError`` lists the valid names otherwise."""
        try:
            return self._index[name]
        except KeyError:
            raise UnknownJointError(name, self.names) from None

    def indices(self, names: Iterable[str]) -> np.ndarray:
        return np.array([self.index(n) for n in names], dtype=np.int64)

    def joint(self, name: str) -> Joint:
        return self.joints[self.index(name)]

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    @property
    def n_joints(self) -> int:
        return len(self.names)

    @property
    def root(self) -> str:
        return self.names[0]

    def children(self, name: str) -> tuple[str, ...]:
        i = self.index(name)
        return tuple(self.names[k] for k in np.flatnonzero(self.parents == i))

    def chain(self, base: str, tip: str) -> tuple[str, ...]:
        """Joint names from ``base`` down to ``tip`` (both included); error if not an ancestor."""
        b, t = self.index(base), self.index(tip)
        path = [t]
        while path[-1] != b:
            p = int(self.parents[path[-1]])
            if p < 0:
                raise SkeletonError(f"{base!r} is not an ancestor of {tip!r}")
            path.append(p)
        return tuple(self.names[i] for i in reversed(path))

    def dof_names(self) -> list[str]:
        """One label per degree of freedom, e.g. ``l_elbow.X`` or ``humanoid_root.tx``."""
        out = []
        for j in self.joints:
            if j.kind in ("free",):
                out += [f"{j.name}.t{c}" for c in "xyz"]
            if j.kind == "prismatic":
                out.append(f"{j.name}.t")
            elif j.kind != "fixed":
                n = JOINT_KINDS[j.kind] - (3 if j.kind == "free" else 0)
                spec = _DEFAULT_ORDER[j.kind] if j.axes is None else j.axes
                letters = spec if isinstance(spec, str) else None
                out += [f"{j.name}.{letters[k] if letters else k}" for k in range(n)]
        return out

    # ---- poses -------------------------------------------------------------------------
    def rest_pose(self) -> Pose:
        """The rest pose: rest rotations, the root at its offset, no extra translations."""
        return Pose(self.rest_rotations.copy(), self.offsets[0].copy(), None)

    def rest_positions(self) -> np.ndarray:
        """World positions ``(J, 3)`` of the joints in the rest pose."""
        from .kinematics import forward_kinematics

        pose = self.rest_pose()
        return forward_kinematics(self, pose.rotations, pose.root_position)[1]

    def rest_points(self) -> np.ndarray:
        """World positions ``(J + E, 3)`` of the joints, then the end sites, in the rest pose."""
        from .kinematics import end_site_positions, forward_kinematics

        pose = self.rest_pose()
        wr, wp = forward_kinematics(self, pose.rotations, pose.root_position)
        if self.end_site_names:
            return np.concatenate([wp, end_site_positions(self, wr, wp)])
        return wp

    def height(self) -> float:
        """Vertical (+Y) extent of the rest pose, joints and end sites included (computed once:
        the skeleton is immutable)."""
        def build():
            pts = self.rest_points()
            return float(pts[:, 1].max() - pts[:, 1].min())

        return cached(self, "skeleton.height", build)

    def scaled(self, factor: float) -> Skeleton:
        """The same figure with every offset (and prismatic limit) multiplied by ``factor``."""
        from dataclasses import replace

        if not (factor > 0 and math.isfinite(factor)):
            raise SkeletonError(f"scale factor must be positive and finite, got {factor}")
        joints = []
        for j in self.joints:
            kw = {"offset": tuple(np.asarray(j.offset, float) * factor)}
            if j.kind == "prismatic":
                if j.lower is not None:
                    kw["lower"] = tuple(np.asarray(j.lower, float) * factor)
                if j.upper is not None:
                    kw["upper"] = tuple(np.asarray(j.upper, float) * factor)
            joints.append(replace(j, **kw))
        sites = [replace(s, offset=tuple(np.asarray(s.offset, float) * factor))
                 for s in self.end_sites]
        return Skeleton(tuple(joints), tuple(sites), self.name, dict(self.metadata))

    def __repr__(self) -> str:
        return f"Skeleton({self.name!r}, joints={len(self.names)}, dof={self.dof})"


def cached(skeleton: Skeleton, key: str, build: Callable[[], T]) -> T:
    """``build()``, computed once per skeleton and kept with it: the one way to attach derived
    data (joint modes, heights, IK problems...) to a ``Skeleton``.

    Rules: a ``Skeleton`` is immutable, so nothing cached from it can go stale and there is no
    invalidation; the data lives and dies with the skeleton (no global table, no ``id()`` keys);
    a new skeleton (``scaled``, ``dataclasses.replace``, a reload) starts empty, and a pickled
    one travels without it. ``key`` names the owner and the thing (``"module.what"``, plus the
    parameters it depends on); the value is shared by every caller, so it must be immutable
    (tuples, read-only arrays). ``build`` must be pure: two threads may both run it once.
    """
    cache = skeleton._cache
    try:
        return cache[key]
    except KeyError:
        value = cache[key] = build()
        return value


def _topological(joints: tuple[Joint, ...]) -> tuple[Joint, ...]:
    by_name: dict[str, Joint] = {}
    for j in joints:
        if not isinstance(j.name, str) or not j.name:
            raise SkeletonError(f"joint names must be non-empty strings, got {j.name!r}")
        if j.name in by_name:
            raise SkeletonError(f"duplicate joint name {j.name!r}")
        by_name[j.name] = j
    roots = [j.name for j in joints if j.parent is None]
    if len(roots) != 1:
        if not roots:
            raise SkeletonError(
                "no root joint (every joint has a parent): the hierarchy has a cycle")
        raise SkeletonError(f"expected exactly one root joint, got {len(roots)}: {roots}")
    for j in joints:
        if j.parent is not None and j.parent not in by_name:
            raise UnknownJointError(j.parent, list(by_name), what=f"parent of joint {j.name!r}:")
    children: dict[str, list[str]] = {n: [] for n in by_name}
    for j in joints:
        if j.parent is not None:
            children[j.parent].append(j.name)
    order: list[str] = []
    stack = [roots[0]]
    while stack:  # depth-first, children in the order given
        n = stack.pop()
        order.append(n)
        stack.extend(reversed(children[n]))
    if len(order) != len(joints):
        lost = [n for n in by_name if n not in set(order)]
        raise SkeletonError(f"the hierarchy has a cycle through joints {lost}")
    return tuple(by_name[n] for n in order)


def _axes_of(j: Joint) -> tuple[np.ndarray, str | None]:
    """Rotation / translation axes ``(k, 3)`` of a joint and its letters (if given as letters)."""
    kind = j.kind
    spec = _DEFAULT_ORDER[kind] if j.axes is None else j.axes
    n = JOINT_KINDS[kind] - (3 if kind == "free" else 0)
    if isinstance(spec, str):
        letters = spec.upper()
        if len(letters) != n or any(c not in _AXIS_VECTORS for c in letters) or (
            len(set(letters)) != len(letters)
        ):
            raise SkeletonError(
                f"joint {j.name!r} ({kind}): axes must be {n} distinct letters of X, Y, Z, "
                f"got {spec!r}"
            )
        return np.array([_AXIS_VECTORS[c] for c in letters]).reshape(n, 3), letters
    if kind not in ("hinge", "prismatic"):
        raise SkeletonError(
            f"joint {j.name!r} ({kind}): axes must be a string of axis letters such as 'ZXY'"
        )
    v = _vector(spec, f"joint {j.name!r} axis")
    norm = np.linalg.norm(v)
    if norm < 1e-12:
        raise SkeletonError(f"joint {j.name!r}: axis must be non-zero, got {v.tolist()}")
    return (v / norm)[None, :], None


def _build_arrays(sk: Skeleton) -> None:
    joints = sk.joints
    J = len(joints)
    names = tuple(j.name for j in joints)
    index = {n: i for i, n in enumerate(names)}
    parents = np.array([-1 if j.parent is None else index[j.parent] for j in joints], np.int64)
    offsets = np.zeros((J, 3))
    rest = np.zeros((J, 4))
    axes = np.zeros((J, 3, 3))
    n_axes = np.zeros(J, np.int64)
    lower = np.full((J, 3), -np.inf)
    upper = np.full((J, 3), np.inf)
    swing = np.full(J, np.inf)
    tw_lo = np.full(J, -np.inf)
    tw_hi = np.full(J, np.inf)
    tw_axes = np.zeros((J, 3))
    dof = 0
    for i, j in enumerate(joints):
        if j.kind not in JOINT_KINDS:
            raise SkeletonError(
                f"joint {j.name!r}: unknown kind {j.kind!r}; valid kinds: {', '.join(JOINT_KINDS)}"
            )
        offsets[i] = _vector(j.offset, f"joint {j.name!r} offset")
        r = _vector(j.rest, f"joint {j.name!r} rest rotation", 4)
        nr = np.linalg.norm(r)
        if abs(nr - 1.0) > 1e-6:
            raise SkeletonError(f"joint {j.name!r}: rest rotation must be a unit quaternion, "
                                f"got norm {nr}")
        rest[i] = r / nr
        dof += JOINT_KINDS[j.kind]
        if j.kind != "fixed":
            ax, _ = _axes_of(j)
            k = ax.shape[0]
            axes[i, :k] = ax
            n_axes[i] = k
            for side, arr in (("lower", lower), ("upper", upper)):
                val = getattr(j, side)
                if val is None:
                    continue
                v = np.asarray(val, dtype=np.float64).reshape(-1)
                if v.shape != (k,) or np.any(np.isnan(v)):
                    raise SkeletonError(
                        f"joint {j.name!r}: {side} must be {k} numbers (one per axis), got {val!r}"
                    )
                arr[i, :k] = v
            bad = np.flatnonzero(lower[i, :k] > upper[i, :k])
            if bad.size:
                a = int(bad[0])
                raise SkeletonError(
                    f"joint {j.name!r}: lower limit {lower[i, a]} > upper limit {upper[i, a]} "
                    f"on axis {a}"
                )
        elif j.lower is not None or j.upper is not None:
            raise SkeletonError(f"joint {j.name!r}: a fixed joint cannot have limits")
        if j.swing is not None or j.twist is not None:
            if j.kind not in ("ball", "free"):
                raise SkeletonError(f"joint {j.name!r}: swing/twist limits need a ball joint, "
                                    f"not {j.kind!r}")
            if j.swing is not None:
                if not (0 <= j.swing <= math.pi):
                    raise SkeletonError(f"joint {j.name!r}: swing must be in [0, pi], "
                                        f"got {j.swing}")
                swing[i] = j.swing
            if j.twist is not None:
                lo, hi = (float(x) for x in j.twist)
                if lo > hi:
                    raise SkeletonError(f"joint {j.name!r}: twist min {lo} > max {hi}")
                tw_lo[i], tw_hi[i] = lo, hi
    # twist axes: explicit, else direction to the first child, else +Y
    for i, j in enumerate(joints):
        if j.twist_axis is not None:
            v = _vector(j.twist_axis, f"joint {j.name!r} twist_axis")
        else:
            kids = np.flatnonzero(parents == i)
            v = offsets[kids[0]] if kids.size else np.zeros(3)
            if np.linalg.norm(v) < 1e-12:
                v = np.array([0.0, 1.0, 0.0])
        n = np.linalg.norm(v)
        if n < 1e-12:
            raise SkeletonError(f"joint {j.name!r}: twist_axis must be non-zero")
        tw_axes[i] = v / n

    es = sk.end_sites
    es_names = tuple(s.name for s in es)
    if len(set(es_names)) != len(es_names):
        raise SkeletonError("duplicate end-site names")
    clash = sorted(set(es_names) & set(names))
    if clash:
        raise SkeletonError(f"end site {clash[0]!r} has the name of a joint: names must be "
                            "unique across joints and end sites")
    es_par = []
    for s in es:
        if s.parent not in index:
            raise UnknownJointError(s.parent, names, what=f"parent of end site {s.name!r}:")
        es_par.append(index[s.parent])
    es_off = np.array([_vector(s.offset, f"end site {s.name!r} offset") for s in es]).reshape(-1, 3)

    set_ = object.__setattr__
    set_(sk, "names", names)
    set_(sk, "_index", index)
    set_(sk, "parents", _readonly(parents))
    set_(sk, "offsets", _readonly(offsets))
    set_(sk, "kinds", tuple(j.kind for j in joints))
    set_(sk, "rest_rotations", _readonly(rest))
    set_(sk, "axes", _readonly(axes))
    set_(sk, "n_axes", _readonly(n_axes))
    set_(sk, "lower", _readonly(lower))
    set_(sk, "upper", _readonly(upper))
    set_(sk, "swing", _readonly(swing))
    set_(sk, "twist_lower", _readonly(tw_lo))
    set_(sk, "twist_upper", _readonly(tw_hi))
    set_(sk, "twist_axes", _readonly(tw_axes))
    set_(sk, "dof", int(dof))
    set_(sk, "end_site_names", es_names)
    set_(sk, "end_site_parents", _readonly(np.array(es_par, np.int64)))
    set_(sk, "end_site_offsets", _readonly(es_off))
