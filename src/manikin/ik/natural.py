"""The natural whole-body solve (``method="natural"``): the pose a person would take.

``solve_ik`` uses it by default on H-Anim humanoids (``applies``). The model, per iteration
(``_natural_kernels``):

- every target is a task (position and orientation rows, weights as given); the step is the
  weighted minimum-norm one, each DOF weighted by its *mobility* (1 / stiffness): the shoulder,
  elbow, hip and knee move freely, the spine, neck and clavicles a little each, the wrists and
  ankles in between (``MOBILITY``, scaled per joint by how much that joint moves in real
  captures, ``posture.PosePrior``);
- a posture term in the null space of the tasks pulls every moved DOF toward the pose prior's
  mean (the average pose of the captures; ``posture_gain`` per iteration, 0 switches it off),
  and a free-moving root toward upright;
- with ``move_root`` the pelvis moves and turns, and the feet, when they have no target of
  their own, are pinned where they stand (position and orientation, weight ``pin_weight``), so
  dragging the upper body does not lift them;
- with a fixed root, a limb target near or past full extension is aimed at short of it (soft
  IK, ``soft_targets``, ``soft_reach``), so a drag across the edge of the reach leans the body
  smoothly instead of snapping to the one stretched pose;
- joint limits hold at every iteration; poles (``Target.pole``) add a task for the knee or
  elbow, as for ``"dls"``.

An H-Anim humanoid is recognised by its joint names (``HUMANOID_JOINTS``); on other skeletons
the method still runs, with unit mobility and no prior.
"""

from __future__ import annotations

import numpy as np

from ..errors import ManikinError
from ..skeleton import Pose, cached
from . import _natural_kernels
from ._state import target_values
from .chain import get_chain
from .result import IKResult
from .targets import Target, as_target

DEFAULTS = {"max_iterations": 40, "step": 0.3, "sensitivity": 1.0, "nudges": 0}

#: joints whose presence marks an H-Anim humanoid (the natural method's default figure)
HUMANOID_JOINTS = ("humanoid_root", "sacroiliac", "l_hip", "l_knee", "r_hip", "r_knee",
                   "l_shoulder", "l_elbow", "r_shoulder", "r_elbow")

#: mobility (1 / stiffness) per H-Anim joint: how readily a joint moves to help a task, before
#: the prior's per-axis spread is applied. Unlisted joints: 0.5. The root: ``ROOT_MOBILITY``.
MOBILITY = {
    "sacroiliac": 0.05,
    "vl5": 0.04, "vl3": 0.04, "vl1": 0.04, "vt10": 0.04, "vt6": 0.04, "vt1": 0.04,
    "vc4": 0.1, "vc2": 0.1, "skullbase": 0.1,
    "l_sternoclavicular": 0.05, "r_sternoclavicular": 0.05,
    "l_acromioclavicular": 0.02, "r_acromioclavicular": 0.02,
    "l_shoulder": 1.0, "r_shoulder": 1.0, "l_elbow": 1.0, "r_elbow": 1.0,
    "l_radiocarpal": 0.5, "r_radiocarpal": 0.5,
    "l_hip": 1.0, "r_hip": 1.0, "l_knee": 1.0, "r_knee": 1.0,
    "l_talocrural": 0.5, "r_talocrural": 0.5,
}
ROOT_MOBILITY = (0.05, 0.05)
#: joints free of the posture term: the limbs' big joints go wherever the tasks need them (the
#: analytic two-bone start and the poles set their swivel); every other moved DOF is pulled
#: toward the posture reference in the null space of the tasks
FREE_JOINTS = ("l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_hip", "r_hip", "l_knee",
               "r_knee")  # (rotation, translation) of a moving root
FEET = ("l_talocrural", "r_talocrural")
#: two-bone limbs solved analytically first: end joint -> (kind, side: +1 left (+X), -1 right)
LIMBS = {"l_radiocarpal": ("arm", 1.0), "r_radiocarpal": ("arm", -1.0),
         "l_talocrural": ("leg", 1.0), "r_talocrural": ("leg", -1.0)}
