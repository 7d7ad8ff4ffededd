"""Small skeletons built for the studio tests (the studio must work with any Skeleton), and the
families of figures the studio tests start from."""

from __future__ import annotations

import math

from manikin.skeleton import EndSite, Joint, Skeleton
from manikin.studio.app import StudioConfigError, add_on_ground, default_family
from manikin.studio.state import StudioState

D = math.radians


def make_humanoid(scale: float = 1.0, name: str = "tester") -> Skeleton:
    """A 20-joint figure in metres, +Y up, facing +Z, with human-like limits."""
    s = scale
    J = [
        Joint("root", None, (0, 0.95 * s, 0), kind="free"),
        Joint("spine", "root", (0, 0.12 * s, 0), kind="ball", axes="XYZ",
              lower=(D(-30), D(-40), D(-30)), upper=(D(60), D(40), D(30))),
        Joint("chest", "spine", (0, 0.25 * s, 0), kind="ball", axes="XYZ",
              lower=(D(-20), D(-30), D(-20)), upper=(D(40), D(30), D(20))),
        Joint("neck", "chest", (0, 0.2 * s, 0), kind="ball", axes="XYZ",
              lower=(D(-40), D(-70), D(-40)), upper=(D(40), D(70), D(40))),
        Joint("head", "neck", (0, 0.1 * s, 0), kind="fixed"),
    ]
    for side, sx in (("l", 1.0), ("r", -1.0)):
        J += [
            Joint(f"{side}_shoulder", "chest", (sx * 0.18 * s, 0.15 * s, 0), kind="ball",
                  axes="ZXY", lower=(D(-90), D(-90), D(-90)), upper=(D(90), D(90), D(90))),
            Joint(f"{side}_elbow", f"{side}_shoulder", (sx * 0.3 * s, 0, 0), kind="hinge",
                  axes="Y", lower=(D(-150),) if sx > 0 else (0.0,),
                  upper=(0.0,) if sx > 0 else (D(150),)),
            Joint(f"{side}_wrist", f"{side}_elbow", (sx * 0.27 * s, 0, 0), kind="universal",
                  axes="ZY", lower=(D(-70), D(-20)), upper=(D(70), D(30))),
            Joint(f"{side}_hip", "root", (sx * 0.1 * s, -0.05 * s, 0), kind="ball", axes="XZY",
                  lower=(D(-120), D(-45), D(-40)), upper=(D(30), D(45), D(40))),
            Joint(f"{side}_knee", f"{side}_hip", (0, -0.42 * s, 0), kind="hinge", axes="X",
                  lower=(0.0,), upper=(D(150),)),
            Joint(f"{side}_ankle", f"{side}_knee", (0, -0.4 * s, 0), kind="universal",
                  axes="XZ", lower=(D(-45), D(-20)), upper=(D(30), D(20))),
        ]
    sites = [EndSite("head_end", "head", (0, 0.15 * s, 0))]
    for side, sx in (("l", 1.0), ("r", -1.0)):
        sites += [EndSite(f"{side}_hand_end", f"{side}_wrist", (sx * 0.08 * s, 0, 0)),
                  EndSite(f"{side}_toe_end", f"{side}_ankle", (0, -0.05 * s, 0.15 * s))]
    return Skeleton(tuple(J), tuple(sites), name)


def make_dog() -> Skeleton:
    J = [Joint("root", None, (0, 0.5, 0), kind="free"),
         Joint("neck", "root", (0, 0.1, 0.3), kind="ball", axes="XYZ"),
         Joint("head", "neck", (0, 0.1, 0.1), kind="hinge", axes="X",
               lower=(-0.5,), upper=(0.5,)),
         Joint("tail", "root", (0, 0.05, -0.3), kind="universal", axes="XY")]
    for name, x, z in (("fl", 0.1, 0.25), ("fr", -0.1, 0.25), ("bl", 0.1, -0.25),
                       ("br", -0.1, -0.25)):
        J += [Joint(f"{name}_hip", "root", (x, -0.05, z), kind="ball", axes="XYZ"),
              Joint(f"{name}_knee", f"{name}_hip", (0, -0.2, 0), kind="hinge", axes="X",
                    lower=(-2.0,), upper=(2.0,))]
    sites = [EndSite(f"{n}_paw", f"{n}_knee", (0, -0.22, 0)) for n in ("fl", "fr", "bl", "br")]
    return Skeleton(tuple(J), tuple(sites), "dog")


def family() -> StudioState:
    """The test figures' family: an adult, a child (0.7 scale) and a dog, side by side."""
    st = StudioState()
    add_on_ground(st, make_humanoid(), x=-1.2, name="Adult", figure_id="adult")
    add_on_ground(st, make_humanoid(0.7), x=0.0, name="Child", figure_id="child")
    add_on_ground(st, make_dog(), x=1.2, name="Dog", figure_id="dog")
    return st


def family_state() -> StudioState:
    """The paper's family from ``manikin.models``; the test figures until all models exist."""
    st = StudioState()
    try:
        default_family(st)
    except StudioConfigError:
        st = family()
    return st
