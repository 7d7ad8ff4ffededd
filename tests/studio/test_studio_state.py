"""The studio's state, posing, persistence and safety rules, without a browser."""

from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
from helpers.studio_figures import family, make_dog, make_humanoid

from manikin.studio import posing  # noqa: E402
from manikin.studio.app import Studio, StudioConfigError  # noqa: E402
from manikin.studio.gate import is_local_host  # noqa: E402
from manikin.studio.persistence import SCENE_FILE, load_project, save_project  # noqa: E402
from manikin.studio.scene import display_points, figure_geometry, quat_from_z_to  # noqa: E402
from manikin.studio.state import StudioError, StudioState  # noqa: E402


def test_angles_round_trip_every_joint_kind():
    sk = make_humanoid()
    rng = np.random.default_rng(1)
    for j in range(len(sk.names)):
        n = int(sk.n_axes[j]) if sk.kinds[j] != "fixed" else 0
        a = np.zeros(3)
        a[:n] = rng.uniform(-1.2, 1.2, n)
        a[1] = a[1] * 0.8 if n == 3 else a[1]  # keep Tait-Bryan away from gimbal lock
        q = posing.rotation_from_angles(sk, j, a)
        back = posing.angles_from_rotations(sk, [j], q, a)[0]
        np.testing.assert_allclose(back, a, atol=1e-9, err_msg=sk.names[j])


def test_angles_follow_previous_branch():
    sk = make_humanoid()
    j = sk.index("l_knee")  # hinge: 170° then 190° must give 190°, not -170°
    q = posing.rotation_from_angles(sk, j, [math.radians(190), 0, 0])
    got = posing.angles_from_rotations(sk, [j], q, [math.radians(170), 0, 0])[0]
    assert math.isclose(got[0], math.radians(190), abs_tol=1e-9)


def test_set_dof_stops_at_the_limit_and_changes_the_pose():
    st = family()
    before = st.figure("adult").pose.rotations.copy()
    kept = st.set_dof("adult", "l_elbow", 0, -3.0)
    assert math.isclose(kept, math.radians(-150), abs_tol=1e-12)
    fig = st.figure("adult")
    j = fig.skeleton.index("l_elbow")
    assert not np.allclose(fig.pose.rotations[j], before[j])
    np.testing.assert_allclose(fig.pose.rotations[j],
                               posing.rotation_from_angles(fig.skeleton, j, fig.angles[j]))
    # limits off: the value is kept as given
    assert math.isclose(st.set_dof("adult", "l_elbow", 0, -3.0, limits=False), -3.0)


def test_set_joint_rotation_is_projected_onto_the_joint():
    st = family()
    sk = st.figure("adult").skeleton
    j = sk.index("l_knee")  # hinge about X, 0..150°
    from manikin.rotations.quaternion import quat_from_axis_angle

    q = quat_from_axis_angle(np.array([0.3, 0.0, 1.0]), -1.0)  # mostly off-axis, negative
    applied = st.set_joint_rotation("adult", j, q)
    assert math.isclose(st.figure("adult").angles[j, 0], 0.0, abs_tol=1e-12)
    np.testing.assert_allclose(abs(applied[0]), 1.0, atol=1e-12)


def test_commands_reject_bad_input_with_clear_errors():
    st = family()
    with pytest.raises(StudioError, match="unknown figure 'nope'"):
        st.set_dof("nope", "l_elbow", 0, 0.1)
    with pytest.raises(StudioError, match="no rotational DOF 1"):
        st.set_dof("adult", "l_elbow", 1, 0.1)
    with pytest.raises(StudioError, match="finite"):
        st.set_dof("adult", "l_elbow", 0, float("nan"))
    with pytest.raises(Exception, match="Valid names"):
        st.select(1, "adult", "l_elbw")


def test_selection_is_per_client():
    st = family()
    st.select(1, "adult", "l_elbow")
    st.select(2, "dog", "tail")
    assert st.selection(1).joint == st.figure("adult").skeleton.index("l_elbow")
    assert st.selection(2).figure_id == "dog"
    st.remove_figure("dog")
    assert st.selection(2) is None and st.selection(1) is not None


def test_listeners_hear_which_figure_changed():
    st = family()
    heard = []
    st.add_listener(heard.append)
    st.set_dof("child", "neck", 1, 0.3)
    assert heard == [{"child"}]


def test_bones_point_from_parent_to_child():
    st = family()
    fig = st.figure("adult")
    jp, bp, bq, bs = figure_geometry(fig)
    from manikin.rotations.quaternion import quat_apply

    tips = bp + quat_apply(bq, np.array([0.0, 0.0, 1.0])) * bs[:, 2:3]
    kids = np.flatnonzero(fig.skeleton.parents >= 0)
    np.testing.assert_allclose(tips[: len(kids)], jp[kids], atol=1e-9)
    d = np.array([[0, 0, -1.0], [1.0, 0, 0]])
    np.testing.assert_allclose(quat_apply(quat_from_z_to(d), np.array([0, 0, 1.0])), d,
                               atol=1e-12)