#: where a natural elbow points, in the upper trunk's frame: out, down and a little back
ELBOW_POLE = (0.5, -1.0, -0.6)
TORSO = "vt1"
_DEFAULT_MOBILITY = 0.5
PRIOR_WEIGHT = 0.0  # the default posture reference: the start pose
POSTURES = {"start": 0.0, "prior": 1.0}
#: default softness of a limb's reach near full extension, a share of its length (soft IK)
SOFT_REACH = 0.06
#: solves per call when a target is softened: each re-softens from where the last one left the
#: limb's root, so the trunk leans a share more toward a target past reach
SOFT_ROUNDS = 3
#: a moving root without its own target starts turned to a head target's heading when it is
#: more than this off (radians; a cold start)
HEADING_TURN = float(np.radians(30.0))


def prior_weight(posture) -> float:
    """The share of the prior's mean in the posture reference for ``solve_ik(posture=...)``."""
    if posture is None:
        return PRIOR_WEIGHT
    if isinstance(posture, str):
        if posture not in POSTURES:
            raise ManikinError(f"posture: expected 'start', 'prior' or a number in [0, 1], "
                               f"got {posture!r}")
        return POSTURES[posture]
    try:
        w = float(posture)
    except (TypeError, ValueError):
        w = float("nan")
    if not 0.0 <= w <= 1.0:
        raise ManikinError(f"posture: expected 'start', 'prior' or a number in [0, 1], "
                           f"got {posture!r}")
    return w


def applies(skeleton) -> bool:
    """True for an H-Anim humanoid (the skeletons ``solve_ik`` solves naturally by default)."""
    def humanoid():
        names = set(skeleton.names)
        return all(n in names for n in HUMANOID_JOINTS)

    return cached(skeleton, "ik.natural.applies", humanoid)


class _Model:
    """Per-skeleton mobility ``(J, 3)`` and reference coordinates ``(J, 3)`` (NaN: none)."""

    def __init__(self, skeleton):
        from .posture import PosePrior

        J = len(skeleton.names)
        human = applies(skeleton)
        prior = PosePrior.default() if human else None
        mob = np.full((J, 3), _DEFAULT_MOBILITY if human else 1.0)
        ref = np.full((J, 3), np.nan)
        for j, name in enumerate(skeleton.names):
            if human:
                mob[j] = MOBILITY.get(name, _DEFAULT_MOBILITY)
            if prior is not None and name in prior.index:
                k = prior.index[name]
                ref[j] = prior.mean[k]
                mob[j] *= prior.relative_spread[k]
        self.mobility = mob
        self.reference = ref
        self.free = np.array([human and n in FREE_JOINTS for n in skeleton.names])
        self.human = human


def _model(skeleton) -> _Model:
    return cached(skeleton, "ik.natural.model", lambda: _Model(skeleton))


