"""Retargeting: automatic mapping on every rig family, measured quality, robots, the command."""

from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.cli import main
from manikin.errors import ManikinError
from manikin.motion import Motion
from manikin.retarget import auto_map, retarget
from manikin.retarget.quality import summary

DATA = Path(__file__).resolve().parent.parent / "data"
RIGS = sorted((DATA / "rigs").glob("*.bvh"))
H1 = DATA / "urdf" / "unitree_h1.urdf"


def short(name, frames=240, folder="bvh"):
    m = manikin.load_bvh(DATA / folder / name)
    n = min(frames, m.n_frames)
    return Motion(m.skeleton, m.rotations[:n], m.root_positions[:n], None, m.frame_time,
                  m.name)


EXPECTED = {  # a few roles per rig family, by their published names
    "mixamo_walk.bvh": {"l_knee": "mixamorig:LeftLeg", "r_toe": "mixamorig:RightToeBase"},
    "rigify_walk.bvh": {"l_knee": "DEF-shin.L", "l_shoulder": "DEF-upper_arm.L",
                        "pelvis": "DEF-spine"},
    "unreal_walk.bvh": {"l_knee": "calf_l", "l_toe": "ball_l", "r_clavicle": "clavicle_r"},
    "smpl_walk.bvh": {"l_toe": "left_foot", "l_ankle": "left_ankle",
                      "l_shoulder": "left_shoulder", "l_clavicle": "left_collar"},
    "vrm_walk.bvh": {"l_elbow": "leftLowerArm", "r_knee": "rightLowerLeg"},
    "lafan1_walk.bvh": {"l_toe": "LeftToe", "neck_base": "Neck"},
    "bandai_walk.bvh": {"l_elbow": "joint_LowerArm_L", "r_ankle": "joint_Foot_R"},
}


@pytest.mark.parametrize("path", RIGS, ids=[p.stem for p in RIGS])
def test_every_rig_family_maps_like_the_capture_it_was_made_from(path):
    cmu = auto_map(manikin.load_bvh(DATA / "bvh" / "cmu_12_01_walk.bvh").skeleton)
    rig = auto_map(manikin.load_bvh(path).skeleton)
    # the files are the CMU capture renamed: the same joints by index must play the same roles
    assert rig.roles == cmu.roles
    for role, name in EXPECTED[path.name].items():
        assert rig.name(role) == name


def test_real_captures_map_and_the_3dsmax_shoulder_is_the_upper_arm():
    m = auto_map(manikin.load_bvh(DATA / "bvh" / "cmu_131_02_maxfriendly.bvh").skeleton)
    assert (m.name("l_clavicle"), m.name("l_shoulder"), m.name("l_elbow")) == (
        "LeftCollar", "LeftShoulder", "LeftElbow")
    cmu = auto_map(manikin.load_bvh(DATA / "bvh" / "cmu_12_01_walk.bvh").skeleton)
    assert (cmu.name("l_clavicle"), cmu.name("l_shoulder")) == ("LeftShoulder", "LeftArm")
    pymo = auto_map(manikin.load_bvh(DATA / "bvh" /
                                     "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh").skeleton)
    assert pymo.name("neck_base") == "Head" and any("neck" in n for n in pymo.notes)


def test_a_rig_that_is_not_humanoid_lists_its_missing_limbs():
    with pytest.raises(ManikinError, match=r"left leg.*right leg.*left arm.*right arm"):
        auto_map(manikin.load_bvh(DATA / "bvh" / "fairmotion_sinusoidal.bvh").skeleton)
    with pytest.raises(ManikinError, match=r"right leg.*left arm") as e:
        auto_map(manikin.load_bvh(DATA / "bvh" / "pybvh_rotation_first_root.bvh").skeleton)
    assert "left leg" not in str(e.value)


def test_sides_from_positions_when_names_have_none():
    from dataclasses import replace

    from manikin.skeleton import Skeleton

    sk = manikin.load_bvh(DATA / "bvh" / "cmu_12_01_walk.bvh").skeleton
    # strip the sides: LeftUpLeg -> UpLeg_1, RightUpLeg -> UpLeg_2 ...
    def strip(n):
        return n.replace("Left", "").replace("Right", "") + ("_1" if "Left" in n else "_2"
                                                              if "Right" in n else "")
    joints = [replace(j, name=strip(j.name), parent=None if j.parent is None else
                      strip(j.parent)) for j in sk.joints]
    sites = [replace(s, parent=strip(s.parent), name=strip(s.name)) for s in sk.end_sites]
    m = auto_map(Skeleton(tuple(joints), tuple(sites)))
    assert m.name("l_knee") == "Leg_1" and m.name("r_knee") == "Leg_2"
    assert any("positions" in n for n in m.notes)


