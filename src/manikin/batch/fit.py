"""Retargeting onto the H-Anim humanoid for the ``fit`` batch job: ``manikin.retarget`` underneath.

``fit_motion(motion)`` maps the capture's joints automatically (or through a name map), builds
the LOA2 H-Anim humanoid at the capture's stature and retargets the clip onto it by segment
directions with planted feet (``manikin.retarget.retarget``; ``docs/retargeting.md``), holding
the humanoid's joint limits by default. The result keeps the fields of the position fit it
replaces: the fitted clip, the mapped H-Anim names and the capture names they come from, and a
residual per mapped joint and frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..retarget.solve import UNIT_RANGES, estimate_units  # noqa: F401  (re-exported)


@dataclass(frozen=True, eq=False)
class FitResult:
    """What ``fit_motion`` returns.

    motion: the fitted clip on the H-Anim humanoid (metres, +Y up).
    targets: H-Anim joint/site names of the mapped roles, in the column order of ``errors``.
    sources: the capture joint/site names they come from.
    errors: ``(T, M)`` metres from each fitted joint to the capture's joint scaled about its
        hips centre by the leg-length ratio and placed at the humanoid's hips
        (``RetargetResult.reference``): zero only for a capture of the humanoid's proportions.
    directions: ``{segment: (T, k)}`` degrees between the capture's and the humanoid's
        upper arms, forearms, thighs, shanks, feet, trunk and neck (``retarget.quality``).
    converged: ``(T,)`` every measured segment within ``tolerance`` degrees in that frame.
    iterations: ``(T,)`` zeros (kept for compatibility: the retargeting is not iterative).
    scale: metres per file unit used; units: how it was chosen; stature: of the humanoid (m).
    name_map: how the capture was mapped (``"auto"``, a preset or file); up: its up axis.
    retarget: the full ``RetargetResult``.
    """

    motion: object
    targets: tuple
    sources: tuple
    errors: np.ndarray
    directions: dict
    converged: np.ndarray
    iterations: np.ndarray
    scale: float
    units: str
    stature: float
    name_map: str
    up: str
    retarget: object = None


def _up_rotation(up: str) -> np.ndarray:
    """Rotation matrix taking a capture's up axis (``"Y"`` or ``"Z"``) to +Y."""
    from ..errors import ManikinError

    if up == "Y":
        return np.eye(3)
    if up == "Z":
        from ..io.formats import Z_UP_TO_Y_UP_MATRIX

        return np.array(Z_UP_TO_Y_UP_MATRIX)
    raise ManikinError(f"up must be 'Y' or 'Z', got {up!r}")


def fit_motion(motion, name_map=None, *, scale: float | None = None, up: str | None = None,
               stature: float | None = None, tolerance: float = 5.0, limits: bool = True,
               proportions: str = "target", keep=(), contacts: bool = True,
               posture: str | None = None) -> FitResult:
    """Retarget ``motion`` onto the H-Anim LOA2 humanoid (see the module docstring).

    name_map: a preset name (``"cmu"``, ``"cmu-max"``, ``"lafan1"``, ``"mixamo"``), a JSON path,
        a dict or a ``NameMap``; default: automatic from the joint names and the hierarchy.
    scale: metres per file unit. up: the capture's up axis (default: from the motion).
    stature: humanoid stature in metres (default: the capture's). tolerance: degrees, for
    ``converged``. limits: hold the humanoid's joint limits. proportions, keep, contacts: as
    ``manikin.retarget.retarget``. posture: ``"prior"`` moves the humanoid's joints that no
    capture joint maps to (vertebrae between matched ones, clavicles, neck) toward the pose
    prior, keeping the matched joints where the retargeting put them
    (``manikin.ik.posture.settle_motion``: one natural IK solve per frame, slower); default
    ``None``: as retargeted.
    """
    from ..retarget import retarget
    from ..retarget.quality import segment_errors

    r = retarget(motion, "adult", name_map=name_map, scale=scale, up=up, stature=stature,
                 limits=limits, proportions=proportions, keep=keep, contacts=contacts)
    if posture is not None:
        if posture != "prior":
            from ..errors import ManikinError

            raise ManikinError(f"posture: expected None or 'prior', got {posture!r}")
        from dataclasses import replace

        from ..ik.posture import point_positions, settle_motion

        points = [p[1] for p in r.pairs]
        m = settle_motion(r.motion, points)
        r = replace(r, motion=m, positions=point_positions(
            m.skeleton, m.rotations, m.root_positions, m.translations, points))
    errors = np.linalg.norm(r.positions - r.reference, axis=-1)
    directions = segment_errors(r)
    T = errors.shape[0]
    converged = np.ones(T, bool)
    for v in directions.values():
        converged &= np.all(v <= tolerance, axis=1)
    targets = tuple(p[1] for p in r.pairs)
    sources = tuple(p[2] for p in r.pairs)
    stature_used = float(r.skeleton.metadata.get("stature", r.skeleton.height()))
    return FitResult(r.motion, targets, sources, errors, directions, converged,
                     np.zeros(T, np.int64), r.scale, r.units, stature_used,
                     r.source_map.method, r.up, r)
