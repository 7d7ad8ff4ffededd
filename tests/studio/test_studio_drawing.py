"""The studio's drawn figure: its ``Placement`` (figure units <-> drawn world), its world pose
computed once per edit, and one meaning for joint limits (``constraints``' engine)."""

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("viser")

from manikin import models  # noqa: E402
from manikin.constraints import project_rotations, within_limits  # noqa: E402
from manikin.io.formats import Z_UP_TO_Y_UP  # noqa: E402
from manikin.kinematics import end_site_positions, forward_kinematics  # noqa: E402
from manikin.studio import posing  # noqa: E402
from manikin.studio.drawing import Placement  # noqa: E402
from manikin.studio.figures import add_on_ground, load_file_figure  # noqa: E402
from manikin.studio.state import StudioState  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / "data"


def test_a_z_up_robot_is_drawn_turned_and_converts_both_ways():
    st = StudioState()
    fig, _ = load_file_figure(st, DATA / "urdf" / "unitree_h1.urdf", x=1.0)
    d = fig.drawing
    np.testing.assert_array_equal(d.rotation, Z_UP_TO_Y_UP)
    w = fig.world_pose
    # the drawn points are the figure's FK through the placement, standing on the ground
    np.testing.assert_allclose(d.to_world(w.positions), w.drawn_positions, atol=1e-15)
    assert abs(float(w.drawn_points()[:, 1].min())) < 1e-12
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5, 3))
    np.testing.assert_allclose(d.to_figure(d.to_world(p)), p, atol=1e-12)
    q = rng.normal(size=(5, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    back = d.turn_to_figure(d.turn_to_world(q))
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)
    # +Z of the robot (its up) is drawn as +Y
    np.testing.assert_allclose(Placement(1.0, d.rotation).to_world([0.0, 0.0, 1.0]),
                               [0.0, 1.0, 0.0], atol=1e-15)


def test_the_world_pose_is_computed_once_per_edit_and_matches_fk():
    st = StudioState()
    sk = models.humanoid(stature=1.75, loa=2)
    fig = add_on_ground(st, sk, x=0.5, figure_id="adult",
                        drawing=Placement(2.0, (1.0, 0.0, 0.0, 0.0)))
    w = fig.world_pose
    assert fig.world_pose is w  # shared by every reader of this figure
    for a in (w.rotations, w.positions, w.end_sites, w.drawn_positions):
        assert not a.flags.writeable
    wr, wp = forward_kinematics(sk, fig.pose.rotations, fig.pose.root_position)
    np.testing.assert_array_equal(w.positions, wp)
    np.testing.assert_array_equal(w.end_sites, end_site_positions(sk, wr, wp))
    np.testing.assert_allclose(w.drawn_positions, 2.0 * wp + fig.placement, atol=1e-15)
    st.set_dof("adult", "l_elbow", 0, -1.0)
    moved = st.figure("adult")
    assert moved.world_pose is not w
    assert not np.allclose(moved.world_pose.positions, w.positions)


def test_a_hinge_turned_near_pi_goes_to_the_limit_constraints_chooses():
    """The knee allows [0°, 130°]. A turn of -179° about its axis lies 179° from 0° but only 51°
    from 130° around the circle: the studio used to clip it linearly to 0° (straight leg)
    while ``constraints.project_rotations`` (the IK solvers' limits) takes 130°. Both now
    agree, whichever way the rotation arrives (gizmo, slider)."""
    st = StudioState()
    sk = models.humanoid(stature=1.75, loa=2)
    add_on_ground(st, sk, x=0.0, figure_id="adult")
    j = sk.index("l_knee")
    for angle in (math.radians(-179.0), math.radians(181.0), math.radians(-175.0)):
        local = posing.rotation_from_angles(sk, j, [angle, 0.0, 0.0])
        rot = st.figure("adult").pose.rotations.copy()
        rot[j] = local
        expected = np.asarray(project_rotations(sk, rot)[0])[j]
        applied = st.set_joint_rotation("adult", j, local)
        assert abs(float(np.dot(applied, expected))) > 1.0 - 1e-12
        fig = st.figure("adult")
        assert math.isclose(fig.angles[j, 0], math.radians(130.0), abs_tol=1e-9)
        assert within_limits(sk, fig.pose.rotations).all()
        st.reset_pose("adult")
    # a slider value past the lower bound by more than half the circle: the nearer bound
    kept = st.set_dof("adult", j, 0, math.radians(-179.0))
    assert math.isclose(kept, math.radians(130.0), abs_tol=1e-9)
    # just below the lower bound: still the lower bound
    assert st.set_dof("adult", j, 0, math.radians(-5.0)) == 0.0


def test_studio_angles_are_the_constraints_coordinates():
    """One joint-coordinate engine: on joints the limits describe by Euler angles, the studio's
    angles rebuild the rotation through ``constraints.rotations_from_coordinates`` and are
    ``coordinates_from_rotations``' branch or the other Euler branch when that one is nearer
    the previous angles (here 0)."""
    from manikin.constraints import (
        MODE_EULER,
        coordinates_from_rotations,
        joint_modes,
        random_rotations,
        rotations_from_coordinates,
    )

    sk = models.humanoid(stature=1.75, loa=2)
    rot = random_rotations(sk, seed=5)
    ours = posing.all_angles(sk, rot)
    theirs = coordinates_from_rotations(sk, rot)
    euler = joint_modes(sk)[0] == MODE_EULER
    back = rotations_from_coordinates(sk, np.where(euler[:, None], ours, theirs))
    np.testing.assert_allclose(np.abs(np.sum(back * rot, axis=1)), 1.0, atol=1e-12)
    same = np.all(np.abs(np.angle(np.exp(1j * (ours - theirs)))) < 1e-9, axis=1)
    nearer = np.sum(ours ** 2, axis=1) < np.sum(theirs ** 2, axis=1)
    assert np.all((same | nearer)[euler])
    assert np.mean(same[euler]) > 0.9  # the other branch only near gimbal lock
