"""A ``Motion``: a skeleton with one pose per frame, sampled at a fixed frame time."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ShapeError
from .skeleton import Pose, Skeleton


@dataclass(frozen=True, eq=False)
class Motion:
    """A sampled clip.

    skeleton: the figure.
    rotations: ``(T, J, 4)`` local wxyz rotations per frame.
    root_positions: ``(T, 3)`` world position of the root joint per frame.
    translations: ``(T, J, 3)`` local translations (for files whose non-root joints carry
        position channels; they replace the offsets), else ``None``.
    frame_time: seconds per frame (> 0).
    metadata: format details kept for faithful writing (e.g. ``"bvh_channels"``).

    The arrays are read-only copies: a ``Motion`` never shares memory with the caller's arrays,
    so changing those later cannot change it (and it cannot change them).
    """

    skeleton: Skeleton
    rotations: np.ndarray
    root_positions: np.ndarray
    translations: np.ndarray | None = None
    frame_time: float = 1.0 / 30.0
    name: str = ""
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        J = len(self.skeleton.names)
        rot = np.asarray(self.rotations, dtype=np.float64)
        if rot.ndim != 3 or rot.shape[1:] != (J, 4):
            raise ShapeError(f"rotations: expected (T, {J}, 4), got {rot.shape}")
        T = rot.shape[0]
        root = np.asarray(self.root_positions, dtype=np.float64)
        if root.shape != (T, 3):
            raise ShapeError(f"root_positions: expected ({T}, 3), got {root.shape}")
        tr = self.translations
        if tr is not None:
            tr = np.asarray(tr, dtype=np.float64)
            if tr.shape != (T, J, 3):
                raise ShapeError(f"translations: expected ({T}, {J}, 3), got {tr.shape}")
        ft = float(self.frame_time)
        if not (ft > 0 and np.isfinite(ft)):
            raise ShapeError(f"frame_time: expected a positive number of seconds, got {ft}")
        for name, value in (("rotations", rot), ("root_positions", root), ("translations", tr)):
            if value is not None:
                value = np.array(value, dtype=np.float64, order="C")  # a private copy
                value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "frame_time", ft)

    @classmethod
    def rest(cls, skeleton: Skeleton, name: str = "") -> Motion:
        """One frame of ``skeleton``'s rest pose: how a skeleton is written as a motion."""
        pose = skeleton.rest_pose()
        return cls(skeleton, pose.rotations[None], pose.root_position[None], name=name)

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return max(self.n_frames - 1, 0) * self.frame_time

    def pose(self, frame: int) -> Pose:
        """The pose at frame index ``frame`` (0-based; negative counts from the end)."""
        T = self.n_frames
        if not -T <= frame < T:
            raise IndexError(f"frame {frame} out of range: the motion has {T} frames (0..{T - 1})")
        tr = None if self.translations is None else self.translations[frame].copy()
        return Pose(self.rotations[frame].copy(), self.root_positions[frame].copy(), tr)

    def world(self):
        """``(world_rotations (T, J, 4), world_positions (T, J, 3))`` of every frame."""
        from .kinematics import forward_kinematics

        return forward_kinematics(self.skeleton, self.rotations, self.root_positions,
                                  self.translations)

    def positions(self, end_sites: bool = False) -> np.ndarray:
        """World positions ``(T, J, 3)`` (``(T, J + E, 3)`` with ``end_sites``)."""
        from .kinematics import end_site_positions

        wr, wp = self.world()
        if end_sites and self.skeleton.end_site_names:
            return np.concatenate([wp, end_site_positions(self.skeleton, wr, wp)], axis=1)
        return wp
