"""The pose prior of the natural solve: per-joint statistics of real captured poses.

``PosePrior.default()`` reads ``models/data/pose_prior.json``, made by
``scripts/make_pose_prior.py`` from real captures (see that script and ``docs/ik.md``): the
captures are fitted onto the LOA2 humanoid with ``batch.fit_motion`` and, per joint and per
coordinate (the solvers' joint coordinates, ``constraints.coordinates_from_rotations``), the
mean and the standard deviation over all frames are stored.

- ``mean (K, 3)``: the average pose (radians), the posture term's reference;
- ``std (K, 3)``: the spread (radians); ``relative_spread`` is each coordinate's spread over the
  largest of its joint's, in ``[0.1, 1]``, used to make a joint's rarely moved axes stiffer.
"""

from __future__ import annotations

import json
from importlib import resources

import numpy as np

from ..errors import ManikinError


class PosePrior:
    """Per-joint mean and spread of captured poses (H-Anim joint names)."""

    def __init__(self, names, mean, std, n_axes, meta=None):
        self.names = tuple(names)
        self.index = {n: k for k, n in enumerate(self.names)}
        self.mean = np.asarray(mean, dtype=np.float64).reshape(len(self.names), 3)
        self.std = np.asarray(std, dtype=np.float64).reshape(len(self.names), 3)
        self.n_axes = np.asarray(n_axes, dtype=np.int64)
        self.meta = dict(meta or {})
        rel = np.ones_like(self.std)
        for k, n in enumerate(self.n_axes):
            top = self.std[k, :n].max() if n else 0.0
            if top > 0:
                rel[k, :n] = np.clip(self.std[k, :n] / top, 0.1, 1.0)
        self.relative_spread = rel

    @classmethod
    def load(cls, path) -> PosePrior:
        try:
            with open(path, encoding="utf-8") as f:
                data = json.load(f)
        except (OSError, ValueError) as exc:
            raise ManikinError(f"{path}: cannot read the pose prior: {exc}") from None
        return cls._from_dict(data, str(path))

    @classmethod
    def _from_dict(cls, data: dict, where: str) -> PosePrior:
        try:
            joints = data["joints"]
            names = [j["name"] for j in joints]
            mean = [j["mean"] for j in joints]
            std = [j["std"] for j in joints]
            n_axes = [j["n_axes"] for j in joints]
        except (KeyError, TypeError) as exc:
            raise ManikinError(f"{where}: pose prior field missing: {exc}") from None
        return cls(names, mean, std, n_axes, data.get("meta"))

    @classmethod
    def default(cls) -> PosePrior:
        """The prior shipped with manikin (cached)."""
        global _DEFAULT
        if _DEFAULT is None:
            text = resources.files("manikin.models").joinpath("data/pose_prior.json").read_text(
                encoding="utf-8")
            _DEFAULT = cls._from_dict(json.loads(text), "manikin/models/data/pose_prior.json")
        return _DEFAULT

    def to_dict(self) -> dict:
        return {"meta": self.meta, "joints": [
            {"name": n, "n_axes": int(self.n_axes[k]),
             "mean": [round(float(v), 5) for v in self.mean[k]],
             "std": [round(float(v), 5) for v in self.std[k]]}
            for k, n in enumerate(self.names)]}


_DEFAULT: PosePrior | None = None


def prior_from_motions(skeleton, rotations, meta=None) -> PosePrior:
    """A ``PosePrior`` from local rotations ``(N, J, 4)`` of poses of ``skeleton`` (the fitted
    captures): the mean and spread of each joint coordinate, for joints with rotational DOF."""
    from ..constraints import coordinates_from_rotations, joint_modes

    C = coordinates_from_rotations(skeleton, rotations)
    modes, _ = joint_modes(skeleton)
    names, mean, std, n_axes = [], [], [], []
    for j, name in enumerate(skeleton.names):
        if j == 0 or modes[j] != 1:  # the root and non-Euler joints carry no posture
            continue
        names.append(name)
        n = int(skeleton.n_axes[j])
        mu = np.zeros(3)
        sd = np.zeros(3)
        mu[:n] = C[:, j, :n].mean(axis=0)
        sd[:n] = C[:, j, :n].std(axis=0)
        mean.append(mu)
        std.append(sd)
        n_axes.append(n)
    return PosePrior(names, mean, std, n_axes, meta)



def point_positions(skeleton, rotations, roots, translations, names) -> np.ndarray:
    """World positions ``(..., N, 3)`` of joints or end sites ``names``."""
    from ..kinematics import end_site_positions, forward_kinematics

    WQ, WP = forward_kinematics(skeleton, rotations, roots, translations)
    sites = list(skeleton.end_site_names)
    if any(n in sites for n in names):
        ES = end_site_positions(skeleton, WQ, WP)
    cols = [WP[..., skeleton.index(n), :] if n in skeleton.names else ES[..., sites.index(n), :]
            for n in names]
    return np.stack(cols, axis=-2)


def settle_motion(motion, held, *, tolerance: float = 1e-3, max_iterations: int = 40):
    """``motion`` with the joints no target holds moved toward the pose prior, frame by frame.

    held: joint or end-site names whose world positions are kept (the points a retargeting
    matched to the capture). Every frame is solved with ``method="natural"``,
    ``posture="prior"`` from its own pose, targets the held points' positions (within
    ``tolerance`` metres): the joints between them (the vertebrae between two matched ones,
    the clavicles, the neck) take the values closest to the prior's mean that keep the held
    points in place. The root stays put. Returns a new ``Motion`` (the input is unchanged).
    """
    from dataclasses import replace

    from ..skeleton import Pose
    from .solve import solve_ik
    from .targets import Target

    sk = motion.skeleton
    known = set(sk.names) | set(sk.end_site_names)
    names = [n for n in dict.fromkeys(held) if n in known and n != sk.root]
    if not names:
        raise ManikinError(f"settle_motion: no held point is a non-root joint or end site of "
                           f"{sk.name or 'the skeleton'}: {list(held)!r}")
    rot = np.array(motion.rotations, dtype=np.float64)
    roots = np.asarray(motion.root_positions, dtype=np.float64)
    tr = motion.translations
    P = point_positions(sk, rot, roots, tr, names)
    for t in range(rot.shape[0]):
        pose = Pose(rot[t], roots[t], None if tr is None else tr[t])
        goal = {n: Target(position=P[t, k]) for k, n in enumerate(names)}
        r = solve_ik(sk, pose, goal, method="natural", posture="prior", tolerance=tolerance,
                     max_iterations=max_iterations, nudges=0,
                     soft_reach=0.0)  # a capture's joints are reached exactly, not softly
        rot[t] = r.pose.rotations
    return replace(motion, rotations=rot)
