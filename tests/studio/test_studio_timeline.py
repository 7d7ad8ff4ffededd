"""The studio's timeline without a browser: the angle curves follow the interpolation method,
the chart's key and playhead lines, moving and deleting keys as one undo step each, the onion
skins' neighbouring keys and poses, and each figure playing on its own clock."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_figures import family

from manikin.studio.app import load_file_figure  # noqa: E402
from manikin.studio.body import body_shapes  # noqa: E402
from manikin.studio.scene import body_instances, figure_geometry  # noqa: E402
from manikin.studio.state import StudioError  # noqa: E402
from manikin.studio.timeline import (  # noqa: E402
    GHOST_INSET,
    Player,
    ghost_geometry,
    joint_curves,
    neighbour_keys,
    play,
    play_all,
    plot_data,
)

A, B = 1, 2
BVH = Path(__file__).parents[1] / "data" / "bvh" / "cmu_12_01_walk.bvh"


def keyed_elbow(st, angles_deg=(-20.0, -120.0, -40.0), times=(0.0, 1.0, 2.0)):
    for t, a in zip(times, angles_deg, strict=True):
        st.set_dof("adult", "l_elbow", 0, math.radians(a))
        st.set_key("adult", t)
    return st.figure("adult").skeleton.index("l_elbow")


def test_curves_pass_through_the_keys_and_follow_the_method():
    st = family()
    e = keyed_elbow(st)
    curves = {}
    for method in ("slerp", "step", "catmull_rom"):
        st.set_interpolation("adult", method)
        fig = st.figure("adult")
        t, deg = joint_curves(fig, e, st.keyed_clip("adult"), times=[0.0, 0.5, 1.0, 1.5, 2.0])
        assert deg.shape == (5, 1)
        np.testing.assert_allclose(deg[[0, 2, 4], 0], [-20.0, -120.0, -40.0], atol=1e-9)
        curves[method] = deg[:, 0]
    assert curves["slerp"][1] == pytest.approx(-70.0, abs=1e-9)  # halfway, one-axis hinge
    assert curves["step"][1] == pytest.approx(-20.0, abs=1e-9)  # holds the previous key
    assert abs(curves["catmull_rom"][1] - curves["slerp"][1]) > 1.0  # visibly another curve
    # a three-DOF joint gives three curves, unwrapped (no ±360° jump)
    fig = st.figure("adult")
    s = fig.skeleton.index("l_shoulder")
    st.set_dof("adult", "l_shoulder", 0, math.radians(170))
    st.set_key("adult", 1.0)
    t, deg = joint_curves(st.figure("adult"), s, st.keyed_clip("adult"))
    assert deg.shape == (len(t), 3) and np.max(np.abs(np.diff(deg, axis=0))) < 30.0


def test_curves_of_a_loaded_clip():
    st = family()
    fig, _ = load_file_figure(st, BVH, x=3.0)
    j = fig.skeleton.index("LeftUpLeg")
    t, deg = joint_curves(fig, j, None)
    assert len(t) <= 400 and t[0] == 0.0
    assert t[-1] == pytest.approx((fig.clip.n_frames - 1) * fig.clip.frame_time)
    assert np.ptp(deg) > 10.0  # the hip swings while walking
    with pytest.raises(StudioError, match="no keys or clip"):
        joint_curves(st.figure("dog"), 1, None)


def test_plot_data_lines_at_keys_selected_key_and_now():
    times = np.linspace(0.0, 2.0, 21)
    deg = np.stack([np.linspace(-10, 50, 21), np.zeros(21)], axis=1)
    data, series, (lo, hi) = plot_data(times, deg, ["X", "Y"], [0.0, 1.0], 1.0, 0.55)
    x = data[0]
    assert np.all(np.diff(x) >= 0) and all(len(d) == len(x) for d in data)
    assert [s["label"] for s in series] == ["time (s)", "X (°)", "Y (°)", "keys",
                                            "selected key", "now"]
    assert lo <= -10 - 5 and hi >= 50 + 5
    np.testing.assert_allclose(np.interp(0.55, x, data[1]), -10 + 60 * 0.55 / 2, atol=1e-9)

    def jumps(y):  # x where a line series goes from one side of the range to the other
        assert np.all((y < lo) | (y > hi))
        return sorted({float(x[i]) for i in np.flatnonzero(np.diff(y) != 0)})

    assert jumps(data[3]) == [0.0, 1.0]
    assert jumps(data[4]) == [1.0]
    assert jumps(data[5]) == [0.55]
    # at each mark the series has two points at the same x: a vertical segment
    i = int(np.flatnonzero(np.diff(data[5]) != 0)[0])
    assert x[i] == x[i + 1] == 0.55
    # no key selected, no keys: only the curves and the playhead
    data, series, _ = plot_data(times, deg[:, :1], ["X"], [], None, 0.0)
    assert [s["label"] for s in series] == ["time (s)", "X (°)", "keys", "now"]
    assert len(set(data[2])) == 1


def test_move_and_delete_keys_are_one_undo_step_each():
    st = family()
    with st.acting(A):
        keyed_elbow(st)
        before = st.figure("adult").keys
        assert st.move_key("adult", 1.0, 1.5) == 1.5
        assert [k.time for k in st.figure("adult").keys] == [0.0, 1.5, 2.0]
        moved = st.figure("adult").keys[1]
        assert moved.rotations is before[1].rotations  # the same pose, another time
        assert st.undo_label(A) == "move key 1.00 -> 1.50 s on Adult"
        with pytest.raises(StudioError, match="already at 2.000"):
            st.move_key("adult", 1.5, 2.0)
        with pytest.raises(StudioError, match="no key at 0.700"):
            st.move_key("adult", 0.7, 0.8)
        with pytest.raises(StudioError, match="finite number"):
            st.move_key("adult", 1.5, float("nan"))
        assert st.move_key("adult", 2.0, 3.0) == 3.0  # past the end: the length follows
        assert st.figure("adult").duration == 3.0
        st.delete_key("adult", 0.0)
    assert [k.time for k in st.figure("adult").keys] == [1.5, 3.0]
    assert st.undo(A).startswith("delete key at 0.00")
    assert st.undo(A) == "move key 2.00 -> 3.00 s on Adult"
    assert st.undo(A) == "move key 1.00 -> 1.50 s on Adult"
    assert [k.time for k in st.figure("adult").keys] == [0.0, 1.0, 2.0]
    assert st.figure("adult").keys == before  # the very same records back
    assert st.undo_label(B) is None


def test_neighbour_keys_and_ghost_poses():
    st = family()
    keyed_elbow(st)
    keys = st.figure("adult").keys
    assert neighbour_keys(keys, 0.5) == (keys[0], keys[1])
    assert neighbour_keys(keys, 1.0) == (keys[0], keys[2])  # a key at now is neither
    assert neighbour_keys(keys, 0.0) == (None, keys[1])
    assert neighbour_keys(keys, 2.5) == (keys[2], None)
    # the ghost of key 1 is the figure's own bones when it stands at key 1
    st.set_time("adult", 1.0)
    fig = st.figure("adult")
    _, bp, bq, _ = figure_geometry(fig)
    gp, gq, gs = ghost_geometry(st.figure("adult"), keys[1])  # no body shapes: bones
    np.testing.assert_allclose(gp, bp, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.sum(gq * bq, axis=1)), 1.0, atol=1e-6)
    shapes = body_shapes(fig.skeleton)
    wq, wp, ws = body_instances(fig, shapes)
    gp_, gq_, gs_ = ghost_geometry(fig, keys[1], shapes)  # the body's ellipsoids, inset
    np.testing.assert_allclose(gp_, wp, atol=1e-6)
    np.testing.assert_allclose(np.abs(np.sum(gq_ * wq, axis=1)), 1.0, atol=1e-6)
    np.testing.assert_allclose(gs_, ws * GHOST_INSET, rtol=1e-6)
    st.set_time("adult", 0.5)
    gp2, _, _ = ghost_geometry(st.figure("adult"), keys[1])
    np.testing.assert_array_equal(gp2, gp)  # the ghost does not follow the current pose
    assert st.onion("adult") is False
    st.set_onion("adult", True)
    assert st.onion("adult") and not st.onion("child")


def test_each_figure_plays_on_its_own_and_play_all():
    st = family()
    keyed_elbow(st)
    for t in (0.0, 1.0):
        st.set_key("child", t)
    fig, _ = load_file_figure(st, BVH, x=3.0)
    st.set_time("adult", 0.0)
    st.set_time("child", 0.5)
    player = Player(st)
    play(st, "adult")
    play(st, fig.id)
    assert st.playing() == {"adult", fig.id}
    player.advance(0.25)
    assert st.figure("adult").time == pytest.approx(0.25)
    assert st.figure("child").time == 0.5  # not playing: stays
    frames = st.figure(fig.id).frame
    assert frames == int(0.25 / fig.clip.frame_time + 1e-9)
    play(st, "adult", False)
    play(st, "child")
    player.advance(0.25)
    assert st.figure("adult").time == pytest.approx(0.25)
    assert st.figure("child").time == pytest.approx(0.75)
    assert st.figure(fig.id).frame > frames
    # a non-looping figure stops at its end; play again starts over
    player.advance(5.0)
    assert st.figure("child").time == st.figure("child").duration
    assert "child" not in st.playing()
    play(st, "child")
    assert st.figure("child").time == 0.0
    with pytest.raises(StudioError, match="no keys or clip"):
        st.set_playing("dog", True)
    # play all / pause all skip figures without keys and another user's avatar
    st.claim("child", B, "bea")
    with st.acting(A):
        assert play_all(st, False) == ["adult", fig.id]
    assert st.playing() == {"child"}
    with st.acting(A):
        assert sorted(play_all(st, True)) == sorted(["adult", fig.id])
    assert st.playing() == {"adult", "child", fig.id}
    st.remove_figure(fig.id)
    assert st.playing() == {"adult", "child"}
