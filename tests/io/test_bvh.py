"""BVH reader / writer against Blender's positions for real files, round trips and conventions.

Tolerance for the Blender comparison: 1e-6 of the rest-pose size, the largest extent of the
rest pose's bounding box (joints and end sites). For Y-up files that is the height; for the
Z-up pybvh files it is the stature along Z (the Y extent would be a few centimetres there).
Blender stores float32, which limits the agreement to a few 1e-7 of the size.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import manikin
from manikin import EndSite, Joint, Motion, Skeleton
from manikin.io.bvh import (
    _channels_from_quat,
    _quat_from_channels,
    format_bvh,
    load_bvh,
    parse_bvh,
    save_bvh,
)
from manikin.kinematics import end_site_positions

DATA = Path(__file__).resolve().parents[1] / "data" / "bvh"
FILES = sorted(p.name for p in DATA.glob("*.bvh"))
ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]

_cache: dict[str, Motion] = {}


def motion_of(name: str) -> Motion:
    if name not in _cache:
        _cache[name] = load_bvh(DATA / name)
    return _cache[name]


def reference(name: str) -> dict:
    return json.loads((DATA / "reference_positions" / (name[:-4] + ".blender.json")).read_text())


def rest_size(sk: Skeleton) -> float:
    pose = sk.rest_pose()
    wr, wp = manikin.forward_kinematics(sk, pose.rotations, pose.root_position)
    pts = np.concatenate([wp, end_site_positions(sk, wr, wp)]) if sk.end_site_names else wp
    return float((pts.max(0) - pts.min(0)).max())


def all_positions(m: Motion) -> tuple[np.ndarray, list[str]]:
    wr, wp = m.world()
    names = list(m.skeleton.names) + list(m.skeleton.end_site_names)
    if m.skeleton.end_site_names:
        wp = np.concatenate([wp, end_site_positions(m.skeleton, wr, wp)], axis=1)
    return wp, names


def test_data_folder_is_complete():
    assert len(FILES) >= 11
    for name in FILES:
        assert (DATA / "reference_positions" / (name[:-4] + ".blender.json")).is_file()
    assert (DATA / "licenses").is_dir() and (DATA / "README.md").is_file()
    total = sum(p.stat().st_size for p in DATA.rglob("*") if p.is_file())
    assert total < 6_000_000


@pytest.mark.parametrize("name", FILES)
def test_matches_blender(name):
    m = motion_of(name)
    ref = reference(name)
    pos, names = all_positions(m)
    col = {n: k for k, n in enumerate(names)}
    tol = 1e-6 * rest_size(m.skeleton)
    n_points = 0
    for frame, joints in ref.items():
        f = int(frame)
        for joint, xyz in joints.items():
            assert joint in col, f"{name}: {joint} missing"
            np.testing.assert_allclose(pos[f, col[joint]], xyz, rtol=0, atol=tol,
                                       err_msg=f"{name} frame {f} {joint}")
            n_points += 1
    # every joint is in the reference, and every end site except zero-length ones
    some = next(iter(ref.values()))
    assert set(m.skeleton.names) <= set(some)
    sk = m.skeleton
    nonzero = {n for n, o in zip(sk.end_site_names, sk.end_site_offsets, strict=True)
               if np.any(o != 0)}
    assert {k for k in some if k not in sk.names} == nonzero
    assert n_points == sum(len(v) for v in ref.values())


def test_file_facts_from_the_data_readme():
    # joints (incl. root, without End Sites), end sites, frames, frame time as listed
    facts = {
        "cmu_12_01_walk.bvh": (31, 7, 524, 0.0083333),
        "cmu_131_02_maxfriendly.bvh": (31, 7, 1247, 0.0083333),
        "fairmotion_sinusoidal.bvh": (4, 0, 120, 0.016666666666666666),
        "pybvh_standard_skeleton.bvh": (24, 5, 1, 0.008333),
        "pybvh_bvh_test3_fingers.bvh": (60, 13, 100, 0.008333),
        "pybvh_rotation_first_root.bvh": (4, 2, 4, 0.04),
    }
    for name, (j, e, t, ft) in facts.items():
        m = motion_of(name)
        assert (len(m.skeleton.names), len(m.skeleton.end_site_names), m.n_frames) == (j, e, t)
        assert m.frame_time == ft
        assert m.rotations.shape == (t, j, 4) and m.root_positions.shape == (t, 3)
        assert m.translations is None
        assert m.skeleton.dof == 3 * j + 3


def test_skeleton_mapping_and_metadata():
    m = motion_of("pybvh_rotation_first_root.bvh")
    sk = m.skeleton
    assert sk.names == ("Hips", "Spine", "Head", "LeftLeg")
    assert sk.kinds == ("free", "ball", "ball", "ball")
    assert [j.axes for j in sk.joints] == ["ZXY", "ZXY", "ZYX", "XYZ"]
    np.testing.assert_array_equal(sk.offsets[3], [2, -8, 0])
    assert sk.end_site_names == ("Head_end", "LeftLeg_end")
    np.testing.assert_array_equal(sk.end_site_offsets, [[0, 4, 0], [0, -6, 0]])
    assert list(sk.parents) == [-1, 0, 1, 0]
    chans = m.metadata["bvh_channels"]
    assert chans["Hips"] == ("Zrotation", "Xrotation", "Yrotation", "Xposition", "Yposition",
                             "Zposition")
    assert chans["Head"] == ("Zrotation", "Yrotation", "Xrotation")
    assert m.metadata["bvh_frame_time_text"] == "0.04"
    # rotation before position: positions are columns 3..5, rotations 0..2
    np.testing.assert_array_equal(m.root_positions[0], [10, 50, -20])
    expect = Rotation.from_euler("ZXY", [5, -3, 0], degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(m.rotations[0, 0], expect, atol=1e-15)
    # rest pose: identity rotations, root at its OFFSET
    rest = sk.rest_pose()
    np.testing.assert_array_equal(rest.rotations[:, 0], 1.0)
    np.testing.assert_array_equal(rest.root_position, sk.offsets[0])


def test_root_without_position_channels_stays_at_offset():
    text = """HIERARCHY
