"""H-Anim X3D / ClassicVRML / VRML97: reading real files by other tools, writing, round trips."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from manikin import EndSite, Joint, Motion, Skeleton
from manikin.errors import ParseError
from manikin.io._x3d_parse import parse_file
from manikin.io.hanim import load_hanim, quat_from_sfrotation, save_hanim
from manikin.rotations import quat_from_axis_angle, quat_normalize

DATA = Path(__file__).resolve().parents[1] / "data"
HANIM = DATA / "hanim"
BVH = DATA / "bvh"
NANCY = HANIM / "NancyPrototypes.wrl"
JOE_X3DV = HANIM / "JoeHAnimKick1a.x3dv"
JOE_X3D = HANIM / "JoeDemo5JoeSkin5.x3d"


def same_quat(a, b, tol=1e-9):
    d = np.abs(np.sum(np.asarray(a) * np.asarray(b), axis=-1))
    return bool(np.all(d > 1 - tol))


# ---- real files ------------------------------------------------------------------------

def test_nancy_every_joint():
    text = NANCY.read_text()
    declared = re.findall(r"DEF (\w+) Joint \{\s*name \"(\w+)\"", text)
    m = load_hanim(NANCY)
    assert len(declared) == 17
    assert set(m.skeleton.names) == {name for _, name in declared}
    assert m.skeleton.root == "HumanoidRoot"
    assert m.skeleton.joint("l_knee").parent == "l_hip"
    assert m.skeleton.joint("skullbase").parent == "vc4"
    # HumanoidRoot center -0.00405 0.855 -0.000113 (absolute) = root rest position
    assert np.allclose(m.skeleton.offsets[0], [-0.00405, 0.855, -0.000113])
    # offsets: l_hip's absolute center minus its parent sacroiliac's, as the file gives them
    def center(name):
        g = re.search(r'name "' + name + r'"\s*(?:rotation [-\d. ]+\s*)?center ([-\d.e ]+)',
                      text)
        return np.array([float(x) for x in g.group(1).split()])

    np.testing.assert_allclose(m.skeleton.joint("l_hip").offset,
                               center("l_hip") - center("sacroiliac"), atol=1e-12)
    np.testing.assert_allclose(m.skeleton.joint("sacroiliac").offset,
                               center("sacroiliac") - center("HumanoidRoot"), atol=1e-12)


def test_nancy_clips():
    m = load_hanim(NANCY)
    assert m.metadata["hanim_clips"] == ["Stand_Time", "Walk_Time", "Run_Time", "Jump_Time"]
    assert m.metadata["hanim_clip"] == "Walk_Time"  # drives the most joints
    run = load_hanim(NANCY, clip="Run_Time")
    assert run.metadata["hanim_clip"] == "Run_Time"
    with pytest.raises(Exception, match="no clip 'Dance'"):
        load_hanim(NANCY, clip="Dance")
    # r_knee first key of the walk: 1 0 0 0.8573
    k = m.skeleton.index("r_knee")
    assert same_quat(m.rotations[0, k], quat_from_sfrotation([1, 0, 0, 0.8573]))
    assert np.ptp(m.rotations[:, k, 1]) > 0.1  # the knee moves


def test_joe_classic_and_xml_same_skeleton():
    text_v = JOE_X3DV.read_text(encoding="utf-8-sig")
    text_x = JOE_X3D.read_text()
    n_v = len(re.findall(r"\bHAnimJoint \{", text_v))
    n_x = len(re.findall(r"<HAnimJoint DEF=", text_x))
    a = load_hanim(JOE_X3DV)
    b = load_hanim(JOE_X3D)
    assert n_v == n_x == 89
    assert len(a.skeleton.names) == len(b.skeleton.names) == 89
    # two encodings (H-Anim 1.1 names vs 2.0 names), same hierarchy and centres
    np.testing.assert_array_equal(a.skeleton.parents, b.skeleton.parents)
    np.testing.assert_allclose(a.skeleton.rest_positions(), b.skeleton.rest_positions(),
                               atol=1e-12)
    assert a.skeleton.names[:5] == ("HumanoidRoot", "sacroiliac", "l_hip", "l_knee", "l_ankle")
    assert b.skeleton.names[:5] == ("humanoid_root", "sacroiliac", "l_hip", "l_knee",
                                    "l_talocrural")
    assert a.skeleton.end_site_names == ("RootFront",)


def test_joe_kick_keys():
    m = load_hanim(JOE_X3DV)  # Ex_Time cycleInterval 3.73, keys sampled at 30 fps
    assert m.metadata["hanim_clip"] == "Ex_Time"
    assert m.frame_time == pytest.approx(1 / 30)
    assert m.n_frames == math.floor(3.73 * 30) + 1
    k = m.skeleton.index("r_knee")
    # r_kneeRotInterp key [0, 0.25 0.5, 0.75 1] keyValue [1 0 0 0.1, 0 0 1 0, 1 0 0 1, ...]
    assert same_quat(m.rotations[0, k], quat_from_sfrotation([1, 0, 0, 0.1]))
    i = 40  # fraction 40 / 30 / 3.73 = 0.357: between key 0.25 (identity) and 0.5 (1 0 0 1)
    frac = i / 30 / 3.73
    expected = quat_from_axis_angle(np.array([1.0, 0, 0]), 0.0 + (frac - 0.25) / 0.25 * 1.0)
    assert same_quat(m.rotations[i, k], expected, 1e-9)
    # the root translation is routed: root position = center + translation key 0 (1 0.3 -1)
    tr = re.search(r"whole_bodyTransInterp PositionInterpolator \{ key \[[^\]]*\]\s*keyValue "
                   r"\[\s*([-\d. ]+),", text := JOE_X3DV.read_text(encoding="utf-8-sig"))
    assert tr, text[:0]
    t0 = np.array([float(x) for x in tr.group(1).split()])
    np.testing.assert_allclose(m.root_positions[0], np.array([0.0, 0.875, 0.0]) + t0)


def test_hanim2_names():
    m = load_hanim(JOE_X3DV, names="hanim2")
    assert m.skeleton.root == "humanoid_root"
    assert "l_talocrural" in m.skeleton and "l_ankle" not in m.skeleton
    assert "l_carpometacarpal_1" in m.skeleton  # l_thumb1
    n = load_hanim(NANCY, names="hanim2")
    assert "r_radiocarpal" in n.skeleton


def test_keep_keys_or_resample():
    m = load_hanim(NANCY)  # keys are not shared: sampled at 30 fps by default
    assert m.frame_time == pytest.approx(1 / 30)
    m60 = load_hanim(NANCY, fps=60)
    assert m60.frame_time == pytest.approx(1 / 60)
    assert m60.n_frames == 2 * (m.n_frames - 1) + 1
    np.testing.assert_allclose(m60.positions()[::2], m.positions(), atol=1e-12)


# ---- writing ---------------------------------------------------------------------------

def _figure(rest_rotations: bool, seed=0, frames=12):
    """A small branching figure with end sites; random rest rotations when asked."""
    rng = np.random.default_rng(seed)

    def rest():
        if not rest_rotations:
            return (1.0, 0.0, 0.0, 0.0)
        return tuple(quat_normalize(rng.normal(size=4)))

    joints = [
        Joint("root", None, (0.0, 0.9, 0.0), "free", rest=rest()),
        Joint("spine", "root", (0.0, 0.2, -0.01), rest=rest()),
        Joint("head", "spine", (0.0, 0.5, 0.02), rest=rest()),
        Joint("l_hip", "root", (0.1, -0.05, 0.0), rest=rest(), axes="XYZ",
              lower=(-1.0, -0.5, -0.2), upper=(2.0, 0.5, 0.7)),
        Joint("l_knee", "l_hip", (0.0, -0.42, 0.01), rest=rest()),
        Joint("r_hip", "root", (-0.1, -0.05, 0.0), rest=rest()),
        Joint("r_knee", "r_hip", (0.0, -0.42, 0.01), rest=rest()),
    ]
    sites = [EndSite("skull_tip", "head", (0.0, 0.2, 0.0)),
             EndSite("l_heel", "l_knee", (0.0, -0.43, -0.05))]
    sk = Skeleton(tuple(joints), tuple(sites), "tester")
    t = np.linspace(0, 1, frames)[:, None]
    axes = rng.normal(size=(1, len(joints), 3))
    angles = 0.8 * np.sin(2 * np.pi * t + rng.uniform(0, 6, size=(1, len(joints))))
    local = quat_from_axis_angle(axes, angles)
    from manikin.rotations import quat_multiply

    rot = quat_multiply(np.broadcast_to(sk.rest_rotations, local.shape), local)
    root = np.array([0.0, 0.9, 0.0]) + np.concatenate([t * 0.5, 0.02 * np.sin(6 * t),
                                                       0 * t], axis=1)
    return Motion(sk, rot, root, frame_time=1 / 24, name="tester")


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
@pytest.mark.parametrize("rest", [False, True], ids=["identity_rest", "rest_baked"])
def test_round_trip_world_positions(tmp_path, ext, rest):
    m = _figure(rest)
    path = tmp_path / f"fig{ext}"
    save_hanim(m, path)
    back = load_hanim(path)
    assert back.skeleton.names == m.skeleton.names
    assert back.n_frames == m.n_frames
    assert back.frame_time == pytest.approx(m.frame_time, rel=1e-9)
    scale = np.ptp(m.positions(True).reshape(-1, 3), axis=0).max()
    np.testing.assert_allclose(back.positions(end_sites=True), m.positions(end_sites=True),
                               atol=1e-8 * scale)
    # H-Anim has identity rest rotations: the rest pose is baked into the joint rotations
    assert np.allclose(back.skeleton.rest_rotations, [1, 0, 0, 0])
    if not rest:  # identity rests: the X3D joint rotation IS the local rotation
        assert same_quat(back.rotations, m.rotations, 1e-12)


def test_rest_rotation_baked_counter_example(tmp_path):
    """A root turned 90° about Z in its rest pose: the child's centre is the rotated offset
    (a writer that wrote raw offsets would put it at +Y instead of -X)."""
    rz = tuple(quat_from_axis_angle(np.array([0, 0, 1.0]), math.pi / 2))
    sk = Skeleton((Joint("a", None, (0, 1, 0), "free", rest=rz), Joint("b", "a", (0, 1, 0))))
    m = Motion(sk, np.broadcast_to(sk.rest_rotations, (2, 2, 4)).copy(),
               np.array([[0, 1, 0], [0, 1, 0.0]]))
    save_hanim(m, tmp_path / "a.x3d")
    root = ET.parse(tmp_path / "a.x3d").getroot()
    centers = {j.get("name"): j.get("center") for j in root.iter("HAnimJoint") if j.get("name")}
    assert [float(x) for x in centers["b"].split()] == pytest.approx([-1, 1, 0], abs=1e-12)
    joint_a = next(j for j in root.iter("HAnimJoint") if j.get("name") == "a")
    assert joint_a.get("rotation") is None  # rest pose: no rotation in the file
    back = load_hanim(tmp_path / "a.x3d")
    np.testing.assert_allclose(back.positions()[0], m.positions()[0], atol=1e-12)


def test_xml_structure(tmp_path):
    m = _figure(False)
    save_hanim(m, tmp_path / "f.x3d")
    root = ET.parse(tmp_path / "f.x3d").getroot()
    assert root.tag == "X3D" and root.get("version") == "4.0"
    hum = root.find("Scene/HAnimHumanoid")
    assert hum.get("version") == "2.0" and hum.get("skeletalConfiguration") == "BASIC"
    kids = list(hum)
    skel = [k for k in kids if k.get("containerField") == "skeleton"]
    assert len(skel) == 1 and skel[0].tag == "HAnimJoint" and skel[0].get("name") == "root"
    uses = [k.get("USE") for k in kids if k.get("containerField") == "joints"]
    defs = {j.get("DEF"): j.get("name") for j in root.iter("HAnimJoint") if j.get("DEF")}
    assert [defs[u] for u in uses] == list(m.skeleton.names)
    # a segment with a visible shape under every joint
    for j in root.iter("HAnimJoint"):
        if j.get("DEF"):
            seg = j.find("HAnimSegment")
            assert seg is not None and seg.find(".//Shape") is not None
    # limits: llimit / ulimit on l_hip
    hip = next(j for j in root.iter("HAnimJoint") if j.get("name") == "l_hip")
    assert [float(x) for x in hip.get("llimit").split()] == [-1.0, -0.5, -0.2]
    assert [float(x) for x in hip.get("ulimit").split()] == [2.0, 0.5, 0.7]
    # the animation: TimeSensor -> interpolators -> joints
    routes = root.findall("Scene/ROUTE")
    to_joints = {(r.get("toNode"), r.get("toField")) for r in routes}
    assert ("hanim_l_knee", "set_rotation") in to_joints
    assert ("hanim_root", "set_translation") in to_joints
    sensor = root.find("Scene/TimeSensor")
    assert sensor.get("loop") == "true"
    assert float(sensor.get("cycleInterval")) == pytest.approx((m.n_frames - 1) / 24)


def test_limits_read_back(tmp_path):
    m = _figure(False)
    for ext in (".x3d", ".x3dv", ".wrl"):
        save_hanim(m, tmp_path / f"f{ext}")
        j = load_hanim(tmp_path / f"f{ext}").skeleton.joint("l_hip")
        assert tuple(j.lower) == (-1.0, -0.5, -0.2) and tuple(j.upper) == (2.0, 0.5, 0.7)


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
def test_loa2_keeps_every_joint_kind_axes_limits_and_name(tmp_path, ext):
    from manikin.models import humanoid

    sk = humanoid(loa=2)
    assert len(sk.names) >= 71 and {"hinge", "universal", "ball"} <= set(sk.kinds)
    save_hanim(sk, tmp_path / f"adult{ext}")
    back = load_hanim(tmp_path / f"adult{ext}").skeleton
    assert back.names == sk.names
    for j, name in enumerate(sk.names):
        k = back.index(name)
        assert back.kinds[k] == sk.kinds[j], name
        n = int(sk.n_axes[j])
        assert int(back.n_axes[k]) == n, name
        np.testing.assert_allclose(back.axes[k, :n], sk.axes[j, :n], atol=1e-12, err_msg=name)
        np.testing.assert_allclose(back.lower[k, :n], sk.lower[j, :n], rtol=1e-9, err_msg=name)
        np.testing.assert_allclose(back.upper[k, :n], sk.upper[j, :n], rtol=1e-9, err_msg=name)
    # in the file: every limited joint has llimit/ulimit (zero ranges on its locked axes)
    scene = parse_file(tmp_path / f"adult{ext}")
    limited = [n for n in scene.walk() if n.type in ("HAnimJoint", "Joint")
               and n.floats("llimit", ())]
    assert len(limited) == sum(np.all(np.isfinite(sk.lower[j, :int(sk.n_axes[j])]))
                               for j in range(len(sk.names)) if sk.kinds[j] != "free")
    elbow = next(n for n in limited if n.string("name") == "l_elbow")
    lo, hi = elbow.floats("llimit"), elbow.floats("ulimit")
    assert lo[1:] == [0.0, 0.0] and hi[1:] == [0.0, 0.0] and lo[0] < 0


def test_hinge_axis_by_limit_orientation_fixed_and_open_joints(tmp_path):
    axis = np.array([0.3, 0.2, 0.9]) / np.linalg.norm([0.3, 0.2, 0.9])
    sk = Skeleton((
        Joint("root", None, (0.0, 1.0, 0.0), "free"),
        Joint("tilted", "root", (0.0, 0.3, 0.0), "hinge", axes=tuple(axis), lower=(-0.4,),
              upper=(1.1,)),
        Joint("open", "tilted", (0.0, 0.3, 0.0), "hinge", axes="Z"),
        Joint("wrist", "open", (0.0, 0.2, 0.0), "universal", axes="ZX", lower=(-0.1, -0.2),
              upper=(0.3, 0.4)),
        Joint("weld", "wrist", (0.0, 0.1, 0.0), "fixed"),
    ), name="odd")
    for ext in (".x3d", ".x3dv", ".wrl"):
        save_hanim(sk, tmp_path / f"odd{ext}")
        b = load_hanim(tmp_path / f"odd{ext}").skeleton
        assert b.kinds == ("free", "hinge", "hinge", "universal", "fixed")
        np.testing.assert_allclose(b.axes[1, 0], axis, atol=1e-9)
        assert tuple(b.lower[1, :1]) == pytest.approx((-0.4,)) and b.upper[1, 0] == 1.1
        np.testing.assert_allclose(b.axes[2, 0], [0, 0, 1]) and np.isinf(b.upper[2, 0])
        np.testing.assert_allclose(b.axes[3, :2], [[0, 0, 1], [1, 0, 0]])
        assert tuple(b.lower[3, :2]) == pytest.approx((-0.1, -0.2))


def test_kinds_inferred_from_zero_ranges_without_manikin_info(tmp_path):
    # an H-Anim file by another tool: no manikin_joint info; locked axes have zero ranges
    (tmp_path / "h.x3d").write_text(
        "<X3D profile='Immersive' version='4.0'><Scene>"
        "<HAnimHumanoid name='h' version='2.0' info='\"authorName=someone\"'>"
        "<HAnimJoint containerField='skeleton' DEF='r' name='humanoid_root' center='0 1 0'>"
        "<HAnimJoint DEF='k' name='l_knee' center='0 0.5 0' llimit='0 0 0' ulimit='2.2 0 0'>"
        "<HAnimJoint DEF='a' name='l_talocrural' center='0 0.1 0' llimit='-0.3 0 -0.4' "
        "ulimit='0.8 0 0.5'>"
        "<HAnimJoint DEF='t' name='l_metatarsophalangeal_2' center='0 0 0.1' llimit='-1 -1 -1' "
        "ulimit='1 1 1'/>"
        "</HAnimJoint></HAnimJoint></HAnimJoint></HAnimHumanoid></Scene></X3D>")
    b = load_hanim(tmp_path / "h.x3d").skeleton
    assert b.kinds == ("free", "hinge", "universal", "ball")
    assert b.upper[1, 0] == 2.2 and tuple(b.lower[2, :2]) == (-0.3, -0.4)
    np.testing.assert_allclose(b.axes[2, :2], [[1, 0, 0], [0, 0, 1]])
    (tmp_path / "bad.x3dv").write_text(
        "#X3D V4.0 utf8\nPROFILE Immersive\nHAnimHumanoid { info [ \"manikin_joint=hinge XY "
        "j\" ] skeleton [ HAnimJoint { name \"j\" } ] }\n")
    with pytest.raises(ParseError, match="manikin_joint=hinge XY"):
        load_hanim(tmp_path / "bad.x3dv")


def test_vrml97_declares_hanim11_protos(tmp_path):
    save_hanim(_figure(False), tmp_path / "f.wrl")
    text = (tmp_path / "f.wrl").read_text()
    assert text.startswith("#VRML V2.0 utf8")
    scene = parse_file(tmp_path / "f.wrl")
    assert {"Humanoid", "Joint", "Segment", "Site"} <= set(scene.protos)
    assert "HAnim" not in re.sub(r"#.*", "", text)  # no X3D node names in VRML97
    hum = next(n for n in scene.walk() if n.type == "Humanoid")
    assert len(hum.nodes("joints")) == 7 and hum.nodes("humanoidBody")


def test_skeleton_and_single_frame(tmp_path):
    from manikin.models import humanoid

    sk = humanoid(loa=1)
    save_hanim(sk, tmp_path / "h.x3dv")
    text = (tmp_path / "h.x3dv").read_text()
    assert "TimeSensor" not in text
    back = load_hanim(tmp_path / "h.x3dv", names="hanim2")
    assert back.n_frames == 1 and back.skeleton.names == sk.names
    np.testing.assert_allclose(back.skeleton.rest_positions(), sk.rest_positions(), atol=1e-9)


def test_bvh_x3d_bvh_round_trip(tmp_path):
    import manikin

    src = manikin.load_bvh(BVH / "pybvh_bvh_test1_mixed_orders.bvh")
    save_hanim(src, tmp_path / "a.x3d")
    manikin.save_bvh(load_hanim(tmp_path / "a.x3d"), tmp_path / "b.bvh")
    back = manikin.load_bvh(tmp_path / "b.bvh")
    assert back.skeleton.names == src.skeleton.names and back.n_frames == src.n_frames
    pa, pb = src.positions(), back.positions()
    size = np.ptp(pa.reshape(-1, 3), axis=0).max()
    assert np.abs(pa - pb).max() <= 1e-6 * size


def test_humanoid_transform_applied(tmp_path):
    """A humanoid scale / translation (as in Jin's LOA4 file) scales and moves the figure."""
    text = """#X3D V4.0 utf8
PROFILE Immersive
DEF H HAnimHumanoid { scale 0.5 0.5 0.5 translation 1 0 0
  skeleton [ DEF R HAnimJoint { name "humanoid_root" center 0 2 0 children [
    DEF K HAnimJoint { name "vl5" center 0 3 0 } ] } ]
  joints [ USE R USE K ] }
"""
    (tmp_path / "s.x3dv").write_text(text)
    m = load_hanim(tmp_path / "s.x3dv")
    np.testing.assert_allclose(m.positions()[0], [[1, 1, 0], [1, 1.5, 0]])


def _with_translations(m: Motion) -> Motion:
    """Joints with position channels (BVH files with translations on every joint)."""
    T, J = m.rotations.shape[:2]
    tr = np.broadcast_to(m.skeleton.offsets, (T, J, 3)).copy()
    tr[:, 1] += np.linspace(0, 0.1, T)[:, None] * [1, 0.5, 0]
    tr[:, 4] += 0.05
    return Motion(m.skeleton, m.rotations, m.root_positions, tr, m.frame_time)


@pytest.mark.parametrize("ext", [".x3d", ".wrl"])
@pytest.mark.parametrize("rest", [False, True], ids=["identity_rest", "rest_baked"])
def test_round_trip_with_translations(tmp_path, ext, rest):
    m = _with_translations(_figure(rest))
    save_hanim(m, tmp_path / f"t{ext}")
    text = (tmp_path / f"t{ext}").read_text()
    assert "hanim_spine_PosInterp" in text  # an animated joint translation
    back = load_hanim(tmp_path / f"t{ext}")
    assert back.translations is not None
    np.testing.assert_allclose(back.positions(True), m.positions(True), atol=1e-8)


@pytest.mark.parametrize("path, clip", [(NANCY, "Walk_Time"), (JOE_X3DV, None)])
def test_keys_as_clip(path, clip):
    """The keys kept as an animation.Clip: baking it equals reading the file at that rate."""
    from manikin.io.hanim import load_hanim_clip

    c = load_hanim_clip(path, clip=clip)
    m = load_hanim(path, clip=clip, fps=30)
    assert c.skeleton.names == m.skeleton.names
    assert c.duration == pytest.approx(m.duration, abs=1 / 30)
    k = c.rotation_tracks["r_knee"]
    text = path.read_text(encoding="utf-8-sig")
    interp = "r_kneeRotInterp_BasicWalk" if clip else "r_kneeRotInterp"
    keys = re.search(interp + r" OrientationInterpolator \{\s*key \[([^\]]*)\]", text).group(1)
    n_keys = len(keys.replace(",", " ").split())
    assert k.n_keys == n_keys  # the file's keys, not frames
    baked = c.bake(fps=30)
    np.testing.assert_allclose(baked.positions()[: m.n_frames], m.positions()[: baked.n_frames],
                               atol=1e-9)


def _clip(rest: bool):
    from manikin.animation import Clip, RotationTrack, TranslationTrack

    sk = _figure(rest).skeleton
    rng = np.random.default_rng(11)
    tracks = [
        TranslationTrack("root", [0.0, 0.5, 2.0], [[0, 0.9, 0], [0.2, 0.95, 0], [1, 0.9, 0.1]]),
        RotationTrack("l_hip", [0.0, 0.3, 1.1, 2.0], quat_normalize(rng.normal(size=(4, 4)))),
        RotationTrack("r_knee", [0.2, 1.0, 1.6], quat_normalize(rng.normal(size=(3, 4))),
                      "step"),
        TranslationTrack("spine", [0.0, 1.0], [[0, 0.2, -0.01], [0.05, 0.25, 0]]),
    ]
    return Clip("moves", tracks, loop=True, skeleton=sk)


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
@pytest.mark.parametrize("rest", [False, True], ids=["identity_rest", "rest_baked"])
def test_clip_written_at_its_keys(tmp_path, ext, rest):
    from manikin.io.hanim import load_hanim_clip

    clip = _clip(rest)
    save_hanim(clip, tmp_path / f"c{ext}")
    scene = parse_file(tmp_path / f"c{ext}")
    hip = scene.defs["hanim_l_hip_RotInterp"]
    assert hip.floats("key") == pytest.approx([0.0, 0.15, 0.55, 1.0])  # keys / duration 2 s
    assert scene.defs["hanim_Clock"].boolean("loop") is True
    back = load_hanim(tmp_path / f"c{ext}", fps=50)
    times = np.arange(back.n_frames - 1) / 50  # a looping clip wraps at its duration
    ref = clip.sample_arrays(times)
    expected = manikin_fk(clip.skeleton, ref)
    np.testing.assert_allclose(back.positions()[:-1], expected, atol=1e-8)
    again = load_hanim_clip(tmp_path / f"c{ext}")
    assert again.rotation_tracks["l_hip"].n_keys == 4 and again.loop


def manikin_fk(sk, arrays):
    import manikin

    rot, root, tr = arrays
    return manikin.forward_kinematics(sk, rot, root, tr)[1]


def test_def_names_never_clash(tmp_path):
    """Joints named like the writer's own nodes still get unique DEF names."""
    names = ["Clock", "Humanoid", "seg_a", "a", "a_RotInterp", "hanim_a"]
    sk = Skeleton(tuple(Joint(n, None if k == 0 else names[k - 1], (0, 1 if k == 0 else 0.1, 0))
                        for k, n in enumerate(names)))
    rot = np.broadcast_to(sk.rest_rotations, (3, 6, 4)).copy()
    rot[1] = quat_from_axis_angle(np.array([1.0, 0, 0]), np.full(6, 0.3))
    m = Motion(sk, rot, np.zeros((3, 3)))
    for ext in (".x3d", ".x3dv"):
        save_hanim(m, tmp_path / f"d{ext}")
        text = (tmp_path / f"d{ext}").read_text()
        defs = re.findall(r"DEF[=' ]+'?([A-Za-z0-9_]+)", text)
        assert len(defs) == len(set(defs))
        np.testing.assert_allclose(load_hanim(tmp_path / f"d{ext}").positions(), m.positions(),
                                   atol=1e-9)


def test_site_named_like_a_joint_keeps_both(tmp_path):
    """An HAnimSite whose name is a joint's name gets a unique name; the joint keeps its own
    position (names are the keys of ``manikin positions --json``, a clash would drop a joint)."""
    sk = Skeleton((Joint("root", None, (0, 1, 0), "free"), Joint("knee", "root", (0, -0.5, 0))),
                  (EndSite("knee_end", "knee", (0, 0, 0.2)),))
    m = Motion(sk, np.broadcast_to(sk.rest_rotations, (2, 2, 4)).copy(), np.zeros((2, 3)))
    save_hanim(m, tmp_path / "s.x3d")
    text = (tmp_path / "s.x3d").read_text().replace('name="knee_end"', 'name="knee"')
    (tmp_path / "c.x3d").write_text(text)
    back = load_hanim(tmp_path / "c.x3d")
    names = list(back.skeleton.names) + list(back.skeleton.end_site_names)
    assert len(names) == len(set(names))
    assert back.skeleton.names == ("root", "knee") and back.skeleton.end_site_names[0] != "knee"
    np.testing.assert_allclose(back.positions(end_sites=True)[0], m.positions(end_sites=True)[0],
                               atol=1e-9)


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
def test_motion_without_frames_written_as_rest_pose(tmp_path, ext):
    """A BVH file may have ``Frames: 0`` (a skeleton only); writing it gives the rest pose."""
    sk = Skeleton((Joint("root", None, (0, 1, 0), "free"), Joint("knee", "root", (0, -0.5, 0))))
    m = Motion(sk, np.zeros((0, 2, 4)), np.zeros((0, 3)))
    save_hanim(m, tmp_path / f"z{ext}")
    back = load_hanim(tmp_path / f"z{ext}")
    assert back.skeleton.names == sk.names
    np.testing.assert_allclose(back.skeleton.rest_positions(), sk.rest_positions(), atol=1e-12)