def test_figures_stand_on_the_ground_side_by_side():
    st = family()
    xs = []
    for fig in st.figures():
        jp, ep, _ = display_points(fig)
        assert abs(min(jp[:, 1].min(), ep[:, 1].min())) < 1e-9  # lowest point on y = 0
        xs.append(jp[:, 0].mean())
    assert xs == sorted(xs) and min(np.diff(xs)) > 0.8


def test_project_round_trip_is_exact(tmp_path):
    st = family()
    st.set_dof("adult", "l_shoulder", 0, 0.123456789012345)
    st.set_dof("dog", "tail", 1, -0.7)
    st.set_root_position("child", [0.1, 0.2, 0.3])
    save_project(st, tmp_path)
    assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    st2 = StudioState()
    assert load_project(st2, tmp_path)
    assert [f.id for f in st2.figures()] == [f.id for f in st.figures()]
    for a, b in zip(st.figures(), st2.figures(), strict=True):
        assert a.skeleton.names == b.skeleton.names
        np.testing.assert_array_equal(a.skeleton.offsets, b.skeleton.offsets)
        np.testing.assert_array_equal(a.skeleton.lower, b.skeleton.lower)
        np.testing.assert_array_equal(a.pose.rotations, b.pose.rotations)
        np.testing.assert_array_equal(a.pose.root_position, b.pose.root_position)
        np.testing.assert_array_equal(a.angles, b.angles)
        np.testing.assert_array_equal(a.placement, b.placement)
        assert a.color == b.color and a.name == b.name


def test_clip_saved_beside_the_scene(tmp_path):
    from manikin.motion import Motion

    sk = make_dog()
    rng = np.random.default_rng(0)
    rot = rng.normal(size=(5, len(sk.names), 4))
    rot /= np.linalg.norm(rot, axis=-1, keepdims=True)
    clip = Motion(sk, rot, rng.normal(size=(5, 3)), frame_time=0.04)
    st = StudioState()
    st.add_figure(sk, clip=clip, figure_id="walker")
    st.set_frame("walker", 3)
    save_project(st, tmp_path)
    st2 = StudioState()
    load_project(st2, tmp_path)
    f = st2.figure("walker")
    np.testing.assert_array_equal(f.clip.rotations, clip.rotations)
    assert f.frame == 3 and f.clip.frame_time == 0.04
    np.testing.assert_array_equal(f.pose.rotations, clip.rotations[3])


def test_local_hosts():
    assert is_local_host("127.0.0.1") and is_local_host("localhost") and is_local_host("::1")
    assert not is_local_host("0.0.0.0") and not is_local_host("192.168.1.4")
    assert not is_local_host("example.org")


def test_every_bind_has_a_token_unless_a_local_one_opts_out():
    assert Studio(host="0.0.0.0").token  # generated
    assert Studio(host="0.0.0.0", token="given-token-1").token == "given-token-1"
    assert Studio(host="127.0.0.1").token  # like Jupyter: local binds too
    assert Studio(host="127.0.0.1", open_access=True).token is None
    with pytest.raises(StudioConfigError, match="loopback"):
        Studio(host="0.0.0.0", open_access=True)
    with pytest.raises(StudioConfigError, match="must not be empty"):
        Studio(host="0.0.0.0", token="")
    with pytest.raises(StudioConfigError, match="at least 8"):
        Studio(host="0.0.0.0", token="abc")


def test_bvh_file_loads_as_an_animated_figure(tmp_path):
    from pathlib import Path

    from manikin.io.bvh import load_bvh
    from manikin.studio.app import load_file_figure

    path = Path(__file__).parent.parent / "data" / "bvh" / "cmu_12_01_walk.bvh"
    st = family()
    fig, note = load_file_figure(st, path, x=3.0)
    ref = load_bvh(path)
    assert fig.clip.n_frames == ref.n_frames and "file units tall" in note
    np.testing.assert_array_equal(fig.pose.rotations, ref.rotations[0])
    jp, ep, _ = display_points(fig)
    assert 1.5 < max(jp[:, 1].max(), ep[:, 1].max()) < 1.9  # drawn at human size
    assert st.set_frame(fig.id, ref.n_frames + 2) == 2  # frames wrap
    np.testing.assert_array_equal(st.figure(fig.id).pose.rotations, ref.rotations[2])
    save_project(st, tmp_path)
    st2 = StudioState()
    load_project(st2, tmp_path)
    np.testing.assert_array_equal(st2.figure(fig.id).clip.rotations, ref.rotations)
    assert st2.figure(fig.id).display_scale == fig.display_scale


def test_unknown_file_kind_is_refused(tmp_path):
    from manikin.studio.app import load_file_figure

    p = tmp_path / "model.obj"
    p.write_text("v 0 0 0\n")
    with pytest.raises(StudioConfigError, match=r"model.obj: cannot load \.obj"):
        load_file_figure(StudioState(), p, x=0.0)