ROOT base
{
  OFFSET 1 2 3
  CHANNELS 3 Zrotation Yrotation Xrotation
  JOINT tip
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Yrotation Xrotation
  }
}
MOTION
Frames: 2
Frame Time: 0.5
90 0 0 0 0 0
0 0 0 0 0 0
"""
    m = parse_bvh(text)
    assert m.skeleton.kinds == ("ball", "ball")
    np.testing.assert_array_equal(m.root_positions, [[1, 2, 3], [1, 2, 3]])
    p = m.positions()
    np.testing.assert_allclose(p[0, 1], [0, 2, 3], atol=1e-12)  # Rz(90) turns +Y into -X
    np.testing.assert_allclose(p[1, 1], [1, 3, 3], atol=1e-12)
    # the leaf had no End Site: none is invented on reading, none on writing it back
    assert m.skeleton.end_site_names == ()
    assert "End Site" not in format_bvh(m)


def reference_fk(offsets, parents, rot_mats, translations):
    """Plain loop FK: world = parent world · [R | t] (a test-only reference)."""
    J = len(parents)
    Rw = [None] * J
    pw = [None] * J
    for j in range(J):
        if parents[j] < 0:
            Rw[j], pw[j] = rot_mats[j], translations[j]
        else:
            p = parents[j]
            Rw[j] = Rw[p] @ rot_mats[j]
            pw[j] = pw[p] + Rw[p] @ translations[j]
    return np.array(pw)


NON_ROOT_POSITIONS = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 90 0
\tCHANNELS 6 Yrotation Xposition Xrotation Yposition Zposition Zrotation
\tJOINT Left Up Leg
\t{
\t\tOFFSET 10 -5 0
\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\t\tJOINT shin
\t\t{
\t\t\tOFFSET 0 -40 0
\t\t\tCHANNELS 3 Xrotation Zrotation Yrotation
\t\t\tEnd Site
\t\t\t{
\t\t\t\tOFFSET 0 -40 5
\t\t\t}
\t\t}
\t}
\tJOINT slider
\t{
\t\tOFFSET 1 10 2
\t\tCHANNELS 4 Yposition Xrotation Yrotation Zrotation
\t}
}
MOTION
Frames: 3
Frame Time:\t0.0333333333333333
10 1 20 91 2 30 1 2 3 40 50 60 70 80 90 5 15 25 35
-100 -1 -20 89 -2 -30 -1 -2 -3 -40 -50 -60 -70 -80 -90 -5 -15 -25 -35
179 0 89.5 90 0 -179 0 0 0 180 90 -90 45 45 45 -7 0 0 0"""


