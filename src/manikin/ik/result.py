"""What an IK solve returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..skeleton import Pose


@dataclass(frozen=True, eq=False)
class IKResult:
    """The outcome of ``solve_ik``.

    pose: the solved ``Pose`` (a new object; the input pose is never changed).
    converged: every target is within tolerance.
    iterations: iterations used, restarts included.
    effectors: effector names, in the order of the error arrays.
    positions: ``(E, 3)`` final world positions of the effectors.
    position_errors: ``(E,)`` distance to the target position (NaN where none was given).
    orientation_errors: ``(E,)`` angle (radians) of ``q_target⁻¹ q`` (NaN where none).
    at_limit: names of the moved joints that sit on a limit.
    method: the solver used; restarts: random restarts used.
    """

    pose: Pose
    converged: bool
    iterations: int
    effectors: tuple[str, ...]
    positions: np.ndarray
    position_errors: np.ndarray
    orientation_errors: np.ndarray
    at_limit: tuple[str, ...]
    method: str
    restarts: int = 0

    @classmethod
    def _make(cls, fields: dict) -> IKResult:
        """The same object as ``IKResult(**fields)``, without the frozen dataclass's per-field
        ``object.__setattr__`` (``solve_ik``'s fast path; ``fields`` names every field)."""
        self = object.__new__(cls)
        self.__dict__.update(fields)
        return self

    @property
    def errors(self) -> dict[str, tuple[float, float]]:
        """``{effector: (position error, orientation error)}`` (NaN where no such target)."""
        return {n: (float(p), float(o)) for n, p, o in
                zip(self.effectors, self.position_errors, self.orientation_errors, strict=True)}

    @property
    def position_error(self) -> float:
        """Largest position error over the effectors (0 if none has a position target)."""
        e = self.position_errors[~np.isnan(self.position_errors)]
        return float(e.max()) if e.size else 0.0

    @property
    def orientation_error(self) -> float:
        """Largest orientation error (radians) over the effectors (0 if none)."""
        e = self.orientation_errors[~np.isnan(self.orientation_errors)]
        return float(e.max()) if e.size else 0.0

    def __repr__(self) -> str:
        return (f"IKResult(method={self.method!r}, converged={self.converged}, "
                f"iterations={self.iterations}, position_error={self.position_error:.3g}, "
                f"orientation_error={self.orientation_error:.3g}, at_limit={list(self.at_limit)})")


class PackedResult(IKResult):
    """An ``IKResult`` of ``solve_ik``'s fast path: its arrays and pose are views of the solve's
    buffer (``_state.Output``), made on first access (a caller that reads only ``converged``
    pays for none of them). The same values, types and behaviour as ``IKResult``."""

    _LAZY = frozenset(("pose", "positions", "position_errors", "orientation_errors",
                       "at_limit"))

    def __getattr__(self, name):
        d = self.__dict__
        if name not in PackedResult._LAZY or "_out" not in d:
            raise AttributeError(name)
        from ._state import unpack_output

        out = d["_out"]
        E = len(d["effectors"])
        names = d["_joint_names"]
        o = unpack_output(out, d["_J"], E)
        pose = object.__new__(Pose)
        pose.__dict__.update(rotations=o.rotations, root_position=o.root_position,
                             translations=None)
        d.update(pose=pose, positions=o.positions, position_errors=o.position_errors,
                 orientation_errors=o.orientation_errors,
                 at_limit=(() if names is None
                           else tuple(names[j] for j in np.flatnonzero(o.at_limit))))
        return d[name]
