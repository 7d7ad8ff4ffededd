"""Inverse kinematics: the paper's three methods (``"vector"``, ``"jacobian_transpose"``,
``"ccd"``), damped least squares (``"dls"``, the fast default) and FABRIK (``"fabrik"``), behind
one function, ``solve_ik``, returning one result type, ``IKResult``.

Targets give a position, an orientation or both per effector (a joint or an end site), with
weights; several effectors on one tree are solved together; joint masks, a base joint, a maximum
chain length and pole targets pick what moves and how. Every solver keeps every joint it moves
inside its limits (``manikin.constraints``) at every iteration. See ``docs/ik.md``.
"""

from .chain import Chain, get_chain
from .jacobian import jacobian
from .result import IKResult
from .solve import METHODS, solve_ik
from .targets import Target, TargetError
from .two_bone import TwoBoneResult, two_bone_ik

__all__ = ["METHODS", "Chain", "IKResult", "Target", "TargetError", "TwoBoneResult", "get_chain",
           "jacobian", "solve_ik", "two_bone_ik"]