def dof_weights(skeleton, chain, posture: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``(mobility (n,), prior (n,))`` for the chain's DOFs (prior NaN: none, the posture
    reference is the start pose; inf: no posture term)."""
    m = _model(skeleton)
    S = chain.static
    dof_joint, dof_type, dof_k = S.dof_joint, S.dof_type, S.dof_k
    n = chain.n_dof
    winv = np.empty(n)
    ref = np.full(n, np.nan)
    for d in range(n):
        j, t, k = int(dof_joint[d]), int(dof_type[d]), int(dof_k[d])
        if t == 2:
            winv[d] = ROOT_MOBILITY[1]
        elif j == 0:
            winv[d] = ROOT_MOBILITY[0] if m.human else 1.0
        else:
            winv[d] = m.mobility[j, k]
            if posture and t == 0:
                ref[d] = np.inf if m.free[j] else m.reference[j, k]
    return winv, ref


def solve(skeleton, pose: Pose, targets: dict, *, tolerance: float, orientation_tolerance: float,
          max_iterations: int | None, step: float | None, base, frozen, max_chain_length,
          move_root, pin_feet: bool | None = None, pin_weight: float = 10.0,
          posture_gain: float = 0.1, prior_weight: float = PRIOR_WEIGHT,
          upright: float | None = None, balance: bool = False,
          soft_reach: float = SOFT_REACH) -> IKResult:
    """The natural solve (arguments checked by ``solve_ik``; see the module docstring).

    pin_feet: hold feet without a target where they are (default: when the root moves).
    pin_weight: weight of those pins. posture_gain: share of the way to the posture reference
    per iteration (0: no posture term). prior_weight: where the reference lies between the
    start pose (0: continuity, the least change) and the prior's mean pose (1). upright: share
    of the way to upright per iteration for the root's tilt (default: 0.1 when the root moves
    and has no orientation target, else 0). balance: with ``move_root=True`` on a humanoid,
    keep the centre of mass over the support polygon of the feet (``ik/balance.py``).
    soft_reach: softness of a two-bone limb's reach, a share of its length (0: off; see
    ``soft_targets``), with a fixed root only (a moving root reaches farther: its targets are
    aimed at exactly): the solve aims at the softened point, errors and ``converged`` are
    reported against the real target.
    """
    def plain(p, t):  # the same solve, without balance and soft reach
        return solve(skeleton, p, t, tolerance=tolerance,
                     orientation_tolerance=orientation_tolerance,
                     max_iterations=max_iterations, step=step, base=base, frozen=frozen,
                     max_chain_length=max_chain_length, move_root=move_root,
                     pin_feet=pin_feet, pin_weight=pin_weight, posture_gain=posture_gain,
                     prior_weight=prior_weight, upright=upright, soft_reach=0.0)

    if balance and move_root is True and applies(skeleton):
        from .balance import balanced

        return balanced(plain, skeleton, pose, targets, plain(pose, targets), tolerance,
                        orientation_tolerance)
    if soft_reach > 0.0 and move_root is False and applies(skeleton):
        return _softly(plain, skeleton, pose, targets, soft_reach, tolerance)
    tlist = [as_target(n, targets[n]) for n in targets]
    if pin_feet is None:
        pin_feet = move_root is not False and applies(skeleton)
    if upright is None:
        root_ori = any(n == skeleton.root and t.orientation is not None
                       for n, t in zip(targets, tlist, strict=True))
        upright = 0.1 if (move_root is not False and not root_ori) else 0.0
    plan = _plan(skeleton, tuple(targets), tuple(_signature(t) for t in tlist), base, frozen,
                 max_chain_length, move_root, bool(pin_feet), float(pin_weight))
    d = DEFAULTS
    max_it = d["max_iterations"] if max_iterations is None else int(max_iterations)
    stp = d["step"] if step is None else float(step)
    Q = np.array(pose.rotations, dtype=np.float64)
    root = np.array(pose.root_position, dtype=np.float64)
    off = skeleton.offsets if pose.translations is None else np.asarray(pose.translations, float)
    tf = plan.pack(tlist)
    E = plan.E
    J = Q.shape[0]
    A = np.empty((J, 3))
    at_limit = np.zeros(J, np.bool_)
    pos_err = np.empty(E)
    ori_err = np.empty(E)
    positions = np.empty((E, 3))
    fparams = np.array([tolerance, orientation_tolerance, stp, float(posture_gain),
                        float(upright), 1e-3, float(prior_weight), HEADING_TURN])
    iparams = plan.iparams.copy()
    iparams[0] = max_it
    chain = plan.chain
    status, it, conv = _natural_kernels.natural_all(
        chain.static_f, chain.static_i, tf, plan.ti, off, Q, A, root, fparams, iparams,
        plan.winv, plan.ref, plan.limbs, plan.limb_info, plan.limb_dir, plan.pins, pos_err,
        ori_err, positions, at_limit)
    if status < 0:
        raise ManikinError("pose: rotations, root_position and translations must be finite"
                           if status == -1 else "pose.rotations: zero quaternion")
    user = plan.user
    if E > user:  # pins are internal: report the user's targets (converged over all tasks)
        pos_err, ori_err, positions = pos_err[:user], ori_err[:user], positions[:user]
    new_pose = object.__new__(Pose)
    new_pose.__dict__.update(rotations=Q, root_position=root,
                             translations=None if pose.translations is None else off)
    return IKResult._make({
        "pose": new_pose, "converged": bool(conv), "iterations": int(it),
        "effectors": plan.names[:user], "positions": positions, "position_errors": pos_err,
        "orientation_errors": ori_err,
        "at_limit": tuple(skeleton.names[j] for j in np.flatnonzero(at_limit)),
        "method": "natural", "restarts": 0})


def _signature(t: Target):
    return (t.position is not None, t.orientation is not None, t.pole is not None, t.pole_joint)


class _Plan:
    """Everything a natural solve needs besides the pose and the target values, for one
    (skeleton, effectors, target layout, options): built once (``_plan``), reused by every
    later solve with the same layout (a drag, a tracked motion)."""

    def __init__(self, skeleton, names, sigs, base, frozen, max_chain_length, move_root,
                 pin_feet, pin_weight):
        from .solve import _target_arrays

        human = applies(skeleton)
        user = len(names)
        names = list(names)
        # placeholders with the layout of the targets: the values are packed per solve
        tlist = [Target(position=np.zeros(3) if s[0] else None,
                        orientation=np.array([1.0, 0, 0, 0]) if s[1] else None,
                        pole=np.zeros(3) if s[2] else None, pole_joint=s[3]) for s in sigs]
        pins = []
        if pin_feet:
            for foot in FEET:
                if foot in skeleton.names and foot not in names:
                    pins.append((len(names), skeleton.index(foot)))
                    names.append(foot)
                    tlist.append(Target(position=np.zeros(3), orientation=np.array(
                        [1.0, 0, 0, 0]), weight=pin_weight))
        chain = get_chain(skeleton, tuple(names), base, frozen, max_chain_length, move_root)
        self.chain = chain
        self.names = tuple(names)
        self.user = user
        self.E = len(names)
        self.tf, self.ti = _target_arrays(chain, tlist)
        self.winv, self.ref = dof_weights(skeleton, chain)
        self.pins = np.array(pins, np.int64).reshape(-1, 2)
        # the root's start: on its target, or under a head target (``place_root``)
        ip = np.zeros(6, np.int64)
        ip[1] = move_root is not False and bool(chain.moved[0]) and human
        ip[2] = names.index(skeleton.root) if skeleton.root in names[:user] else -1
        ip[3] = names.index("skullbase") if "skullbase" in names[:user] else -1
        ip[4] = skeleton.index("skullbase") if "skullbase" in skeleton.names else 0
        ip[5] = move_root is True
        self.iparams = ip
        if ip[1] and ip[2] >= 0:
            # a root target that fixes the whole root (position and orientation, or the
            # orientation of a root that only turns): the root is placed on it before the solve
            # (``place_root``) and held there, so the limbs and the trunk below it are separate
            # systems (``weighted_step`` solves each on its own)
            s = sigs[ip[2]]
            if s[1] and (s[0] or move_root is not True):
                self.winv[chain.static.dof_joint == 0] = 0.0
        rows = []
        if human:
            torso = skeleton.index(TORSO) if TORSO in skeleton.names else 0
            for i, (n, s) in enumerate(zip(names[:user], sigs, strict=True)):
                if n not in LIMBS or not s[0] or n not in skeleton.names:
                    continue
                e = skeleton.index(n)
                m = int(skeleton.parents[e])
                u = int(skeleton.parents[m])
                if (u < 0 or skeleton.kinds[m] != "hinge"
                        or not (chain.moved[u] and chain.moved[m])):
                    continue
                kind, side = LIMBS[n]
                rows.append(((u, m, e), (i, 0 if kind == "arm" else 1, 1 if s[2] else 2, torso),
                             np.array(ELBOW_POLE) * [side, 1.0, 1.0]))
        self.limbs = np.array([r[0] for r in rows], np.int64).reshape(-1, 3)
        self.limb_info = np.array([r[1] for r in rows], np.int64).reshape(-1, 4)
        self.limb_dir = np.array([r[2] for r in rows], float).reshape(-1, 3)

    def pack(self, tlist) -> np.ndarray:
        """The flat target values (``_state.unpack_targets``) of the user's ``tlist``; the
        pins keep the plan's placeholders (the kernel fills them)."""
        return target_values(tlist, self.E, self.tf.copy())