def test_walk_onto_the_adult_meets_the_targets():
    r = retarget(short("cmu_12_01_walk.bvh"), "adult")
    s = summary(r)
    assert s["direction_mean_deg"] <= 2.0 and s["direction_p95_deg"] <= 5.0
    assert s["contact_frames"] > 50 and s["sliding_cm"] <= 0.5 and s["height_cm"] <= 1.0
    assert 0.7 < r.ratio < 1.0 and r.up == "+Y"
    # the contacts really were corrected: without them the feet slide more
    loose = summary(retarget(short("cmu_12_01_walk.bvh"), "adult", contacts=False))
    assert loose["sliding_cm"] > s["sliding_cm"]
    # a preset map still works; it names the index finger for the hand where auto takes the
    # finger base, the limbs are the same
    preset = retarget(short("cmu_12_01_walk.bvh", 30), "adult", name_map="cmu")
    auto = retarget(short("cmu_12_01_walk.bvh", 30), "adult")
    assert preset.source_map.method == "cmu"
    assert preset.source_map.name("l_hand_tip") == "LeftHandIndex1"
    legs = [preset.skeleton.index(n) for n in ("l_hip", "l_knee", "r_hip", "r_knee")]
    np.testing.assert_allclose(preset.motion.rotations[:, legs], auto.motion.rotations[:, legs],
                               atol=1e-9)


def test_child_figure_keeps_its_own_bones_and_scales_the_stride():
    m = short("cmu_12_01_walk.bvh", 200)
    adult = retarget(m, "adult", stature=1.75)
    child = retarget(m, "child")
    assert child.skeleton.height() == pytest.approx(1.15, abs=1e-6)
    assert child.ratio < adult.ratio
    travel = [np.linalg.norm(r.motion.root_positions[-1] - r.motion.root_positions[0])
              for r in (adult, child)]
    assert travel[1] / travel[0] == pytest.approx(child.ratio / adult.ratio, rel=0.1)


def test_onto_the_h1_feet_planted_and_joints_inside_limits():
    from manikin.io.urdf import configuration_names

    h1 = manikin.load_urdf(H1, floating_base=True)
    r = retarget(short("cmu_12_01_walk.bvh"), h1)
    assert r.joint_names == tuple(configuration_names(h1))
    assert r.configuration.shape == (240, 19)
    moving = [i for i, k in enumerate(h1.kinds) if k == "hinge"]
    lo, hi = h1.lower[moving, 0], h1.upper[moving, 0]
    assert np.all(r.configuration >= lo - 1e-9) and np.all(r.configuration <= hi + 1e-9)
    s = summary(r)
    assert s["contact_frames"] > 50 and s["sliding_cm"] <= 0.5
    assert s["per_segment_mean_deg"]["upper arm"] < 1.0  # three shoulder hinges: exact
    # the trajectories drive the robot to the same pose as the clip's rotations
    from manikin.io.urdf import joint_arrays

    rot, _ = joint_arrays(h1, r.configuration[10])
    np.testing.assert_allclose(np.abs(np.sum(rot[1:] * r.motion.rotations[10, 1:], -1)), 1.0,
                               atol=1e-9)


def test_keep_hands_holds_the_wrists_nearer_the_capture():
    m = short("cmu_12_01_walk.bvh", 60)
    free = retarget(m, "adult")
    kept = retarget(m, "adult", keep=("hands",))
    roles = [p[0] for p in kept.pairs]
    i = roles.index("l_wrist")
    cap = kept.capture[:, kept.source_map.roles["l_wrist"]]
    d_free = np.linalg.norm(free.positions[:, i] - cap, axis=-1).mean()
    d_kept = np.linalg.norm(kept.positions[:, i] - cap, axis=-1).mean()
    assert d_kept < 0.5 * d_free


