"""IK targets: where an effector should be, how it should be turned, and how much it matters."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ManikinError


class TargetError(ManikinError, ValueError):
    """A target is malformed: wrong shape, NaN or infinite values, a bad weight."""


def _vector(value, n: int, field: str, where: str) -> np.ndarray:
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TargetError(f"{where}{field}: expected {n} numbers, got {value!r}") from None
    if a.shape != (n,):
        raise TargetError(f"{where}{field}: expected shape ({n},), got {a.shape}")
    if not np.isfinite(a).all():
        raise TargetError(f"{where}{field}: values must be finite, got {a.tolist()}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Target:
    """An IK target for one effector (a joint, or an end site).

    position: ``(3,)`` world position of the effector (figure units), or ``None``.
    orientation: ``(4,)`` wxyz world rotation of the effector's frame, or ``None``; normalised.
    weight: importance of the position task (≥ 0; rows scale by it).
    orientation_weight: importance of the orientation task (≥ 0; radians vs. chain lengths).
    pole: ``(3,)`` world point that the bend of the chain (the elbow of a hand target, the knee
        of a foot target) should point to, or ``None``. Every method uses it (``"dls"`` and
        ``"natural"`` as a soft task, the others by a swivel after the solve, ``ik/poles.py``);
        it never stops a solve from converging.
    pole_joint: the joint that should point to ``pole``; default: the nearest ancestor of the
        effector away from it (the elbow of a wrist).
    """

    position: object = None
    orientation: object = None
    weight: float = 1.0
    orientation_weight: float = 1.0
    pole: object = None
    pole_joint: str | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        if self.position is None and self.orientation is None:
            raise TargetError("a Target needs a position, an orientation or both")
        if self.position is not None:
            set_(self, "position", _vector(self.position, 3, "position", ""))
        if self.orientation is not None:
            q = _vector(self.orientation, 4, "orientation", "")
            n = math.sqrt(float(q @ q))
            if n < 1e-9:
                raise TargetError("orientation: a zero quaternion is not a rotation")
            q = q / n
            q.setflags(write=False)
            set_(self, "orientation", q)
        for name in ("weight", "orientation_weight"):
            w = getattr(self, name)
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise TargetError(f"{name}: expected a number, got {w!r}") from None
            if not (w >= 0.0 and math.isfinite(w)):
                raise TargetError(f"{name}: expected a finite number >= 0, got {w}")
            set_(self, name, w)
        if self.pole is not None:
            set_(self, "pole", _vector(self.pole, 3, "pole", ""))
        if self.pole_joint is not None and self.pole is None:
            raise TargetError("pole_joint given without a pole")

    def __repr__(self) -> str:
        parts = []
        if self.position is not None:
            parts.append(f"position={self.position.tolist()}")
        if self.orientation is not None:
            parts.append(f"orientation={self.orientation.tolist()}")
        if self.weight != 1.0:
            parts.append(f"weight={self.weight}")
        if self.pole is not None:
            parts.append(f"pole={self.pole.tolist()}")
        return f"Target({', '.join(parts)})"


def as_target(name: str, value) -> Target:
    """A ``Target`` from a ``Target``, or a bare ``(3,)`` position."""
    if isinstance(value, Target):
        return value
    try:
        return Target(position=value)
    except TargetError as exc:
        raise TargetError(f"target {name!r}: {exc}") from None
