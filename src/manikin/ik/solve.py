"""``solve_ik``: one function in front of the six solvers."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from ..errors import ManikinError, ShapeError
from ..skeleton import Pose, cached
from ._attempts import CODES as _CODES
from ._attempts import solve_packed
from ._state import (
    output_size,
    pack_problem,
    signature,
    target_layout,
    target_values,
    unpack_output,
)
from .chain import get_chain
from .fabrik import NO_TREE as _NO_TREE
from .fabrik import pack_tree
from .result import IKResult, PackedResult
from .targets import Target, TargetError, as_target

METHODS = ("dls", "jacobian_transpose", "ccd", "vector", "fabrik", "natural")
_POLE_METHODS = ("dls", "natural")


def _solver(method: str):
    if method == "dls":
        from . import dls as mod
    elif method == "jacobian_transpose":
        from . import jacobian_transpose as mod
    elif method == "ccd":
        from . import ccd as mod
    elif method == "vector":
        from . import vector as mod
    elif method == "fabrik":
        from . import fabrik as mod
    elif method == "natural":
        from . import natural as mod
    else:
        raise ManikinError(f"unknown IK method {method!r}; valid methods: {', '.join(METHODS)}")
    return mod


def _number(value, name: str, positive: bool = True) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ManikinError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(v) or (positive and v <= 0):
        raise ManikinError(f"{name}: expected a finite number > 0, got {value!r}")
    return v


def _pose_arrays(skeleton, pose):
    """Float64 copies of the pose's arrays (finiteness is checked by the kernel)."""
    J = len(skeleton.names)
    try:
        Q = np.array(pose.rotations, dtype=np.float64)
        root = np.array(pose.root_position, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError("pose: rotations and root_position must be numeric arrays") from None
    if Q.shape != (J, 4):
        raise ShapeError(f"pose.rotations: expected ({J}, 4), got {Q.shape}")
    if root.shape != (3,):
        raise ShapeError(f"pose.root_position: expected (3,), got {root.shape}")
    if pose.translations is None:
        return Q, root, skeleton.offsets, None
    try:
        trans = np.array(pose.translations, dtype=np.float64)
    except (TypeError, ValueError):
        raise ShapeError("pose.translations: expected a numeric array") from None
    if trans.shape != (J, 3):
        raise ShapeError(f"pose.translations: expected ({J}, 3), got {trans.shape}")
    off = trans.view()
    off.setflags(write=False)  # the kernels see read-only offsets either way (one compile)
    return Q, root, off, trans


def _target_arrays(chain, targets: list[Target]):
    """``(tf, ti)``: the targets packed for ``_state.unpack_targets``."""
    return (target_values(targets, len(targets)),
            target_layout(chain, tuple(map(signature, targets))))


def default_method(skeleton) -> str:
    """``"natural"`` on H-Anim humanoids, else ``"dls"``: what ``solve_ik`` uses by default."""
    def pick():
        from .natural import applies

        return "natural" if applies(skeleton) else "dls"

    return cached(skeleton, "ik.solve.default_method", pick)


def solve_ik(skeleton, pose, targets, method: str | None = None, tolerance: float = 1e-4,
             orientation_tolerance: float | None = None, max_iterations: int | None = None,
             step: float | None = None, sensitivity: float | None = None, restarts: int = 0,
             nudges: int | None = None, seed=0, base: str | None = None, frozen=(),
             max_chain_length: int | None = None, move_root=False,
             pin_feet: bool | None = None, posture=None, balance: bool = False,
             soft_reach: float | None = None) -> IKResult:
    """Pose ``skeleton`` so that its effectors reach ``targets``, starting from ``pose``.

    targets: ``{name: Target(position=..., orientation=..., weight=...)}``; a name is a joint or
        an end site; a bare ``(3,)`` value is a position target.
    method: ``"natural"`` (the pose a person would take: ``ik/natural.py``; the default on
        H-Anim humanoids), ``"dls"`` (damped least squares, the fast default elsewhere),
        ``"jacobian_transpose"``, ``"ccd"``, ``"vector"`` (the paper's simple method) or
        ``"fabrik"``.
    tolerance: position tolerance in the figure's units (default 1e-4).
    orientation_tolerance: radians (default: ``tolerance``).
    max_iterations: per attempt (default per method: natural 40, dls 30, jacobian_transpose
        2000, ccd and vector 1000, fabrik 300).
    step: the largest change of any DOF in one iteration (radians; chain lengths for a root
        translation). sensitivity: scales each method's own step (1 = the full step).
    nudges: when an attempt stalls short of the targets (a saddle such as a straight arm, a
        joint pinned on a limit), continue from the best pose so far moved by up to 0.25 rad per
        DOF, this many times (seeded by ``seed``); default 0 for dls (it escapes saddles with
        CCD sweeps inside its loop), 3 for the other methods.
    restarts: when still not converged, retry this many times from random poses inside the limits
        (seeded by ``seed``), keeping the best result. (``"natural"``: when it stops short of
        the targets, ``"dls"`` continues from its pose with these ``nudges`` and ``restarts``.)
    base: the chains stop at this joint (it still rotates; everything above it is held).
    frozen: joint names held still (a joint mask). max_chain_length: moving joints per effector.
    move_root: ``False`` (a free root stays put), ``"rotation"`` or ``True`` (the root also
        translates).
    pin_feet: ``"natural"`` only: hold the feet that have no target where they stand (default:
        when the root moves), so a drag of the upper body bends the legs and leans instead of
        lifting the feet.
    posture: ``"natural"`` only: the pose the joints that no task needs drift back to, in the
        null space of the tasks: ``"start"`` (default: the given pose, the least change, what a
        drag wants), ``"prior"`` (the mean pose of real captures, for poses rebuilt from a few
        points) or a number in [0, 1] between them.
    balance: ``"natural"`` with ``move_root=True`` only: keep the centre of mass (Dempster's
        segment masses) over the support polygon of the feet (``ik/balance.py``).
    soft_reach: ``"natural"`` with a fixed root only: softness of an arm's or leg's reach near
        full extension, a share of its length (default ``natural.SOFT_REACH``, 0.06; 0: off).
        A target within that share of full extension is aimed at short of it (soft IK), so a
        drag across the edge of the reach leans the body smoothly instead of snapping; such a
        target is then missed by up to a few mm and reported ``converged=False``.

    Every joint the solver moves stays inside its limits at every iteration. The input pose is
    never changed. An unreachable target gives the closest pose the solver reaches toward it,
    with ``converged=False``.
    """
    # fast path: the same skeleton, effectors and options as an earlier call (a drag, a
    # benchmark, a fitting loop): everything but the pose and the target values was checked
    # and packed then (``_Prepared``)
    if (type(targets) is dict and type(pose) is Pose and not balance and soft_reach is None
            and (seed is None or type(seed) is int)):
        try:
            key = (tuple(targets), method, tolerance, orientation_tolerance, max_iterations, step,
                   sensitivity, restarts, nudges, seed, base, frozen, max_chain_length,
                   move_root, type(max_iterations), type(restarts), type(nudges),
                   type(move_root))
            prep = skeleton._cache["ik.solve.prepared"].get(key)
        except TypeError:  # an unhashable option (a list of frozen joints): no fast path
            key = prep = None
        except (KeyError, AttributeError):  # nothing prepared yet, or not a Skeleton
            prep = None
        if prep is not None:
            result = prep.solve(pose, targets)
            if result is not None:
                return result
    else:
        key = None
    if method is None:
        method = default_method(skeleton)
    if balance:
        if method != "natural" or move_root is not True:
            raise ManikinError("balance: needs method 'natural' and move_root=True, got "
                               f"method {method!r}, move_root={move_root!r}")
        return _solve_checked(skeleton, pose, targets, method, tolerance, orientation_tolerance,
                              max_iterations, step, sensitivity, restarts, nudges, seed, base,
                              frozen, max_chain_length, move_root, None, pin_feet, posture,
                              balance=True)
    if soft_reach is not None:
        if method != "natural":
            raise ManikinError(f"soft_reach: needs method 'natural', got method {method!r}")
        sr = float(soft_reach) if isinstance(soft_reach, (int, float)) else math.nan
        if not 0.0 <= sr < 1.0:
            raise ManikinError(f"soft_reach: expected a share in [0, 1), got {soft_reach!r}")
        return _solve_checked(skeleton, pose, targets, method, tolerance, orientation_tolerance,
                              max_iterations, step, sensitivity, restarts, nudges, seed, base,
                              frozen, max_chain_length, move_root, None, pin_feet, posture,
                              balance=balance, soft_reach=sr)
    result = _solve_checked(skeleton, pose, targets, method, tolerance, orientation_tolerance,
                            max_iterations, step, sensitivity, restarts, nudges, seed, base,
                            frozen, max_chain_length, move_root, key, pin_feet, posture)
    return result


def _solve_checked(skeleton, pose, targets, method, tolerance, orientation_tolerance,
                   max_iterations, step, sensitivity, restarts, nudges, seed, base, frozen,
                   max_chain_length, move_root, key, pin_feet=None, posture=None,
                   balance=False, soft_reach=None):
    """``solve_ik`` with every argument checked; with a ``key``, prepares the fast path."""
    mod = _MODULES.get(method) if isinstance(method, str) else None
    if mod is None:
        mod = _solver(method)
        _MODULES[method] = mod
    if not (type(targets) is dict or isinstance(targets, Mapping)) or not targets:
        raise TargetError("targets: expected a non-empty mapping {effector name: Target}")
    names = tuple(targets)
    for n in names:
        if not isinstance(n, str):
            raise TargetError(f"targets: effector names must be strings, got {n!r}")
    tlist = [as_target(n, targets[n]) for n in names]
    chain = get_chain(skeleton, names, base, frozen, max_chain_length, move_root)
    # the kernels of dls and natural have a pole task; the others solve without the poles and
    # then swivel each limb toward its pole (``poles.py``)
    swivel = method not in _POLE_METHODS and any(t.pole is not None for t in tlist)
    if swivel:
        for e, t in enumerate(tlist):
            if t.pole is not None:
                chain.pole_joints(e, t.pole_joint)  # a clear error for a chain that cannot bend
        key = None
        solved = [replace(t, pole=None, pole_joint=None) for t in tlist]
    else:
        solved = tlist
    if type(tolerance) is float and 0.0 < tolerance < math.inf:
        tol = tolerance
    else:
        tol = _number(tolerance, "tolerance")
    otol = tol if orientation_tolerance is None else _number(orientation_tolerance,
                                                             "orientation_tolerance")
    d = mod.DEFAULTS
    max_it = d["max_iterations"] if max_iterations is None else max_iterations
    if not isinstance(max_it, (int, np.integer)) or max_it < 0:
        raise ManikinError(f"max_iterations: expected an integer >= 0, got {max_iterations!r}")
    stp = d["step"] if step is None else _number(step, "step")
    sens = d["sensitivity"] if sensitivity is None else _number(sensitivity, "sensitivity")
    if nudges is None:
        nudges = d["nudges"]
    for label, v in (("restarts", restarts), ("nudges", nudges)):
        if not isinstance(v, (int, np.integer)) or v < 0:
            raise ManikinError(f"{label}: expected an integer >= 0, got {v!r}")
    if not isinstance(pose, Pose):
        raise ManikinError(f"pose: expected a manikin Pose, got {type(pose).__name__}")
    if method == "natural":
        _pose_arrays(skeleton, pose)  # shapes checked here; values by the kernel
        res = mod.solve(skeleton, pose, dict(zip(names, tlist, strict=True)), tolerance=tol,
                        orientation_tolerance=otol, max_iterations=max_it, step=stp * sens,
                        base=base, frozen=frozen, max_chain_length=max_chain_length,
                        move_root=move_root, pin_feet=pin_feet,
                        prior_weight=mod.prior_weight(posture), balance=balance,
                        soft_reach=mod.SOFT_REACH if soft_reach is None else soft_reach)
        if not res.converged and (restarts or nudges) and move_root is False:
            # short of the targets (out of reach, or a saddle): dls continues from here
            more = _solve_checked(skeleton, res.pose, targets, "dls", tol, otol, None, None,
                                  None, restarts, nudges, seed, base, frozen, max_chain_length,
                                  move_root, None)
            if more.position_error < res.position_error or more.converged:
                res = IKResult(**{**more.__dict__, "method": "natural",
                                  "iterations": res.iterations + more.iterations})
        return res
    dtype = pose.rotations.dtype if isinstance(pose.rotations, np.ndarray) else np.float64
    Q, root, off, trans = _pose_arrays(skeleton, pose)
    fi = pack_tree(chain) if method == "fabrik" else _NO_TREE
    sigs = tuple(map(signature, solved))
    ti = target_layout(chain, sigs)
    fparams = (tol, otol, stp, sens, _LIMIT_MARGIN)
    iparams = (max_it, nudges, restarts, _seed(seed))
    prep = _Prepared(skeleton, chain, names, sigs, ti, fi, _CODES[method], off, fparams,
                     iparams, method)
    out = prep.blank.copy()
    target_values(solved, len(names), out)
    status, total, conv, n_limit, used = solve_packed(prep.pi, prep.pf, Q, root, out)
    if status < 0:
        raise ShapeError("pose: rotations, root_position and translations must be finite"
                         if status == -1 else "pose.rotations: zero quaternion")
    o = unpack_output(out, prep.J, prep.E)
    Q, root, positions, pos_err, ori_err = (o.rotations, o.root_position, o.positions,
                                            o.position_errors, o.orientation_errors)
    if swivel:
        from .poles import swivel_to_poles

        positions, pos_err, ori_err = swivel_to_poles(skeleton, chain, Q, root, trans, tlist,
                                                      tol, otol)
    if (key is not None and trans is None and type(pose.rotations) is np.ndarray
            and dtype == np.float64 and all(type(targets[n]) is Target for n in names)):
        prepared = cached(skeleton, "ik.solve.prepared", dict)
        if len(prepared) >= 64:
            prepared.clear()
        prepared[key] = prep
    rot = Q if dtype != np.float32 else Q.astype(np.float32)
    return IKResult(
        pose=Pose(rot, root if dtype != np.float32 else root.astype(np.float32), trans),
        converged=bool(conv),
        iterations=int(total),
        effectors=names,
        positions=positions,
        position_errors=pos_err,
        orientation_errors=ori_err,
        at_limit=(tuple(skeleton.names[j] for j in np.flatnonzero(o.at_limit))
                  if n_limit else ()),
        method=method,
        restarts=used,
    )


def _seed(seed) -> int:
    """An integer seed for the kernels' generator from ``seed`` (int, None or a Generator)."""
    if seed is None:
        return 0
    if isinstance(seed, (int, np.integer)):
        return int(seed) % (2**32)
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(2**32))
    raise ManikinError(f"seed: expected an integer, None or a numpy Generator, got {seed!r}")


