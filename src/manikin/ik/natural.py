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
    names = set(skeleton.names)
    return all(n in names for n in HUMANOID_JOINTS)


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
    dof_joint, dof_type, dof_k = S[12], S[13], S[14]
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
    names = list(targets)
    tlist = [as_target(n, targets[n]) for n in names]
    user = len(names)
    Q = np.array(pose.rotations, dtype=np.float64)
    root = np.array(pose.root_position, dtype=np.float64)
    off = skeleton.offsets if pose.translations is None else np.asarray(pose.translations, float)
    if pin_feet is None:
        pin_feet = move_root is not False and applies(skeleton)
    if pin_feet:
        from ..kinematics import forward_kinematics

        WQ, WP = forward_kinematics(skeleton, Q / np.linalg.norm(Q, axis=1, keepdims=True), root,
                                    None if pose.translations is None else off)
        for foot in FEET:
            if foot in skeleton.names and foot not in targets:
                j = skeleton.index(foot)
                names.append(foot)
                tlist.append(Target(position=WP[j], orientation=WQ[j], weight=pin_weight))
    chain = get_chain(skeleton, tuple(names), base, frozen, max_chain_length, move_root)
    Qn = Q / np.linalg.norm(Q, axis=1, keepdims=True)
    if move_root is not False and chain.moved[0] and applies(skeleton):
        _place_root(skeleton, Qn, root, off, dict(zip(names[:user], tlist[:user], strict=True)),
                    move_root)
    Q = Qn
    limbs, limb_t, limb_p, limb_use = _limbs(skeleton, chain, Q, root, off, names[:user],
                                            tlist[:user]) if applies(skeleton) else _NO_LIMBS
    from .solve import _target_arrays

    tf, ti = _target_arrays(chain, tlist)
    winv, ref = dof_weights(skeleton, chain)
    if upright is None:
        root_ori = any(n == skeleton.root and t.orientation is not None
                       for n, t in zip(names, tlist, strict=True))
        upright = 0.1 if (move_root is not False and not root_ori) else 0.0
    d = DEFAULTS
    max_it = d["max_iterations"] if max_iterations is None else int(max_iterations)
    stp = d["step"] if step is None else float(step)
    E = len(names)
    J = Q.shape[0]
    A = np.empty((J, 3))
    at_limit = np.zeros(J, np.bool_)
    pos_err = np.empty(E)
    ori_err = np.empty(E)
    positions = np.empty((E, 3))
    fparams = np.array([tolerance, orientation_tolerance, stp, float(posture_gain),
                        float(upright), 1e-3, float(prior_weight)])
    status, it, conv = _natural_kernels.natural_all(
        chain.static_f, chain.static_i, tf, ti, off, Q, A, root, fparams, max_it, winv, ref,
        limbs, limb_t, limb_p, limb_use, pos_err, ori_err, positions, at_limit)
    if status < 0:
        raise ManikinError("pose: rotations, root_position and translations must be finite"
                           if status == -1 else "pose.rotations: zero quaternion")
    if E > user:  # pins are internal: report the user's targets (converged over all tasks)
        pos_err, ori_err, positions = pos_err[:user], ori_err[:user], positions[:user]
    return IKResult(
        pose=Pose(Q, root, None if pose.translations is None else off),
        converged=bool(conv), iterations=int(it), effectors=tuple(names[:user]),
        positions=positions, position_errors=pos_err, orientation_errors=ori_err,
        at_limit=tuple(skeleton.names[j] for j in np.flatnonzero(at_limit)),
        method="natural")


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


_NO_LIMBS = (np.zeros((0, 3), np.int64), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))


def _limbs(skeleton, chain, Q, root, off, names, tlist):
    """The two-bone limbs to solve first: ``(limbs (L, 3), targets (L, 3), poles (L, 3),
    use_pole (L,))`` (1: the target's pole, 2: a natural one), with natural poles where the
    target has none: elbows out, down and back from the trunk; knees toward where the foot
    points."""
    from ..kinematics import forward_kinematics
    from ..rotations import quat_apply

    rows = []
    WQ = WP = None
    for n, t in zip(names, tlist, strict=True):
        if n not in LIMBS or t.position is None or n not in skeleton.names:
            continue
        e = skeleton.index(n)
        m = int(skeleton.parents[e])
        u = int(skeleton.parents[m])
        if u < 0 or skeleton.kinds[m] != "hinge" or not (chain.moved[u] and chain.moved[m]):
            continue
        if WQ is None:
            WQ, WP = forward_kinematics(skeleton, Q, root, None if off is skeleton.offsets
                                        else off)
        kind, side = LIMBS[n]
        strength = 1.0 if t.pole is not None else 2.0
        if t.pole is not None:
            pole = t.pole
        elif kind == "arm":
            torso = skeleton.index(TORSO) if TORSO in skeleton.names else 0
            d = np.array(ELBOW_POLE) * [side, 1.0, 1.0]
            pole = WP[u] + quat_apply(WQ[torso], d)
        else:
            foot = t.orientation if t.orientation is not None else WQ[e]
            pole = WP[u] + quat_apply(foot, np.array([0.0, 0.0, 1.0]))
        rows.append(((u, m, e), t.position, pole, strength))
    if not rows:
        return _NO_LIMBS
    return (np.array([r[0] for r in rows], np.int64), np.array([r[1] for r in rows]),
            np.array([r[2] for r in rows]), np.array([r[3] for r in rows]))


def _place_root(skeleton, Q, root, off, targets: dict, move_root) -> None:
    """A starting place for a moving root: on its own target if it has one; else, far from a
    head target (a cold start), turned to the head's heading and moved under it."""
    from ..kinematics import forward_kinematics
    from ..rotations import quat_apply, quat_from_axis_angle, quat_multiply

    t = targets.get(skeleton.root)
    if t is not None:
        if t.orientation is not None:
            Q[0] = t.orientation
        if t.position is not None and move_root is True:
            root[:] = t.position
        return
    head = targets.get("skullbase")
    if head is None or head.position is None:
        return
    h = skeleton.index("skullbase")
    WQ, WP = forward_kinematics(skeleton, Q, root, None if off is skeleton.offsets else off)
    if head.orientation is not None:
        def heading(q):
            f = quat_apply(q, np.array([0.0, 0.0, 1.0]))
            return np.arctan2(f[0], f[2])
        turn = heading(head.orientation) - heading(WQ[h])
        turn = (turn + np.pi) % (2 * np.pi) - np.pi
        if abs(turn) > np.radians(30):
            Q[0] = quat_multiply(quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), turn), Q[0])
            WQ, WP = forward_kinematics(skeleton, Q, root, None if off is skeleton.offsets
                                        else off)
    gap = head.position - WP[h]
    if move_root is True and np.linalg.norm(gap) > 0.1:
        root += gap
