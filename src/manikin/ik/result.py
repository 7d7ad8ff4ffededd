"""What an IK solve returns."""

from __future__ import annotations

from dataclasses import dataclass, fields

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
    """An ``IKResult`` of ``solve_ik``'s fast path, made from the solve's buffer
    (``_state.Output``) and the kernel's return values; its fields are filled in on first
    access (a caller that reads only ``converged`` pays for no array view). The same values,
    types and behaviour as ``IKResult``."""

    @classmethod
    def _from_solve(cls, plan, returned, out) -> PackedResult:
        """``plan``: the ``solve._Prepared`` solved; ``returned``: ``_attempts.solve_packed``'s
        tuple; ``out``: the buffer it filled."""
        self = object.__new__(cls)
        d = self.__dict__
        d["_plan"] = plan
        d["_returned"] = returned
        d["_out"] = out
        return self

    def __reduce__(self):  # pickled as an ordinary IKResult
        return (IKResult._make, ({name: getattr(self, name) for name in _FIELDS},))

    def __getattr__(self, name):
        d = self.__dict__
        if name not in _FIELDS or "_plan" not in d:
            raise AttributeError(name)
        plan = d["_plan"]
        _, iterations, converged, n_limit, restarts = d["_returned"]
        if name in _ARRAYS:
            from ._state import unpack_output

            # the same views as the compiled function makes, made by numpy (no boxing)
            o = unpack_output.py_func(d["_out"], plan.J, plan.E)
            pose = object.__new__(Pose)
            pose.__dict__.update(rotations=o.rotations, root_position=o.root_position,
                                 translations=None)
            d.update(pose=pose, positions=o.positions, position_errors=o.position_errors,
                     orientation_errors=o.orientation_errors,
                     at_limit=(tuple(plan.joint_names[j] for j in np.flatnonzero(o.at_limit))
                               if n_limit else ()))
            del d["_plan"], d["_returned"], d["_out"]
        d.update(converged=converged, iterations=iterations, effectors=plan.names,
                 method=plan.method, restarts=restarts)
        return d[name]


_FIELDS = frozenset(f.name for f in fields(IKResult))
_ARRAYS = frozenset(("pose", "positions", "position_errors", "orientation_errors", "at_limit"))