def test_retarget_command(tmp_path, capsys):
    clip = DATA / "rigs" / "rigify_walk.bvh"
    assert main(["retarget", str(clip), str(tmp_path / "out.glb"), "--show-map", "-q"]) == 0
    out = capsys.readouterr().out
    assert "l_knee" in out and "DEF-shin.L" in out and "Blender Rigify" in out
    assert (tmp_path / "out.glb").stat().st_size > 1000
    assert main(["retarget", str(clip), str(tmp_path / "h1.bvh"), "--target", str(H1),
                 "-q"]) == 0
    header = (tmp_path / "h1.joints.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and header[1] == "left_hip_yaw_joint" and len(header) == 20
    assert np.load(tmp_path / "h1.joints.npy").shape == (40, 19)
    back = manikin.load_bvh(tmp_path / "h1.bvh")
    assert back.n_frames == 40
    assert main(["retarget", str(DATA / "bvh" / "fairmotion_sinusoidal.bvh"),
                 str(tmp_path / "x.bvh")]) == 1
    assert "not a humanoid" in capsys.readouterr().err


def test_onto_the_cmu_mujoco_humanoid_inside_its_limits():
    from manikin.constraints import within_limits

    sk = manikin.load_mjcf(DATA / "mjcf" / "cmu_style_humanoid.xml")
    r = retarget(short("cmu_12_01_walk.bvh"), sk)
    assert r.target_label.endswith("(preset cmu_humanoid_mjcf)")
    assert within_limits(sk, r.motion.rotations)[:, 1:].all()
    s = summary(r)
    assert s["contact_frames"] > 50 and s["sliding_cm"] <= 0.5
    assert s["direction_mean_deg"] < 2.0


def test_capture_proportions_put_the_joints_on_the_capture():
    m = short("cmu_12_01_walk.bvh")
    r = retarget(m, "adult", proportions="capture", contacts=False)
    err = np.linalg.norm(r.positions - r.reference, axis=-1)
    assert err.mean() <= 0.002
    # the end sites (toe tips, head top) are on the capture's bones too, not the figure's
    roles = [p[0] for p in r.pairs]
    for role in ("l_toe_tip", "r_toe_tip", "head_top"):
        assert err[:, roles.index(role)].mean() <= 0.005, role
    # a rig without a head joint (PyMO: its Head is the neck base): the skull tip is placed
    pymo = retarget(short("pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", 60), "adult",
                    proportions="capture", contacts=False)
    e = np.linalg.norm(pymo.positions - pymo.reference, axis=-1)
    assert e[:, [p[0] for p in pymo.pairs].index("head_top")].mean() <= 0.005
    assert r.ratio == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(ManikinError, match="H-Anim figure"):
        retarget(m, manikin.load_urdf(H1, floating_base=True), proportions="capture")


def test_a_knee_bent_sideways_does_not_swing_the_foot():
    # PyBVH test2's right knee bends 7° sideways (a ball knee in the capture, its foot forward):
    # turning the H-Anim thigh so its hinge knee follows that plane swung the foot, which its
    # universal ankle cannot yaw back, 50-125° sideways. The thigh's turn now weighs the foot.
    m = manikin.load_bvh(DATA / "bvh" / "pybvh_bvh_test2_yxz.bvh")
    P = m.positions(end_sites=True)
    ix = {n: i for i, n in enumerate(m.skeleton.names)}
    th = P[:, ix["RightKnee"]] - P[:, ix["RightHip"]]
    sh = P[:, ix["RightAnkle"]] - P[:, ix["RightKnee"]]
    ft = P[:, ix["RightToe"]] - P[:, ix["RightAnkle"]]
    n = np.cross(th, sh)
    out_of_plane = np.degrees(np.arcsin(np.abs(np.sum(n * ft, -1)) / np.linalg.norm(n, axis=-1)
                                        / np.linalg.norm(ft, axis=-1)))
    assert out_of_plane.min() > 60  # the capture really is like that
    seg = summary(retarget(m, "adult", contacts=False))
    assert seg["per_segment_mean_deg"]["foot"] < 2.0
    assert seg["per_segment_p95_deg"]["foot"] < 5.0
    # the 7° sideways bend itself a hinge knee cannot follow: thigh and shank share it
    assert seg["per_segment_p95_deg"]["shank"] < 4.0 and seg["per_segment_p95_deg"]["thigh"] < 4.0


def test_batch_fit_shows_the_map_once_per_rig(tmp_path, capsys):
    rigify, smpl = DATA / "rigs" / "rigify_walk.bvh", DATA / "rigs" / "smpl_walk.bvh"
    assert main(["batch", "fit", str(rigify), str(smpl), "--out", str(tmp_path / "fit"),
                 "--workers", "0", "--show-map", "-q"]) == 0
    out = capsys.readouterr().out
    # the same table as `manikin retarget --show-map`, one per rig, naming its clips
    assert out.count("capture: ") == 2 and "clips: rigify_walk" in out
    line = next(x for x in out.splitlines() if "DEF-shin.L" in x)
    assert line.split() == ["l_knee", "DEF-shin.L", "->", "l_knee"]
    assert "left_foot" in out and (tmp_path / "fit" / "smpl_walk.fit.bvh").exists()
    assert main(["retarget", str(rigify), str(tmp_path / "r.bvh"), "--show-map", "-q"]) == 0
    single = capsys.readouterr().out.splitlines()
    assert [x for x in single if "DEF-" in x] == [x for x in out.splitlines() if "DEF-" in x]
    assert main(["batch", "positions", str(smpl), "--out", str(tmp_path / "p"),
                 "--show-map"]) == 1
    assert "fit job only" in capsys.readouterr().err
