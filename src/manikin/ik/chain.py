"""Chains and effectors: which joints an IK solve moves, and their DOF, as flat arrays.

A ``Chain`` is built once per (skeleton, effectors, base, frozen joints, maximum length, root
option) and kept with the skeleton (``skeleton.cached``), so repeated solves (a drag, a
benchmark) pay no set-up.

- Effectors are joint names or end-site names (an end site moves with its parent joint).
- Each effector's chain runs from the effector's joint up to ``base`` (included; default: the
  root), at most ``max_chain_length`` moving joints long. Joints of several effectors' chains are
  shared (a spine under both hands), so a whole body is posed at once.
- ``frozen`` joints keep their rotation; so do joints that have no DOF.
- The root: a ``free`` root (a figure's root transform) is not moved unless
  ``move_root="rotation"`` (rotation only) or ``move_root=True`` (rotation and translation);
  any other root rotates like other joints, and translates only with ``move_root=True``.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from ..constraints import MODE_BALL, MODE_EULER, MODE_NONE, joint_modes
from ..errors import ManikinError, SkeletonError, UnknownJointError
from ..skeleton import cached


class Chain:
    """The moved joints, DOF and effectors of an IK problem on one skeleton (immutable)."""

    def __init__(self, skeleton, effectors: tuple[str, ...], base: str | None,
                 frozen: tuple[str, ...], max_chain_length: int | None, move_root):
        sk = skeleton
        self.skeleton = sk
        self.effectors = effectors
        J = len(sk.names)
        parents = sk.parents
        eff_joint = np.empty(len(effectors), np.int64)
        eff_offset = np.zeros((len(effectors), 3))
        sites = dict(zip(sk.end_site_names, range(len(sk.end_site_names)), strict=True))
        for e, name in enumerate(effectors):
            if name in sk:
                eff_joint[e] = sk.index(name)
            elif name in sites:
                s = sites[name]
                eff_joint[e] = sk.end_site_parents[s]
                eff_offset[e] = sk.end_site_offsets[s]
            else:
                raise UnknownJointError(name, list(sk.names) + list(sk.end_site_names),
                                        what="effector")
        base_index = None if base is None else sk.index(base)
        frozen_idx = {sk.index(n) for n in frozen}
        if max_chain_length is not None:
            if int(max_chain_length) != max_chain_length or max_chain_length < 1:
                raise ManikinError(f"max_chain_length: expected a positive integer, "
                                   f"got {max_chain_length!r}")
        if move_root not in (False, True, "rotation"):
            raise ManikinError(f"move_root: expected False, True or 'rotation', got {move_root!r}")
        modes_all, has_box = joint_modes(sk)
        root_kind = sk.kinds[0]

        def can_move(j: int) -> bool:
            if modes_all[j] == MODE_NONE or j in frozen_idx:
                return False
            if j == 0 and root_kind == "free" and move_root is False:
                return False
            return True

        moved = np.zeros(J, np.bool_)
        for e, name in enumerate(effectors):
            j = int(eff_joint[e])
            if base_index is not None:
                k = j
                while k >= 0 and k != base_index:
                    k = int(parents[k])
                if k < 0:
                    raise SkeletonError(
                        f"effector {name!r} is not below the base joint {base!r}: its chain "
                        f"is {' > '.join(sk.chain(sk.root, sk.names[j]))}")
            count = 0
            k = j
            while k >= 0:
                if can_move(k):
                    if max_chain_length is not None and count >= max_chain_length:
                        break
                    moved[k] = True
                    count += 1
                if k == base_index:
                    break
                k = int(parents[k])
        move_translation = move_root is True and (base_index is None or base_index == 0)
        if not moved.any() and not move_translation:
            raise ManikinError(
                f"nothing to move: the chains of {list(effectors)} have no free joint "
                f"(frozen: {sorted(frozen)}, base: {base!r})")
        modes = np.where(moved, modes_all, MODE_NONE).astype(np.int64)
        dof_joint, dof_type, dof_k, dof_names = [], [], [], []
        if move_translation:
            for k in range(3):
                dof_joint.append(0)
                dof_type.append(2)
                dof_k.append(k)
                dof_names.append(f"{sk.names[0]}.t{'xyz'[k]}")
        for j in np.flatnonzero(moved):
            if modes[j] == MODE_EULER:
                spec = sk.joints[j].axes
                letters = spec if isinstance(spec, str) else None
                for k in range(int(sk.n_axes[j])):
                    dof_joint.append(j)
                    dof_type.append(0)
                    dof_k.append(k)
                    label = letters[k].upper() if letters else ("axis" if k == 0 else str(k))
                    if letters is None and spec is None:
                        label = "XYZ"[int(np.argmax(np.abs(sk.axes[j, k])))]
                    dof_names.append(f"{sk.names[j]}.{label}")
            elif modes[j] == MODE_BALL:
                for k in range(3):
                    dof_joint.append(j)
                    dof_type.append(1)
                    dof_k.append(k)
                    dof_names.append(f"{sk.names[j]}.w{'xyz'[k]}")
        # anc[j, i]: moving joint j moves joint i (j is i or an ancestor of i)
        anc = np.zeros((J, J), np.bool_)
        for i in range(J):
            k = i
            while k >= 0:
                if moved[k] or (k == 0 and move_translation):
                    anc[k, i] = True
                k = int(parents[k])
        # the chain's length scale: longest path from a moved joint to an effector
        lengths = np.linalg.norm(sk.offsets, axis=1)
        scale = 0.0
        for e in range(len(effectors)):
            k = int(eff_joint[e])
            total = float(np.linalg.norm(eff_offset[e]))
            best = total
            while k > 0:
                total += float(lengths[k])
                k = int(parents[k])
                if anc[k, eff_joint[e]]:
                    best = total
            scale = max(scale, best)
        if not scale > 1e-12:
            scale = max(float(np.max(lengths)), 1.0)
        self.moved = moved
        self.moved_names = tuple(sk.names[j] for j in np.flatnonzero(moved))
        self.dof_names = tuple(dof_names)
        self.n_dof = len(dof_names)
        self.eff_joint = eff_joint
        self.eff_offset = eff_offset
        self.scale = scale
        self.moves_translation = move_translation
        self.base = base
        order = np.flatnonzero(moved)[::-1].astype(np.int64)
        dof_joint = np.array(dof_joint, np.int64).reshape(-1)
        from ._state import pack_static, unpack_static

        self.static_f, self.static_i = pack_static(
            sk, modes, has_box, dof_joint, np.array(dof_type, np.int64).reshape(-1),
            np.array(dof_k, np.int64).reshape(-1), anc, eff_joint, eff_offset, order, scale)
        #: the same arrays as named views (``_state.Static``)
        self.static = unpack_static(self.static_f, self.static_i)
        self._layouts: dict = {}
        self._poles: dict = {}
        self._rest_positions = None

    def rest_positions(self) -> np.ndarray:
        if self._rest_positions is None:
            self._rest_positions = self.skeleton.rest_positions()
        return self._rest_positions

    def pole_joints(self, e: int, pole_joint: str | None) -> tuple[int, int]:
        """``(pole joint, pole base)`` indices for effector ``e``."""
        key = (e, pole_joint)
        if key in self._poles:
            return self._poles[key]
        sk = self.skeleton
        P = self.rest_positions()
        parents = sk.parents
        tip = int(self.eff_joint[e])
        eps = 1e-9 * self.scale
        if pole_joint is None:
            m = int(parents[tip])
            while m >= 0 and np.linalg.norm(P[m] - P[tip]) <= eps:
                m = int(parents[m])
        else:
            m = sk.index(pole_joint)
            k = tip
            while k >= 0 and k != m:
                k = int(parents[k])
            if k < 0:
                raise SkeletonError(f"pole_joint {pole_joint!r} is not an ancestor of effector "
                                    f"{self.effectors[e]!r}")
        b = int(parents[m]) if m >= 0 else -1
        while b >= 0 and np.linalg.norm(P[b] - P[m]) <= eps:
            b = int(parents[b])
        if m < 0 or b < 0:
            raise SkeletonError(f"effector {self.effectors[e]!r}: no joint above it to bend "
                                f"toward a pole")
        self._poles[key] = (m, b)
        return m, b


def get_chain(skeleton, effectors: tuple[str, ...], base=None, frozen: Iterable[str] = (),
              max_chain_length=None, move_root=False) -> Chain:
    """The cached ``Chain`` for these options (built on first use)."""
    frozen = tuple(frozen) if not isinstance(frozen, str) else (frozen,)
    key = (effectors, base, frozen, max_chain_length, move_root)
    try:
        per = cached(skeleton, "ik.chain.chains", dict)
    except AttributeError:
        raise ManikinError(f"skeleton: expected a Skeleton, got {type(skeleton).__name__}") \
            from None
    chain = per.get(key)
    if chain is None:
        chain = Chain(skeleton, effectors, base, frozen, max_chain_length, move_root)
        if len(per) > 64:
            per.clear()
        per[key] = chain
    return chain