def _plan(skeleton, names, sigs, base, frozen, max_chain_length, move_root, pin_feet,
          pin_weight) -> _Plan:
    key = (names, sigs, base, tuple(frozen), max_chain_length, move_root, type(move_root),
           pin_feet, pin_weight)
    plans = cached(skeleton, "ik.natural.plans", dict)
    plan = plans.get(key)
    if plan is None:
        if len(plans) >= 64:
            plans.clear()
        plan = plans[key] = _Plan(skeleton, names, sigs, base, frozen, max_chain_length,
                                  move_root, pin_feet, pin_weight)
    return plan


def _softly(plain, skeleton, pose, targets, softness, tolerance) -> IKResult:
    """``plain(pose, targets)`` aimed at the softened targets (``soft_targets``), re-softened
    from the limb roots of each result (the trunk leans a share per round) up to
    ``SOFT_ROUNDS`` times; errors and ``converged`` against the real targets."""
    import dataclasses

    names = list(targets)
    real = [as_target(n, targets[n]) for n in names]
    p = pose
    res = None
    for _ in range(SOFT_ROUNDS):
        Q = np.asarray(p.rotations, float)
        Q = Q / np.linalg.norm(Q, axis=1, keepdims=True)
        off = skeleton.offsets if p.translations is None else np.asarray(p.translations, float)
        aims = soft_targets(skeleton, Q, np.asarray(p.root_position, float), off, names, real,
                            softness, tolerance)
        if res is None and all(a is t for a, t in zip(aims, real, strict=True)):
            return plain(pose, targets)
        res = plain(p, dict(zip(names, aims, strict=True)))
        p = res.pose
    err = res.position_errors.copy()
    for i, t in enumerate(real):
        if t.position is not None:
            err[i] = np.linalg.norm(res.positions[i] - t.position)
    conv = res.converged and bool(np.all(err <= tolerance))
    return dataclasses.replace(res, position_errors=err, converged=conv)


