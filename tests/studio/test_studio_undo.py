"""Undo and redo without a browser: per user, one step per drag, only what the step changed,
and never another user's edit."""

from __future__ import annotations

import numpy as np
import pytest
from helpers.studio_figures import family

from manikin.studio.state import StudioError  # noqa: E402

A, B = 1, 2  # two users


def test_undo_redo_pose_keys_library_and_figures():
    st = family()
    elbow = st.figure("adult").skeleton.index("l_elbow")
    rest = st.figure("adult").pose.rotations.copy()
    with st.acting(A):
        st.set_dof("adult", "l_elbow", 0, -0.8)
    assert st.undo_label(A) == "turn l_elbow of Adult"
    assert st.undo_label(B) is None
    assert st.undo(A) == "turn l_elbow of Adult"
    np.testing.assert_array_equal(st.figure("adult").pose.rotations, rest)
    assert st.figure("adult").angles[elbow, 0] == 0.0
    assert st.redo_label(A) == "turn l_elbow of Adult"
    st.redo(A)
    assert st.figure("adult").angles[elbow, 0] == pytest.approx(-0.8)
    with pytest.raises(StudioError, match="nothing to redo"):
        st.redo(A)
    with st.acting(A):
        st.set_key("adult", 0.5)
        st.save_named_pose("bent", "adult")
        st.remove_figure("dog")
    assert [st.undo_label(A)] == ["remove Dog"]
    st.undo(A)
    assert st.figure("dog").name == "Dog"
    assert st.undo(A) == "save pose bent" and st.pose_names() == []
    assert st.undo(A) == "set key at 0.50 s on Adult" and st.figure("adult").keys == ()
    st.redo(A)
    assert [k.time for k in st.figure("adult").keys] == [0.5]
    # a new edit clears the redo stack
    with st.acting(A):
        st.set_dof("adult", "l_elbow", 0, -0.3)
    assert st.redo_label(A) is None


def test_one_step_per_drag_and_quick_slider_updates_merge():
    st = family()
    st.begin_step(A, "ring drag")
    with st.acting(A):
        for v in np.linspace(0, -1.0, 12):
            st.set_dof("adult", "l_elbow", 0, float(v))
    st.end_step(A)
    with st.acting(A):
        for v in (0.1, 0.2, 0.3):  # a slider thumb: many updates, one step
            st.set_dof("adult", "l_knee", 0, v)
    assert st.undo(A) == "turn l_knee of Adult"
    assert st.figure("adult").angles[st.figure("adult").skeleton.index("l_knee"), 0] == 0.0
    assert st.undo(A) == "ring drag"
    assert np.all(st.figure("adult").angles == 0.0)
    with pytest.raises(StudioError, match="nothing to undo"):
        st.undo(A)


def test_my_undo_never_undoes_another_users_edit():
    st = family()
    sk = st.figure("adult").skeleton
    with st.acting(A):
        st.set_dof("adult", "l_elbow", 0, -0.8)
    with st.acting(B):
        st.set_dof("adult", "r_knee", 0, 0.9)
    st.undo(A)  # A's elbow goes back, B's knee stays
    fig = st.figure("adult")
    assert fig.angles[sk.index("l_elbow"), 0] == 0.0
    assert fig.angles[sk.index("r_knee"), 0] == pytest.approx(0.9)
    st.redo(A)
    with st.acting(B):  # B moves the joint A turned: A's undo would overwrite it
        st.set_dof("adult", "l_elbow", 0, -0.2)
    before = st.figure("adult")
    with pytest.raises(StudioError, match="l_elbow of Adult has been moved since"):
        st.undo(A)
    assert st.figure("adult") is before  # nothing changed
    assert st.undo(B) == "turn l_elbow of Adult"
    assert st.figure("adult").angles[sk.index("l_elbow"), 0] == pytest.approx(-0.8)


def test_time_and_frames_are_not_undo_steps():
    st = family()
    with st.acting(A):
        st.set_key("adult", 0.0)
        st.set_time("adult", 1.0)
    assert st.undo_label(A) == "set key at 0.00 s on Adult"
