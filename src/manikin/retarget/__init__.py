"""Retargeting: any humanoid capture onto any target skeleton (H-Anim figures, URDF robots,
MJCF humanoids, other characters), by segment directions with planted feet.

>>> import manikin
>>> from manikin.retarget import retarget
>>> clip = manikin.load_bvh("walk.bvh")
>>> r = retarget(clip, "adult")                      # the H-Anim adult at the capture's stature
>>> r = retarget(clip, manikin.load_urdf("h1.urdf", floating_base=True))
>>> r.motion, r.configuration, r.joint_names         # clip on the target, robot joint values

See ``docs/retargeting.md`` for the method and its measured quality.
"""

from .mapping import RigMap, auto_map
from .solve import RetargetResult, estimate_units, map_table, retarget, source_map
from .targets import TargetRig, target_rig

__all__ = ["RetargetResult", "RigMap", "TargetRig", "auto_map", "estimate_units", "map_table",
           "retarget", "source_map", "target_rig"]