def test_position_channels_on_non_root_joints_tabs_spaces_no_trailing_newline():
    m = parse_bvh(NON_ROOT_POSITIONS.replace("\n", "\r\n"))
    sk = m.skeleton
    assert sk.names == ("Hips", "Left Up Leg", "shin", "slider")
    assert sk.kinds == ("free", "free", "ball", "free")
    assert sk.joint("Left Up Leg").axes == "ZXY" and sk.joint("slider").axes == "XYZ"
    assert m.frame_time == 0.0333333333333333
    assert m.translations is not None and m.translations.shape == (3, 4, 3)
    data = np.array([row.split() for row in NON_ROOT_POSITIONS.splitlines()[-3:]], float)
    for t in range(3):
        r = data[t]
        mats = [
            Rotation.from_euler("YXZ", [r[0], r[2], r[5]], degrees=True).as_matrix(),
            Rotation.from_euler("ZXY", r[9:12], degrees=True).as_matrix(),
            Rotation.from_euler("XZY", r[12:15], degrees=True).as_matrix(),
            Rotation.from_euler("XYZ", r[16:19], degrees=True).as_matrix(),
        ]
        trans = [np.array([r[1], r[3], r[4]]), r[6:9], np.array([0, -40, 0.0]),
                 np.array([0, r[15], 0])]  # slider: X and Z without channels are 0 (Blender)
        expect = reference_fk(sk.offsets, sk.parents, mats, trans)
        np.testing.assert_allclose(m.positions()[t], expect, atol=1e-12)
        np.testing.assert_array_equal(m.root_positions[t], trans[0])
    # round trip keeps the odd channel layouts exactly
    m2 = parse_bvh(format_bvh(m))
    assert m2.metadata["bvh_channels"] == m.metadata["bvh_channels"]
    assert m2.metadata["bvh_frame_time_text"] == "0.0333333333333333"
    np.testing.assert_allclose(m2.positions(True), m.positions(True), rtol=0, atol=1e-12)


def test_scale_multiplies_units_only():
    m1 = parse_bvh(NON_ROOT_POSITIONS)
    m2 = parse_bvh(NON_ROOT_POSITIONS, scale=0.01)
    np.testing.assert_allclose(m2.positions(True), 0.01 * m1.positions(True), atol=1e-13)
    np.testing.assert_array_equal(m2.rotations, m1.rotations)
    m3 = load_bvh(DATA / "cmu_131_02_maxfriendly.bvh", scale=0.056444)
    assert abs(m3.skeleton.height() - 0.056444 * motion_of(
        "cmu_131_02_maxfriendly.bvh").skeleton.height()) < 1e-12
    with pytest.raises(manikin.ManikinError, match="scale"):
        parse_bvh(NON_ROOT_POSITIONS, scale=-1)


