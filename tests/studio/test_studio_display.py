"""How the studio shows figures, without a browser: bodies sized from anthropometry, framing,
friendly joint names, angles wrapped into the sliders' span; and the natural IK as the drag
default."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers.studio_figures import make_dog, make_humanoid

from manikin.studio import posing  # noqa: E402
from manikin.studio.body import body_shapes  # noqa: E402
from manikin.studio.camera import MIN_HEIGHT, frame_points, keep_above_ground  # noqa: E402
from manikin.studio.names import friendly_name, joint_option, option_joint  # noqa: E402


@pytest.fixture(scope="module")
def family():
    from manikin import models

    return (models.humanoid(stature=1.75, loa=2, age="adult"),
            models.humanoid(stature=1.2, loa=2, age="child"), models.dog())


def _semi(shapes, sk, joint):
    return shapes.semi[np.flatnonzero(shapes.joint == sk.index(joint))]


def test_bodies_are_sized_from_anthropometry(family):
    adult, child, dog = family
    a = body_shapes(adult)
    # one part per bone (two for the head: skull and nose)
    bones = len(adult.names) - 1 + len(adult.end_site_names)
    assert bones <= len(a.joint) <= bones + 1
    thigh = _semi(a, adult, "l_hip").max(axis=0)
    shank = _semi(a, adult, "l_knee").max(axis=0)
    assert thigh[0] > shank[0] > 0.02  # the thigh is thicker than the shank
    head = _semi(a, adult, "skullbase")[0]
    assert 2 * head[2] == pytest.approx(0.130 * 1.75 * 1.12, rel=0.1)  # chin to vertex 0.130 H
    # the child's head is bigger for its height than the adult's (its own skeleton)
    c = body_shapes(child)
    assert _semi(c, child, "skullbase")[0][2] / 1.2 >= head[2] / 1.75 - 1e-9
    # the dog: a deep chest and ears, a tail
    d = body_shapes(dog)
    chest = _semi(d, dog, "thoracolumbar")[0]
    assert chest[1] > chest[0]  # deeper than wide
    assert len(_semi(d, dog, "atlanto_occipital")) >= 4  # cranium, 2 ears, snout
    # picking: every part selects the joint that turns it
    assert np.array_equal(d.pick, d.joint)
    # any skeleton gets a body
    assert len(body_shapes(make_humanoid()).joint) and len(body_shapes(make_dog()).joint)


def test_framing_keeps_everything_left_of_the_panel_and_above_ground():
    pts = np.array([[-1.5, 0, -0.5], [1.5, 1.8, 0.5], [0.0, 0.0, 0.0]])
    pos, look = frame_points(pts, width=1280, height=800)
    assert pos[1] >= MIN_HEIGHT
    d = look - pos
    d /= np.linalg.norm(d)
    right = np.cross(d, [0, 1, 0])
    right /= np.linalg.norm(right)
    up = np.cross(right, d)
    f = 400 / math.tan(math.radians(45) / 2)
    for p in pts:
        v = p - pos
        x, y = 640 + f * (v @ right) / (v @ d), 400 - f * (v @ up) / (v @ d)
        assert 0 <= x <= 1280 - 400 and 0 <= y <= 800, (p, x, y)

    class Cam:
        position = np.array([0.0, -0.5, 3.0])
        look_at = np.array([0.0, 0.8, 0.0])

    cam = Cam()
    assert keep_above_ground(cam) and cam.position[1] == MIN_HEIGHT
    assert cam.look_at[1] == pytest.approx(0.8)


def test_friendly_joint_names():
    assert friendly_name("l_carpal_proximal_interphalangeal_2") == \
        "left index finger, middle joint"
    assert friendly_name("l_elbow") == "left elbow"
    assert friendly_name("r_talocrural") == "right ankle"
    assert friendly_name("LeftForeArm") == "left fore arm"
    assert option_joint(joint_option("vt10")) == "vt10"
    assert joint_option("l_elbow") == "left elbow · l_elbow"


def test_angles_wrap_into_the_sliders_span():
    sk = make_humanoid()
    j = sk.index("root")  # a free joint, no limits
    from manikin.rotations.quaternion import quat_from_axis_angle

    q = quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), math.radians(178.0))
    a = posing.angles_from_rotations(sk, [j], q, np.radians([[0.0, -185.0, 0.0]]))[0]
    assert np.all(np.abs(a) <= math.pi + 1e-12), np.degrees(a)


def test_ik_drag_defaults_to_the_natural_solve_on_humanoids(family):
    from manikin.studio.app import add_on_ground
    from manikin.studio.ikdrag import IKDrag
    from manikin.studio.scene import display_points
    from manikin.studio.state import StudioState

    class Client:
        client_id = 3

    st = StudioState()
    add_on_ground(st, family[0], x=0.0, figure_id="adult")
    add_on_ground(st, family[2], x=1.5, figure_id="dog")
    ik = IKDrag(Client(), st)
    assert ik.settings.method == "natural"
    fig = st.figure("adult")
    j = fig.skeleton.index("l_radiocarpal")
    jp = display_points(fig)[0]
    target = jp[j] + np.array([0.1, 0.25, 0.2])
    ik.drag("adult", j, "start", jp[j])
    ik.drag("adult", j, "update", target)
    assert ik.last.method == "natural"
    assert ik.last.iterations > 0
    kept = ik.last.target.copy()
    ik.drag("adult", j, "end", target)  # the end event: already there
    assert ik.last.iterations > 0  # not "0 iterations"
    np.testing.assert_array_equal(ik.last.target, kept)
    assert np.linalg.norm(display_points(st.figure("adult"))[0][j] - target) < 0.01
    dog = st.figure("dog")
    paw = dog.skeleton.index("l_carpus")
    ik.drag("dog", paw, "start", display_points(dog)[0][paw])
    assert ik.last.method == "dls"  # the natural solve is for humanoids
