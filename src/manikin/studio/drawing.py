"""A figure as the studio draws it: where (``Placement``) and in what pose (``WorldPose``).

A figure keeps its own frame and units (a BVH file's centimetres stay centimetres, a URDF robot
stays +Z up); the studio draws it in one +Y-up world in metres. ``Placement`` is that one
conversion, used wherever a point crosses between the two (drawing, gizmos, IK drag, live
trackers, placing a figure on the ground):

    drawn world point = offset + rotation * (scale * figure point)

``WorldPose`` is a figure's pose in both frames, computed once per edit: a ``state.Figure`` never
changes (an edit makes a new one), so the render pass and every client share one FK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rotations.quaternion import quat_apply, quat_inverse, quat_multiply

_IDENTITY = (1.0, 0.0, 0.0, 0.0)


def _read_only(a) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Placement:
    """Figure units <-> drawn world (metres, +Y up).

    scale: figure units -> metres (1 for metric figures). rotation: wxyz turn applied for
    drawing (``io.formats.Z_UP_TO_Y_UP`` stands a +Z-up figure up). offset: ``(3,)`` drawn
    world position (metres) of the figure's origin.
    """

    scale: float = 1.0
    rotation: np.ndarray = _IDENTITY
    offset: np.ndarray = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "scale", float(self.scale))
        object.__setattr__(self, "rotation", _read_only(self.rotation))
        object.__setattr__(self, "offset", _read_only(self.offset))

    @property
    def turned(self) -> bool:
        """Whether ``rotation`` is not the identity."""
        return bool(self.rotation[0] < 1.0 - 1e-15)

    def key(self) -> tuple:
        """Equal for placements that draw a figure at the same spot (a cache key of drawn
        geometry: ``timeline.OnionSkins``)."""
        return (self.scale, self.rotation.tobytes(), self.offset.tobytes())

    def to_world(self, points) -> np.ndarray:
        """Figure points ``(..., 3)`` (its units and frame) as drawn ``(..., 3)`` (metres)."""
        p = np.asarray(points, dtype=np.float64)
        if self.turned and p.size:
            p = quat_apply(self.rotation, p)
        return p * self.scale + self.offset

    def to_figure(self, world_points) -> np.ndarray:
        """Drawn world points ``(..., 3)`` (metres) in the figure's own frame and units."""
        p = np.asarray(world_points, dtype=np.float64) - self.offset
        return quat_apply(quat_inverse(self.rotation), p) / self.scale

    def turn_to_world(self, rotations) -> np.ndarray:
        """World rotations ``(..., 4)`` of the figure's frame as drawn (the turn applied)."""
        q = np.asarray(rotations, dtype=np.float64)
        return quat_multiply(self.rotation, q) if self.turned else q

    def turn_to_figure(self, world_rotations) -> np.ndarray:
        """Drawn rotations ``(..., 4)`` in the figure's frame (the turn undone)."""
        return quat_multiply(quat_inverse(self.rotation),
                             np.asarray(world_rotations, dtype=np.float64))

    def on_ground(self, points, x: float) -> Placement:
        """This placement moved so that figure ``points (N, 3)`` stand on the ground: lowest
        drawn point at y = 0, centred at ``x`` along X and at 0 along Z."""
        pts = Placement(self.scale, self.rotation).to_world(points)
        offset = np.array([x - 0.5 * (pts[:, 0].min() + pts[:, 0].max()), -pts[:, 1].min(),
                           -0.5 * (pts[:, 2].min() + pts[:, 2].max())])
        return Placement(self.scale, self.rotation, offset)


@dataclass(frozen=True, eq=False)
class WorldPose:
    """One figure's pose in the world (read-only arrays; ``WorldPose.of`` computes it).

    rotations ``(J, 4)``, positions ``(J, 3)``, end_sites ``(E, 3)``: forward kinematics in the
    figure's frame and units. drawn_rotations ``(J, 4)``, drawn_positions ``(J, 3)``,
    drawn_end_sites ``(E, 3)``: the same as drawn (``Placement`` applied; metres, +Y up).
    """

    rotations: np.ndarray
    positions: np.ndarray
    end_sites: np.ndarray
    drawn_rotations: np.ndarray
    drawn_positions: np.ndarray
    drawn_end_sites: np.ndarray

    @classmethod
    def of(cls, skeleton, pose, placement: Placement) -> WorldPose:
        from ..kinematics import end_site_positions, forward_kinematics

        wr, wp = forward_kinematics(skeleton, pose.rotations, pose.root_position,
                                    pose.translations)
        ep = end_site_positions(skeleton, wr, wp) if len(skeleton.end_site_names) else \
            np.zeros((0, 3))
        return cls(*(_read_only(a) for a in (
            wr, wp, ep, placement.turn_to_world(wr), placement.to_world(wp),
            placement.to_world(ep))))

    def drawn(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(drawn_positions, drawn_end_sites, drawn_rotations)``."""
        return self.drawn_positions, self.drawn_end_sites, self.drawn_rotations

    def drawn_points(self) -> np.ndarray:
        """Drawn joints and end sites together ``(J + E, 3)``."""
        if len(self.drawn_end_sites):
            return np.concatenate([self.drawn_positions, self.drawn_end_sites])
        return self.drawn_positions