@pytest.mark.parametrize("name", FILES)
def test_round_trip(name, tmp_path):
    m = motion_of(name)
    path = tmp_path / name
    save_bvh(m, path)
    m2 = load_bvh(path)
    assert m2.skeleton.names == m.skeleton.names
    assert m2.skeleton.end_site_names == m.skeleton.end_site_names
    np.testing.assert_array_equal(m2.skeleton.offsets, m.skeleton.offsets)
    np.testing.assert_array_equal(m2.skeleton.end_site_offsets, m.skeleton.end_site_offsets)
    assert m2.metadata["bvh_channels"] == m.metadata["bvh_channels"]
    assert m2.metadata["bvh_frame_time_text"] == m.metadata["bvh_frame_time_text"]
    assert m2.frame_time == m.frame_time and m2.n_frames == m.n_frames
    p1, _ = all_positions(m)
    p2, _ = all_positions(m2)
    scale = np.abs(p1).max()
    np.testing.assert_allclose(p2, p1, rtol=0, atol=1e-9 * scale)
    # a second round trip is a fixed point of the text
    save_bvh(m2, tmp_path / "again.bvh")
    assert (tmp_path / "again.bvh").read_text() == path.read_text()


def test_round_trip_keeps_the_file_numbers():
    # angles come back as the file wrote them (no 359.99999999 or 1e-15 noise)
    src = (DATA / "pybvh_rotation_first_root.bvh").read_text()
    out = format_bvh(motion_of("pybvh_rotation_first_root.bvh"))
    rows_in = [np.array(r.split(), float) for r in src.strip().splitlines()[-4:]]
    rows_out = out.strip().splitlines()[-4:]
    for a, b in zip(rows_in, rows_out, strict=True):
        np.testing.assert_array_equal(np.array(b.split(), float), a)
        assert "e-" not in b


def test_written_euler_angles_are_continuous(tmp_path):
    # a root spinning about Y through +-180 degrees, and a joint passing over 90 deg pitch
    t = np.arange(200)
    yaw = np.deg2rad(-170 + 2.0 * t)
    q_root = Rotation.from_euler("Y", yaw[:, None]).as_quat(scalar_first=True)
    q_arm = Rotation.from_euler("ZXY", np.stack([0.3 + 0 * t, np.deg2rad(60 + 0.3 * t),
                                                 0.2 + 0 * t], -1)).as_quat(scalar_first=True)
    sk = Skeleton((Joint("root", None, (0, 1, 0), kind="free"),
                   Joint("arm", "root", (0, 0.5, 0), axes="ZXY")))
    m = Motion(sk, np.stack([q_root, q_arm], 1), np.zeros((200, 3)) + [0, 1, 0])
    save_bvh(m, tmp_path / "spin.bvh")
    back = load_bvh(tmp_path / "spin.bvh")
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-12)
    rows = (tmp_path / "spin.bvh").read_text().split("Frame Time:")[1].splitlines()[1:]
    values = np.array([r.split() for r in rows], float)
    jumps = np.abs(np.diff(values, axis=0))
    assert jumps.max() < 5.0  # degrees per frame; no 360 wraps, no 180 flips


def test_writes_motions_that_did_not_come_from_bvh(tmp_path):
    # hinge / universal joints, rest rotations, a leaf without end site, translations
    rest = Rotation.from_euler("X", 30, degrees=True).as_quat(scalar_first=True)
    sk = Skeleton((
        Joint("pelvis", None, (0, 0.9, 0), kind="free"),
        Joint("thigh", "pelvis", (0.1, 0, 0), kind="universal", axes="XZ", rest=tuple(rest)),
        Joint("knee", "thigh", (0, -0.4, 0), kind="hinge", axes="X"),
        Joint("slide", "pelvis", (0, 0.2, 0), kind="prismatic", axes="Y"),
    ), (EndSite("toe", "knee", (0, -0.4, 0.1)),))
    rng = np.random.default_rng(3)
    T = 7
    rot = Rotation.random(T * 4, random_state=rng).as_quat(scalar_first=True).reshape(T, 4, 4)
    root = rng.normal(size=(T, 3))
    tr = np.broadcast_to(sk.offsets, (T, 4, 3)).copy()
    tr[:, 3, 1] += np.linspace(0, 0.1, T)
    m = Motion(sk, rot, root, tr, frame_time=1 / 24)
    save_bvh(m, tmp_path / "model.bvh")
    back = load_bvh(tmp_path / "model.bvh")
    chans = back.metadata["bvh_channels"]
    assert chans["pelvis"] == ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation",
                               "Yrotation")
    assert chans["knee"] == ("Zrotation", "Xrotation", "Yrotation")  # default order ZXY
    assert chans["slide"][:3] == ("Xposition", "Yposition", "Zposition")
    # End Sites keep their names ("End Site toe"; a default "<joint>_end" name is written as a
    # plain "End Site"); 'slide' was a leaf without one and got a short one
    assert back.skeleton.end_site_names == ("toe", "slide_end")
    np.testing.assert_allclose(back.skeleton.end_site_offsets[1], [0, 0.05, 0])
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-12)
    np.testing.assert_allclose(back.positions(True)[:, :5], m.positions(True), atol=1e-12)
    assert back.frame_time == 1 / 24
    # another default order on request
    save_bvh(m, tmp_path / "xyz.bvh", order="XYZ")
    assert load_bvh(tmp_path / "xyz.bvh").metadata["bvh_channels"]["knee"] == (
        "Xrotation", "Yrotation", "Zrotation")