_MODULES: dict = {}
_LIMIT_MARGIN = 1e-3  # a joint this close (radians) to a limit is reported on it
_F64 = np.dtype(np.float64)  # native float64 (one object: ``is`` tells it cheaply)


class _Prepared:
    """What ``solve_ik`` checked and packed for one (skeleton, effectors, options), kept per
    skeleton (``skeleton.cached``): a later call with the same options only writes the target
    values and calls the kernel with the pose."""

    __slots__ = ("names", "sigs", "pos_only", "method", "J", "E", "blank", "pi", "pf",
                 "joint_names")

    def __init__(self, skeleton, chain, names, sigs, ti, fi, code, off, fparams, iparams,
                 method):
        self.names = names
        self.sigs = sigs
        self.pos_only = all(s == (True, False, False, None) for s in sigs)
        self.method = method
        self.J = J = len(skeleton.names)
        self.E = E = len(names)
        #: the per-call buffer before the target values: zeros, the weights 1 (the default)
        self.blank = np.zeros(output_size(J, E))
        self.blank[7 * E:9 * E] = 1.0
        self.pi, self.pf = pack_problem(chain, ti, fi, code, off, fparams, iparams)
        self.joint_names = skeleton.names

    def solve(self, pose, targets):
        """The solve, or ``None`` when this call needs the checked path (another target layout,
        a pose that is not plain float64 arrays of the right shapes, a bad value)."""
        rotations = pose.rotations
        root_position = pose.root_position
        if (pose.translations is not None or type(rotations) is not np.ndarray
                or type(root_position) is not np.ndarray or rotations.dtype is not _F64
                or root_position.dtype is not _F64 or rotations.shape != (self.J, 4)
                or root_position.shape != (3,)):
            return None
        out = self.blank.copy()
        if self.pos_only:  # positions only: write them, and the weights that are not 1
            E = self.E
            e = 0
            for t in targets.values():
                if type(t) is not Target or t.orientation is not None or t.pole is not None:
                    return None
                out[3 * e:3 * e + 3] = t.position
                w = t.weight
                if w != 1.0 or t.orientation_weight != 1.0:
                    out[7 * E + e] = w
                    out[8 * E + e] = t.orientation_weight * w
                e += 1
        else:
            sigs = self.sigs
            e = 0
            for t in targets.values():
                if type(t) is not Target or signature(t) != sigs[e]:
                    return None
                e += 1
            target_values(targets.values(), self.E, out)
        r = solve_packed(self.pi, self.pf, rotations, root_position, out)
        if r[0] < 0:
            return None  # the checked path raises the error
        return PackedResult._from_solve(self, r, out)
