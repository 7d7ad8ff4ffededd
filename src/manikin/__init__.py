"""manikin: human body kinematics in Python.

The public API is imported lazily, so ``import manikin`` stays fast; ``manikin.X`` loads the
module that owns ``X`` on first use.
"""

from __future__ import annotations

from ._lazy import lazy_getattr

__version__ = "0.1.0"

# public name -> module that defines it
_EXPORTS = {
    "Skeleton": "skeleton",
    "Joint": "skeleton",
    "EndSite": "skeleton",
    "Pose": "skeleton",
    "JOINT_KINDS": "skeleton",
    "Motion": "motion",
    "forward_kinematics": "kinematics",
    "forward_positions": "kinematics",
    "FKModel": "kinematics",
    "end_site_positions": "kinematics",
    "world_matrices": "kinematics",
    "load_bvh": "io.bvh",
    "save_bvh": "io.bvh",
    "load_urdf": "io.urdf",
    "load_mjcf": "io.mjcf",
    "solve_ik": "ik",
    "Target": "ik",
    "IKResult": "ik",
    "Clip": "animation",
    "RotationTrack": "animation",
    "TranslationTrack": "animation",
    "ManikinError": "errors",
    "KeyframeError": "errors",
    "ParseError": "errors",
    "ShapeError": "errors",
    "SkeletonError": "errors",
    "UnknownJointError": "errors",
}
_SUBMODULES = {"rotations", "models", "io", "ik", "animation", "constraints", "kinematics", "batch",
               "errors", "skeleton", "motion", "retarget"}

__all__ = sorted(_EXPORTS) + sorted(_SUBMODULES) + ["__version__"]
__getattr__ = lazy_getattr(__name__, _EXPORTS, _SUBMODULES)


def __dir__():
    return __all__
