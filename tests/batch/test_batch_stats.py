"""The ``stats`` screen measured from capture geometry: a synthetic capture posed with known
anatomical angles and written as BVH gives them back, with the right exceedance counts, in
either up axis; a real CMU walk has no knee exceedance; H-Anim clips keep the Euler table."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.batch_corpus import DATA, truncated_bvh

import manikin
from manikin.batch.geometry import MEASURES, geometry_angles, limits_model
from manikin.batch.jobs import run_clip
from manikin.rotations import quat_from_axis_angle, quat_from_euler, quat_multiply
from manikin.skeleton import EndSite, Joint, Skeleton


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def capture_skeleton() -> Skeleton:
    """A CMU-named figure of its own proportions (metres), legs down, arms in a T-pose."""
    J = [
        Joint("Hips", None, (0.0, 0.9, 0.0), kind="free"),
        Joint("LeftUpLeg", "Hips", (0.09, 0.0, 0.0)),
        Joint("LeftLeg", "LeftUpLeg", (0.0, -0.43, 0.0)),
        Joint("LeftFoot", "LeftLeg", (0.0, -0.41, 0.0)),
        Joint("RightUpLeg", "Hips", (-0.09, 0.0, 0.0)),
        Joint("RightLeg", "RightUpLeg", (0.0, -0.43, 0.0)),
        Joint("RightFoot", "RightLeg", (0.0, -0.41, 0.0)),
        Joint("LowerBack", "Hips", (0.0, 0.0, 0.0)),  # the trunk turns about the hip centre
        Joint("Spine", "LowerBack", (0.0, 0.22, 0.0)),
        Joint("Spine1", "Spine", (0.0, 0.2, 0.0)),
        Joint("Neck1", "Spine1", (0.0, 0.12, 0.0)),
        Joint("Head", "Neck1", (0.0, 0.1, 0.0)),
        Joint("LeftShoulder", "Spine1", (0.03, 0.08, 0.0)),
        Joint("LeftArm", "LeftShoulder", (0.15, 0.0, 0.0)),
        Joint("LeftForeArm", "LeftArm", (0.29, 0.0, 0.0)),
        Joint("LeftHand", "LeftForeArm", (0.26, 0.0, 0.0)),
        Joint("RightShoulder", "Spine1", (-0.03, 0.08, 0.0)),
        Joint("RightArm", "RightShoulder", (-0.15, 0.0, 0.0)),
        Joint("RightForeArm", "RightArm", (-0.29, 0.0, 0.0)),
        Joint("RightHand", "RightForeArm", (-0.26, 0.0, 0.0)),
    ]
    ends = [EndSite("Head_end", "Head", (0.0, 0.12, 0.0)),
            EndSite("LeftFoot_end", "LeftFoot", (0.0, -0.05, 0.14)),
            EndSite("RightFoot_end", "RightFoot", (0.0, -0.05, 0.14))]
    return Skeleton(J, ends, "capture-like")


#: known angles per frame, degrees, in the humanoid's conventions (docs/models.md):
#: yaw of the whole figure; trunk (flexion X, lateral Z, rotation Y); hips and shoulders
#: (X, Z, and an unmeasured twist Y); knee X (+ flexion); elbow flexion magnitude; neck (X, Z)
FRAMES = [
    dict(yaw=30, trunk=(0, 0, 0), l_hip=(0, 0, 0), r_hip=(0, 0, 0), l_knee=0, r_knee=0,
         l_shoulder=(0, 0, 0), r_shoulder=(0, 0, 0), l_elbow=0, r_elbow=0, neck=(0, 0)),
    dict(yaw=-60, trunk=(20, -10, 15), l_hip=(-40, 10, 5), r_hip=(10, -5, -5), l_knee=60,
         r_knee=5, l_shoulder=(-90, 20, 10), r_shoulder=(30, -15, 0), l_elbow=90, r_elbow=30,
         neck=(15, 5)),
    # past the limits: trunk flexion 95 > 90, left hip extension 20 > 15, right hip abduction
    # 50 > 45, left knee hyperextension 8, right knee flexion 140 > 130, right shoulder
    # extension 70 > 60, left elbow flexion 160 > 150, neck flexion 50 > 45
    dict(yaw=120, trunk=(95, 0, 0), l_hip=(20, 5, 0), r_hip=(-30, -50, 10), l_knee=-8,
         r_knee=140, l_shoulder=(-150, 20, 0), r_shoulder=(70, -10, 5), l_elbow=160,
         r_elbow=10, neck=(50, 0)),
    # trunk extension 35 > 30, left bend 35 > 30 the other way, rotation 35 > 30 to the
    # right; left hip flexion 130 > 125; left shoulder abducted 150 (inside 180); right
    # shoulder adduction 40 > 30 across the body; neck bend 50 > 45
    dict(yaw=200, trunk=(-35, -35, -35), l_hip=(-130, 0, 0), r_hip=(-10, 30, 0), l_knee=100,
         r_knee=20, l_shoulder=(-20, 150, 0), r_shoulder=(-40, 40, 0), l_elbow=45,
         r_elbow=120, neck=(-10, 50)),
    dict(yaw=-150, trunk=(45, 12, -8), l_hip=(-95, 30, -10), r_hip=(-100, -20, 15),
         l_knee=120, r_knee=110, l_shoulder=(-160, 10, 0), r_shoulder=(-60, -100, 0),
         l_elbow=140, r_elbow=75, neck=(-40, -30)),
]

#: (joint, axis) of the screen → how to read the expected angle of a frame
EXPECTED = {
    ("vl5", "X"): lambda f: f["trunk"][0], ("vl5", "Z"): lambda f: f["trunk"][1],
    ("vl5", "Y"): lambda f: f["trunk"][2],
    ("l_hip", "X"): lambda f: f["l_hip"][0], ("l_hip", "Z"): lambda f: f["l_hip"][1],
    ("r_hip", "X"): lambda f: f["r_hip"][0], ("r_hip", "Z"): lambda f: f["r_hip"][1],
    ("l_knee", "X"): lambda f: f["l_knee"], ("r_knee", "X"): lambda f: f["r_knee"],
    ("l_shoulder", "X"): lambda f: f["l_shoulder"][0],
    ("l_shoulder", "Z"): lambda f: f["l_shoulder"][1],
    ("r_shoulder", "X"): lambda f: f["r_shoulder"][0],
    ("r_shoulder", "Z"): lambda f: f["r_shoulder"][1],
    ("l_elbow", "X"): lambda f: -f["l_elbow"], ("r_elbow", "X"): lambda f: -f["r_elbow"],
    ("skullbase", "X"): lambda f: f["neck"][0], ("skullbase", "Z"): lambda f: f["neck"][1],
}


def xzy(angles) -> np.ndarray:
    return quat_from_euler(np.asarray(angles, float), "XZY", degrees=True)


def about(axis, deg) -> np.ndarray:
    return quat_from_axis_angle(np.asarray(axis, float), math.radians(deg))


def posed_capture() -> manikin.Motion:
    """The capture posed frame by frame with the angles of ``FRAMES``."""
    sk = capture_skeleton()
    T = len(FRAMES)
    rot = np.tile(np.array([1.0, 0.0, 0.0, 0.0]), (T, len(sk.names), 1))
    root = np.tile(np.array([0.2, 0.9, -0.4]), (T, 1))
    z, y = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
    for t, f in enumerate(FRAMES):
        rot[t, sk.index("Hips")] = about(y, f["yaw"])  # the pelvis stays level
        rot[t, sk.index("LowerBack")] = xzy((f["trunk"][0], f["trunk"][1], f["trunk"][2]))
        for s, side in (("l", "Left"), ("r", "Right")):
            a, b, c = f[f"{s}_hip"]
            rot[t, sk.index(f"{side}UpLeg")] = xzy((a, b, c))
            rot[t, sk.index(f"{side}Leg")] = about((1, 0, 0), f[f"{s}_knee"])
            # the T-pose arm (±X) first turned to hang down, then by the shoulder's angles
            a, b, c = f[f"{s}_shoulder"]
            hang = about(z, -90 if s == "l" else 90)
            rot[t, sk.index(f"{side}Arm")] = quat_multiply(xzy((a, b, c)), hang)
            rot[t, sk.index(f"{side}ForeArm")] = about((0, 1, 1), f[f"{s}_elbow"])
        rot[t, sk.index("Neck1")] = xzy((f["neck"][0], f["neck"][1], 0.0))
    return manikin.Motion(sk, rot, root, None, 1 / 30, "posed")


@pytest.fixture(scope="module")
def posed_bvh(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("posed") / "posed.bvh"
    manikin.save_bvh(posed_capture(), path)
    return path


def expected_counts(joint, axis):
    model = limits_model()
    j = model.index(joint)
    slot = next(m[2] for m in MEASURES if m[0] == joint and m[1] == axis)
    lo, hi = math.degrees(model.lower[j, slot]), math.degrees(model.upper[j, slot])
    values = [EXPECTED[joint, axis](f) for f in FRAMES]
    return sum(v < lo for v in values), sum(v > hi for v in values), lo, hi


def test_known_angles_come_back_from_a_bvh_file(posed_bvh, tmp_path):
    rec = run_clip("stats", str(posed_bvh), str(tmp_path), "posed", {})
    assert rec["ok"], rec
    assert rec["row"]["method"] == "geometry"
    assert rec["row"]["source"] == "geometry (cmu, up Y)"
    # every angle of every frame, to 1e-6 degrees, read back from the written file
    angles, info = geometry_angles(manikin.load_bvh(posed_bvh))
    assert info["points"]["l_knee"] == "LeftLeg" and info["points"]["vc4"] == "Neck1"
    assert set(angles) == set(EXPECTED)
    for key, read in EXPECTED.items():
        want = np.array([read(f) for f in FRAMES])
        np.testing.assert_allclose(np.degrees(angles[key]), want, atol=1e-6, rtol=0,
                                   err_msg=str(key))
    table = {(r["joint"], r["axis"]): r for r in rows(tmp_path / "posed.stats.csv")}
    assert len(table) == len(MEASURES) == rec["row"]["axes"]
    outside = 0
    for (joint, axis), r in table.items():
        assert r["method"] == "geometry" and r["measure"]
        want = [EXPECTED[joint, axis](f) for f in FRAMES]
        assert float(r["min_deg"]) == pytest.approx(min(want), abs=1e-6)
        assert float(r["max_deg"]) == pytest.approx(max(want), abs=1e-6)
        below, above, lo, hi = expected_counts(joint, axis)
        assert float(r["lower_deg"]) == pytest.approx(lo)
        assert float(r["upper_deg"]) == pytest.approx(hi)
        assert (int(r["frames_below"]), int(r["frames_above"])) == (below, above), (joint, axis)
        outside += bool(below + above)
    # the exceedances the poses were built with (see FRAMES)
    assert {k for k, r in table.items() if r["frames_outside"] != "0"} == {
        ("vl5", "X"), ("vl5", "Z"), ("vl5", "Y"), ("l_hip", "X"), ("r_hip", "Z"),
        ("l_knee", "X"), ("r_knee", "X"), ("r_shoulder", "X"), ("r_shoulder", "Z"),
        ("l_elbow", "X"), ("skullbase", "X"), ("skullbase", "Z")}
    assert table["l_knee", "X"]["frames_below"] == "1"  # the hyperextension
    assert table["l_hip", "X"]["frames_above"] == "1" and table["l_hip", "X"]["frames_below"] \
        == "1"
    assert rec["row"]["axes_outside"] == outside
    # limits are the humanoid's: the figure and the screen agree
    model = manikin.models.humanoid(loa=1)
    k = model.index("l_knee")
    assert float(table["l_knee", "X"]["upper_deg"]) == pytest.approx(
        math.degrees(model.upper[k, 0]))


def test_z_up_capture_with_up_gives_the_same_angles(tmp_path):
    from manikin.io.formats import change_up

    m = posed_capture()
    z_up = change_up(change_up(change_up(m, "Z"), "Z"), "Z")  # +90° about X: now Z-up
    head = z_up.positions()[:, z_up.skeleton.index("Head")]
    assert np.all(head[:, 2] > 0.5)
    path = tmp_path / "zup.bvh"
    manikin.save_bvh(z_up, path)
    ref, _ = geometry_angles(m)
    got, info = geometry_angles(manikin.load_bvh(path), up="Z")
    assert info["up"] == "Z"
    for key in ref:
        np.testing.assert_allclose(got[key], ref[key], atol=1e-9, err_msg=str(key))
    wrong, _ = geometry_angles(manikin.load_bvh(path))  # read as Y-up: lying on its back
    assert abs(math.degrees(wrong["vl5", "X"][0])) > 60
    rec = run_clip("stats", str(path), str(tmp_path), "zup", {"up": "Z"})
    assert rec["ok"] and rec["row"]["source"] == "geometry (cmu, up Z)"


def test_cmu_walk_has_no_knee_exceedance(tmp_path):
    rec = run_clip("stats", str(DATA / "cmu_12_01_walk.bvh"), str(tmp_path), "walk", {})
    assert rec["ok"], rec
    table = {(r["joint"], r["axis"]): r for r in rows(tmp_path / "walk.stats.csv")}
    for knee in ("l_knee", "r_knee"):
        r = table[knee, "X"]
        assert r["frames_outside"] == "0"
        assert 60 < float(r["max_deg"]) < 85  # swing-phase flexion peak
        assert float(r["min_deg"]) > -3  # no hyperextension beyond a few degrees
        assert r["method"] == "geometry"
    # an upright walk: the trunk within 15 degrees, the elbows bent a little, the neck free
    assert all(abs(float(table["vl5", a][k])) < 15 for a in "XZ" for k in ("min_deg", "max_deg"))
    assert table["skullbase", "X"]["frames_outside"] == "0"
    assert float(table["l_elbow", "X"]["min_deg"]) < -20


def test_missing_hips_is_a_clear_error(tmp_path):
    sk = capture_skeleton()
    # rename the hips: the cmu map now finds the rest of the figure but no pelvis
    joints = [Joint(("LHip" if j.name == "LeftUpLeg" else j.name),
                    ("LHip" if j.parent == "LeftUpLeg" else j.parent), j.offset, j.kind)
              for j in sk.joints]
    m = manikin.Motion(Skeleton(joints, sk.end_sites, "x"), np.tile(np.array(
        [1.0, 0, 0, 0]), (2, len(joints), 1)), np.zeros((2, 3)), None, 0.1, "x")
    path = tmp_path / "nohips.bvh"
    manikin.save_bvh(m, path)
    rec = run_clip("stats", str(path), str(tmp_path), "nohips", {})
    assert not rec["ok"] and "both hips" in rec["error"] and "LHip" in rec["error"]


def test_hanim_clip_keeps_the_euler_table(tmp_path):
    clip = tmp_path / "walk.bvh"
    truncated_bvh(DATA / "cmu_12_01_walk.bvh", clip, 6)
    run_clip("fit", str(clip), str(tmp_path), "walk", {})
    rec = run_clip("stats", str(tmp_path / "walk.fit.bvh"), str(tmp_path), "walk.fit", {})
    assert rec["ok"] and rec["row"]["method"] == "euler"
    table = rows(tmp_path / "walk.fit.stats.csv")
    assert {r["method"] for r in table} == {"euler"}
    assert any(r["joint"] == "vt6" for r in table)  # every moved joint, not only the screen's