def test_writer_never_drops_motion_the_channels_cannot_carry():
    m = parse_bvh(NON_ROOT_POSITIONS)
    # give 'shin' (rotation-only) a translation and 'slider' (Yposition only) an X motion
    tr = m.translations.copy()
    tr[:, 2, 2] += 3.0
    tr[:, 3, 0] += 1.5
    m2 = Motion(m.skeleton, m.rotations, m.root_positions, tr, m.frame_time,
                metadata=m.metadata)
    back = parse_bvh(format_bvh(m2))
    assert back.metadata["bvh_channels"]["shin"][:3] == ("Xposition", "Yposition", "Zposition")
    assert back.metadata["bvh_channels"]["slider"][:3] == ("Xposition", "Yposition", "Zposition")
    np.testing.assert_allclose(back.positions(True), m2.positions(True), atol=1e-12)


def test_single_axis_channels_are_kept_or_completed():
    text = """HIERARCHY
ROOT r
{
OFFSET 0 0 0
CHANNELS 4 Xposition Yposition Zposition Yrotation
JOINT elbow
{
OFFSET 1 0 0
CHANNELS 1 Zrotation
End Site
{
OFFSET 1 0 0
}
}
}
MOTION
Frames: 2
Frame Time: 0.1
0 0 0 10 45
1 1 1 20 -30
"""
    m = parse_bvh(text)
    assert m.skeleton.kinds == ("free", "hinge")
    assert m.skeleton.dof == 7
    back = parse_bvh(format_bvh(m))
    assert back.metadata["bvh_channels"] == m.metadata["bvh_channels"]
    # a rotation the single channel cannot express gets the missing channels added
    rot = m.rotations.copy()
    rot[:, 1] = Rotation.from_euler("X", [[5], [6]], degrees=True).as_quat(scalar_first=True)
    m2 = Motion(m.skeleton, rot, m.root_positions, None, 0.1, metadata=m.metadata)
    back = parse_bvh(format_bvh(m2))
    assert len(back.metadata["bvh_channels"]["elbow"]) == 3
    np.testing.assert_allclose(back.positions(True), m2.positions(True), atol=1e-12)


# ---- Euler conventions ------------------------------------------------------------------
@pytest.mark.parametrize("order", ORDERS)
def test_euler_to_quat_matches_scipy_intrinsic(order):
    rng = np.random.default_rng(1)
    angles = rng.uniform(-180, 180, (50, 3))
    q = _quat_from_channels(angles, order)
    ref = Rotation.from_euler(order, angles, degrees=True).as_quat(scalar_first=True)
    np.testing.assert_allclose(q, ref, atol=1e-15)
    # counter-example: the extrinsic reading of the same letters is a different rotation
    ext = Rotation.from_euler(order.lower(), angles, degrees=True).as_quat(scalar_first=True)
    assert np.min(np.abs(np.abs(np.sum(q * ext, -1)) - 1)) > 1e-6