def soft_targets(skeleton, Q, root, off, names, tlist, softness, tolerance=0.0):
    """``tlist`` with the positions of two-bone limb targets near or past full extension
    pulled in (soft IK): with reach ``L`` (upper + lower bone) and ``s = softness * L``, a
    target at distance ``d > L - s`` from the limb's root joint is aimed at along the same
    direction at ``L - s * exp(-(d - (L - s)) / s)`` (continuous in value and slope, below
    ``L`` always), so that the limb straightens only asymptotically as a drag crosses the
    edge of its reach instead of snapping to the one stretched pose. A target the pose already
    meets (within ``tolerance``) is kept: grabbing a straight limb does not move it."""
    import dataclasses

    from ..kinematics import forward_kinematics

    out = list(tlist)
    WP = None
    for i, (n, t) in enumerate(zip(names, tlist, strict=True)):
        if n not in LIMBS or t.position is None or n not in skeleton.names:
            continue
        e = skeleton.index(n)
        m = int(skeleton.parents[e])
        u = int(skeleton.parents[m])
        if u < 0 or skeleton.kinds[m] != "hinge":
            continue
        if WP is None:
            WP = forward_kinematics(skeleton, Q, root, None if off is skeleton.offsets
                                    else off)[1]
        reach = float(np.linalg.norm(off[m]) + np.linalg.norm(off[e]))
        s = softness * reach
        v = np.asarray(t.position, float) - WP[u]
        d = float(np.linalg.norm(v))
        if d <= reach - s or s <= 0.0 or np.linalg.norm(WP[e] - t.position) <= tolerance:
            continue
        soft = reach - s * np.exp(-(d - (reach - s)) / s)
        out[i] = dataclasses.replace(t, position=WP[u] + v * (soft / d))
    return out
