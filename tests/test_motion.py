"""``Motion``: construction into private read-only float64 arrays, errors naming the field,
frames, fps and duration, poses by frame index, world positions, resampling, and round trips
through a file and through a keyed clip."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import manikin
from manikin import EndSite, Joint, Motion, Skeleton
from manikin.animation import Clip
from manikin.errors import ManikinError, ShapeError
from manikin.io import formats
from manikin.io.bvh import format_bvh, parse_bvh
from manikin.kinematics import end_site_positions, forward_kinematics
from manikin.rotations import quat_from_axis_angle, quat_slerp


def arm() -> Skeleton:
    """A free root, a shoulder (ball) and an elbow (hinge) with a hand end site; metres."""
    return Skeleton([Joint("root", None, (0, 1.0, 0), kind="free"),
                     Joint("shoulder", "root", (0.2, 0.4, 0), kind="ball"),
                     Joint("elbow", "shoulder", (0.3, 0, 0), kind="hinge", axes="Z")],
                    [EndSite("hand", "elbow", (0.25, 0, 0))], "arm")


def swing(T: int = 7, frame_time: float = 0.1) -> Motion:
    """The arm bending its elbow and turning its shoulder, the root walking along +X."""
    sk = arm()
    t = np.linspace(0.0, 1.0, T)
    rot = np.tile([1.0, 0, 0, 0], (T, 3, 1))
    rot[:, 1] = quat_from_axis_angle(np.tile([0.0, 1.0, 0.0], (T, 1)), 0.8 * t)
    rot[:, 2] = quat_from_axis_angle(np.tile([0.0, 0.0, 1.0], (T, 1)), 1.5 * t)
    root = np.stack([0.5 * t, 1.0 + 0.0 * t, 0.0 * t], axis=1)
    return Motion(sk, rot, root, frame_time=frame_time, name="swing")


# ---- construction ----------------------------------------------------------------------------
def test_arrays_become_float64_and_the_frame_time_a_float():
    sk = arm()
    rot = np.tile(np.array([1, 0, 0, 0], dtype=np.float32), (4, 3, 1))
    m = Motion(sk, rot, np.zeros((4, 3), dtype=np.int64), frame_time=1)
    assert m.rotations.dtype == m.root_positions.dtype == np.float64
    assert m.rotations.flags.c_contiguous and m.translations is None
    assert type(m.frame_time) is float and m.frame_time == 1.0
    assert Motion(sk, rot, np.zeros((4, 3))).frame_time == pytest.approx(1 / 30)  # the default


def test_motion_keeps_private_read_only_arrays():
    sk = Skeleton([Joint("a", None, kind="free"), Joint("b", "a", (0, 1, 0))])
    rot = np.tile([1.0, 0, 0, 0], (3, 2, 1))
    root = np.zeros((3, 3))
    motion = manikin.Motion(sk, rot, root, frame_time=0.1)
    rot[:, 1] = [0.0, 1.0, 0, 0]  # the caller's array changes; the motion must not
    root[:] = 5.0
    np.testing.assert_array_equal(motion.rotations[:, 1], np.tile([1.0, 0, 0, 0], (3, 1)))
    np.testing.assert_array_equal(motion.root_positions, 0.0)
    with pytest.raises(ValueError):
        motion.rotations[0, 0, 0] = 2.0


def test_translations_are_copied_and_read_only_too():
    sk = arm()
    tr = np.tile(sk.offsets, (2, 1, 1))
    m = Motion(sk, np.tile([1.0, 0, 0, 0], (2, 3, 1)), np.zeros((2, 3)), tr)
    tr[:] = 9.0
    np.testing.assert_array_equal(m.translations[1], sk.offsets)
    assert not m.translations.flags.writeable
    assert not np.shares_memory(m.translations, tr)


def test_a_motion_is_frozen():
    m = swing()
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.frame_time = 0.5


# ---- errors name the field -------------------------------------------------------------------
@pytest.mark.parametrize("rotations, root, translations, message", [
    ((2, 2, 4), (2, 3), None, r"rotations: expected \(T, 3, 4\), got \(2, 2, 4\)"),
    ((3, 4), (1, 3), None, r"rotations: expected \(T, 3, 4\), got \(3, 4\)"),
    ((2, 3, 3), (2, 3), None, r"rotations: expected \(T, 3, 4\), got \(2, 3, 3\)"),
    ((2, 3, 4), (3, 3), None, r"root_positions: expected \(2, 3\), got \(3, 3\)"),
    ((2, 3, 4), (3,), None, r"root_positions: expected \(2, 3\), got \(3,\)"),
    ((2, 3, 4), (2, 3), (2, 2, 3), r"translations: expected \(2, 3, 3\), got \(2, 2, 3\)"),
])
def test_bad_shapes_name_the_field_and_the_expected_shape(rotations, root, translations,
                                                          message):
    with pytest.raises(ShapeError, match=message):
        Motion(arm(), np.zeros(rotations), np.zeros(root),
               None if translations is None else np.zeros(translations))


@pytest.mark.parametrize("frame_time", [0.0, -0.1, math.nan, math.inf])
def test_a_frame_time_that_is_not_a_positive_number_is_refused(frame_time):
    with pytest.raises(ShapeError, match="frame_time: expected a positive number of seconds"):
        Motion(arm(), np.tile([1.0, 0, 0, 0], (2, 3, 1)), np.zeros((2, 3)),
               frame_time=frame_time)


def test_shape_errors_are_manikin_errors_and_value_errors():
    with pytest.raises(ManikinError):
        Motion(arm(), np.zeros((2, 2, 4)), np.zeros((2, 3)))
    with pytest.raises(ValueError):
        Motion(arm(), np.zeros((2, 2, 4)), np.zeros((2, 3)))


# ---- frames, fps, duration, poses ------------------------------------------------------------
def test_frames_fps_and_duration():
    m = swing(T=7, frame_time=0.1)
    assert m.n_frames == 7
    assert m.fps == pytest.approx(10.0)
    assert m.duration == pytest.approx(0.6)  # from the first frame to the last
    one = Motion.rest(arm())
    assert one.n_frames == 1 and one.duration == 0.0
    none = Motion(arm(), np.zeros((0, 3, 4)), np.zeros((0, 3)))  # a skeleton-only BVH file
    assert none.n_frames == 0 and none.duration == 0.0


def test_pose_by_frame_counts_from_the_end_and_is_a_copy():
    m = swing()
    p = m.pose(-1)
    np.testing.assert_array_equal(p.rotations, m.rotations[6])
    np.testing.assert_array_equal(p.root_position, m.root_positions[6])
    p.rotations[:] = 0.0  # the pose is the caller's to change
    assert np.all(m.rotations[6, :, 0] != 0.0)
    np.testing.assert_array_equal(m.pose(2).rotations, m.rotations[2])


@pytest.mark.parametrize("frame", [7, -8, 100])
def test_pose_out_of_range_says_how_many_frames_there_are(frame):
    with pytest.raises(IndexError, match=rf"frame {frame} out of range: the motion has 7 "
                                         r"frames \(0\.\.6\)"):
        swing(T=7).pose(frame)


def test_rest_is_one_frame_of_the_rest_pose():
    sk = arm()
    m = Motion.rest(sk, name="still")
    rest = sk.rest_pose()
    assert m.name == "still" and m.skeleton is sk
    np.testing.assert_array_equal(m.rotations[0], rest.rotations)
    np.testing.assert_array_equal(m.root_positions[0], rest.root_position)


def test_world_and_positions_are_forward_kinematics_of_every_frame():
    m = swing()
    wr, wp = forward_kinematics(m.skeleton, m.rotations, m.root_positions)
    mr, mp = m.world()
    np.testing.assert_array_equal(mr, wr)
    np.testing.assert_array_equal(mp, wp)
    np.testing.assert_array_equal(m.positions(), wp)
    with_sites = m.positions(end_sites=True)
    assert with_sites.shape == (7, 4, 3)
    np.testing.assert_array_equal(with_sites[:, 3], end_site_positions(m.skeleton, wr, wp)[:, 0])
    # the bones keep their lengths in every frame: elbow to hand 0.25 m
    np.testing.assert_allclose(np.linalg.norm(with_sites[:, 3] - wp[:, 2], axis=1), 0.25)


# ---- resampling ------------------------------------------------------------------------------
def test_resample_down_keeps_every_other_frame_exactly():
    m = swing(T=7, frame_time=0.1)
    half = formats.resample(m, 5.0)
    assert half.n_frames == 4 and half.fps == pytest.approx(5.0)
    assert half.duration == pytest.approx(m.duration)
    np.testing.assert_allclose(half.rotations, m.rotations[::2], atol=1e-12)
    np.testing.assert_allclose(half.root_positions, m.root_positions[::2], atol=1e-12)


def test_resample_up_puts_slerp_and_lerp_halfway_between_frames():
    m = swing(T=7, frame_time=0.1)
    double = formats.resample(m, 20.0)
    assert double.n_frames == 13 and double.duration == pytest.approx(m.duration)
    np.testing.assert_allclose(double.rotations[::2], m.rotations, atol=1e-12)
    np.testing.assert_allclose(double.rotations[1::2],
                               quat_slerp(m.rotations[:-1], m.rotations[1:], 0.5), atol=1e-12)
    np.testing.assert_allclose(double.root_positions[1::2],
                               0.5 * (m.root_positions[:-1] + m.root_positions[1:]), atol=1e-12)


def test_resample_of_one_frame_changes_only_the_frame_time():
    m = Motion.rest(arm())
    again = formats.resample(m, 60.0)
    assert again.n_frames == 1 and again.fps == pytest.approx(60.0)
    np.testing.assert_array_equal(again.rotations, m.rotations)


@pytest.mark.parametrize("fps", [0, -30, math.nan, "30"])
def test_resample_refuses_a_bad_fps(fps):
    with pytest.raises(ManikinError, match="fps must be a positive number"):
        formats.resample(swing(), fps)


# ---- round trips -----------------------------------------------------------------------------
def test_bvh_text_round_trip_keeps_frames_fps_and_positions():
    m = swing(T=7, frame_time=0.01)
    back = parse_bvh(format_bvh(m))
    assert back.n_frames == m.n_frames
    assert back.frame_time == pytest.approx(m.frame_time, rel=1e-12)
    assert back.skeleton.names == m.skeleton.names
    np.testing.assert_allclose(back.positions(end_sites=True), m.positions(end_sites=True),
                               atol=1e-12)


def test_clip_round_trip_keys_every_frame_and_bakes_them_back():
    m = swing(T=7, frame_time=0.1)
    clip = Clip.from_motion(m)
    assert clip.duration == pytest.approx(m.duration)
    back = clip.bake(fps=m.fps)
    assert back.n_frames == m.n_frames and back.frame_time == pytest.approx(m.frame_time)
    np.testing.assert_allclose(back.positions(end_sites=True), m.positions(end_sites=True),
                               atol=1e-12)


def test_a_skeleton_as_a_motion_is_its_rest_pose():
    sk = arm()
    m = formats.to_motion(sk)
    assert isinstance(m, Motion) and m.n_frames == 1 and m.name == "arm"
    assert formats.to_motion(m) is m
    with pytest.raises(ManikinError, match="expected a Motion or a Skeleton, got int"):
        formats.to_motion(3)