def test_channel_order_is_r1_r2_r3():
    # Zrotation 90 then Xrotation 90: Rz·Rx maps +Y to +Z... and Rx·Rz maps +Y to -X... pinned
    text = """HIERARCHY
ROOT a
{
OFFSET 0 0 0
CHANNELS 3 Zrotation Xrotation Yrotation
JOINT b
{
OFFSET 0 1 0
CHANNELS 3 Zrotation Xrotation Yrotation
}
}
MOTION
Frames: 1
Frame Time: 1
90 90 0 0 0 0
"""
    p = parse_bvh(text).positions()[0, 1]
    # Rz(90) Rx(90) (0, 1, 0) = Rz(90) (0, 0, 1) = (0, 0, 1)
    np.testing.assert_allclose(p, [0, 0, 1], atol=1e-12)
    swapped = parse_bvh(text.replace("Zrotation Xrotation", "Xrotation Zrotation"))
    # Rx(90) Rz(90) (0, 1, 0) = Rx(90) (-1, 0, 0) = (-1, 0, 0)
    np.testing.assert_allclose(swapped.positions()[0, 1], [-1, 0, 0], atol=1e-12)


@pytest.mark.parametrize("order", ORDERS + ["ZXZ", "YXY"])
def test_quat_to_euler_round_trip_including_gimbal_lock(order):
    rng = np.random.default_rng(2)
    angles = rng.uniform(-180, 180, (400, 3))
    angles[:, 1] /= 2
    if order[0] == order[2]:
        angles[:, 1] += 90
        locks = [0.0, 180.0, 1e-9, 180 - 1e-7]
    else:
        locks = [90.0, -90.0, 90 - 1e-9, -90 + 1e-7]
    for k, v in enumerate(locks):
        angles[k * 20:(k + 1) * 20, 1] = v
    q = _quat_from_channels(angles, order)
    e = _channels_from_quat(q, order)
    q2 = _quat_from_channels(e, order)
    dist = np.minimum(np.abs(q - q2).max(-1), np.abs(q + q2).max(-1))
    assert dist.max() < 1e-14
    if order[0] != order[2]:
        assert np.all(np.abs(e[:, 1]) <= 90)
        np.testing.assert_array_equal(e[:20, 2], 0.0)  # gimbal lock: last angle 0
    away = slice(80, None)
    ref = Rotation.from_quat(q[away], scalar_first=True).as_euler(order, degrees=True)
    np.testing.assert_allclose(np.mod(e[away] - ref + 180, 360) - 180, 0, atol=1e-9)


def test_public_api_and_contract_shapes():
    assert manikin.load_bvh is load_bvh and manikin.save_bvh is save_bvh
    m = motion_of("pybvh_bvh_test3_fingers.bvh")
    assert m.rotations.shape == (100, 60, 4)
    np.testing.assert_allclose(np.linalg.norm(m.rotations, axis=-1), 1, atol=1e-15)
    assert m.root_positions.shape == (100, 3)


def test_save_is_atomic_and_accepts_a_skeleton(tmp_path):
    path = tmp_path / "out.bvh"
    path.write_text("old content")
    sk = motion_of("pybvh_standard_skeleton.bvh").skeleton
    save_bvh(sk, path)
    assert [p.name for p in tmp_path.iterdir()] == ["out.bvh"]  # no temporary file left
    back = load_bvh(path)
    assert back.n_frames == 1 and back.skeleton.names == sk.names
    np.testing.assert_allclose(back.positions(True)[0], np.concatenate(
        [sk.rest_positions(), end_site_positions(sk, sk.rest_rotations, sk.rest_positions())]),
        atol=1e-12)
    with pytest.raises(manikin.ManikinError, match="expected a Motion or a Skeleton"):
        save_bvh("not a motion", path)
    assert load_bvh(path).n_frames == 1  # a failed save leaves the file as it was