@pytest.mark.parametrize("limits", [False, True])
def test_ball_drag_turns_the_parent_towards_the_pointer(limits):
    from manikin.rotations.quaternion import quat_apply, quat_from_axis_angle
    from manikin.studio.interaction import BallDrag

    st = family()
    fig = st.figure("adult")
    sk = fig.skeleton
    elbow, shoulder = sk.index("l_elbow"), sk.index("l_shoulder")
    jp, _, _ = display_points(fig)
    bone = jp[elbow] - jp[shoulder]
    turn = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), math.radians(-120))  # arm down+in
    pointer = jp[shoulder] + quat_apply(turn, bone) * 1.3  # length does not matter
    drag = BallDrag(st, limits=lambda: limits)
    drag.drag("adult", elbow, "start", jp[elbow], jp[elbow])
    drag.drag("adult", elbow, "update", jp[elbow], pointer)
    drag.drag("adult", elbow, "end", jp[elbow], pointer)
    jp2, _, _ = display_points(st.figure("adult"))
    got = (jp2[elbow] - jp2[shoulder]) / np.linalg.norm(bone)
    want = (pointer - jp[shoulder]) / np.linalg.norm(pointer - jp[shoulder])
    angles = st.figure("adult").angles[shoulder]
    if limits:  # -120° about Z is past the shoulder's ±90°: it stops on the limit
        assert np.isclose(angles[0], math.radians(-90), atol=1e-9)
        assert np.dot(got, want) < np.cos(math.radians(20))
    else:
        np.testing.assert_allclose(got, want, atol=1e-9)


def test_ring_drag_sweeps_the_angle_around_the_axis():
    from manikin.studio.interaction import JointRings, dof_frames

    st = family()
    fig = st.figure("adult")
    j = fig.skeleton.index("l_shoulder")  # ZXY ball: DOF 0 turns about Z, facing the camera
    st.select(7, "adult", j)

    class _Client:  # the rings only read the id and never draw in this test
        client_id = 7

    rings = JointRings(_Client(), st)
    jp, _, wr = display_points(fig)
    _, axis = dof_frames(fig, j, wr)[0]
    center = jp[j]
    camera = center + 4.0 * axis
    e1 = np.cross(axis, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    point = [center + 0.2 * (math.cos(u) * e1 + math.sin(u) * e2) for u in (0.0, 0.4, 0.8)]
    rings.drag(0, "start", point[0], point[0], camera)
    rings.drag(0, "update", point[0], point[1], camera)
    kept = rings.drag(0, "end", point[0], point[2], camera)
    assert math.isclose(kept, 0.8, abs_tol=1e-9)
    assert math.isclose(st.figure("adult").angles[j, 0], 0.8, abs_tol=1e-9)


def test_hanim_file_loads_with_its_clip():
    from pathlib import Path

    from manikin.io.hanim import load_hanim
    from manikin.studio.app import load_file_figure

    path = Path(__file__).parent.parent / "data" / "hanim" / "JoeHAnimKick1a.x3dv"
    st = StudioState()
    fig, note = load_file_figure(st, path, x=0.0)
    ref = load_hanim(path)
    assert fig.skeleton.names == ref.skeleton.names and fig.clip.n_frames == ref.n_frames
    assert note == ""  # H-Anim is metres: drawn as is
    jp, ep, _ = display_points(fig)
    assert abs(min(jp[:, 1].min(), ep[:, 1].min() if len(ep) else 9)) < 1e-9


def test_autosave_writes_edits_without_an_explicit_save(tmp_path):
    from manikin.studio.persistence import Autosaver

    st = family()
    saver = Autosaver(st, tmp_path, interval=0.05)
    try:
        st.set_dof("adult", "neck", 1, 0.25)
        deadline = time.time() + 20
        while time.time() < deadline:
            if (tmp_path / SCENE_FILE).exists():
                st2 = StudioState()
                load_project(st2, tmp_path)
                if np.array_equal(st2.figure("adult").angles, st.figure("adult").angles):
                    break
            time.sleep(0.05)
        else:
            raise AssertionError("the autosave never wrote the edit")
        assert saver.saves >= 1 and saver.last_error is None
    finally:
        saver.stop()


def test_concurrent_edits_keep_pose_and_angles_consistent():
    import threading

    st = family()
    sk = st.figure("adult").skeleton
    joints = [j for j in range(len(sk.names)) if sk.n_axes[j] > 0][:8]

    def hammer(seed):
        rng = np.random.default_rng(seed)
        for _ in range(150):
            j = int(rng.choice(joints))
            st.set_dof("adult", j, int(rng.integers(sk.n_axes[j])), float(rng.uniform(-2, 2)))

    threads = [threading.Thread(target=hammer, args=(s,)) for s in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    fig = st.figure("adult")
    for j in joints:
        np.testing.assert_allclose(fig.pose.rotations[j],
                                   posing.rotation_from_angles(sk, j, fig.angles[j]), atol=1e-12)
        n = int(sk.n_axes[j])
        assert np.all(fig.angles[j, :n] >= sk.lower[j, :n] - 1e-12)
        assert np.all(fig.angles[j, :n] <= sk.upper[j, :n] + 1e-12)
