"""MJCF export: MuJoCo loads and simulates what manikin writes, and its forward kinematics of the
exported model equals manikin's to 1e-9 (several poses inside the joints' limits)."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.cli import main
from manikin.constraints import random_rotations
from manikin.io.mjcf import (
    SEGMENT_MASS_FRACTIONS,
    format_mjcf,
    load_mjcf,
    qpos_from_motion,
    save_mjcf,
)
from manikin.rotations.quaternion import quat_apply, quat_multiply

mujoco = pytest.importorskip("mujoco")

DATA = Path(__file__).resolve().parents[1] / "data"
Z_UP = np.array([0.5, 0.5, 0.5, 0.5])
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _mjcf(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_mjcf(DATA / "mjcf" / name)


FIGURES = {
    "humanoid_loa2": (lambda: manikin.models.humanoid(), Z_UP),
    "humanoid_loa1_child": (lambda: manikin.models.humanoid(stature=1.2, loa=1, age="child"),
                            Z_UP),
    "dog": (lambda: manikin.models.dog(), Z_UP),
    "cmu_style_mjcf": (lambda: _mjcf("cmu_style_humanoid.xml"), IDENTITY),
    "slide_robot_mjcf": (lambda: _mjcf("slide_robot.xml"), IDENTITY),
    "unitree_h1_urdf": (lambda: manikin.load_urdf(DATA / "urdf" / "unitree_h1.urdf"), IDENTITY),
}


def _poses(sk, n=5, seed=3):
    rng = np.random.default_rng(seed)
    rot = random_rotations(sk, n, seed=seed)
    root = sk.offsets[0] + (rng.uniform(-1, 1, (n, 3)) if sk.kinds[0] == "free" else 0.0)
    tr = None
    if "prismatic" in sk.kinds or "free" in sk.kinds[1:]:
        tr = np.broadcast_to(sk.offsets, (n, *sk.offsets.shape)).copy()
        moving = [i for i, k in enumerate(sk.kinds) if k == "prismatic" or (k == "free" and i)]
        for i in moving:
            step = rng.uniform(-0.05, 0.05, (n, 3))
            if sk.kinds[i] == "prismatic":  # along the axis only
                step = (step @ sk.axes[i, 0])[:, None] * quat_apply(sk.rest_rotations[i],
                                                                    sk.axes[i, 0])
            tr[:, i] += step
    return rot, root, tr


@pytest.mark.parametrize("key", FIGURES)
def test_mujoco_fk_of_the_export_equals_manikin(key):
    make, up = FIGURES[key]
    sk = make()
    m = mujoco.MjModel.from_xml_string(format_mjcf(sk))
    d = mujoco.MjData(m)
    rot, root, tr = _poses(sk)
    qpos = qpos_from_motion(sk, rot, root, tr)
    assert qpos.shape == (5, m.nq)
    wr, wp = manikin.forward_kinematics(sk, rot, root, tr)
    for k in range(len(qpos)):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(m, d)
        for b in range(1, m.nbody):
            i = sk.index(m.body(b).name)
            assert np.abs(quat_apply(up, wp[k, i]) - d.xpos[b]).max() < 1e-9, (k, sk.names[i])
            qa, qb = quat_multiply(up, wr[k, i]), d.xquat[b]
            assert min(np.abs(qa - qb).max(), np.abs(qa + qb).max()) < 1e-9, (k, sk.names[i])
    # the model simulates: a few hundred steps from rest stay finite
    d = mujoco.MjData(m)
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))


def test_humanoid_limits_and_masses():
    sk = manikin.models.humanoid()
    m = mujoco.MjModel.from_xml_string(format_mjcf(sk))
    knee = m.joint("l_knee")
    i = sk.index("l_knee")
    assert knee.type[0] == mujoco.mjtJoint.mjJNT_HINGE and bool(knee.limited[0])
    np.testing.assert_allclose(knee.range, [sk.lower[i, 0], sk.upper[i, 0]])
    hip = sk.index("l_hip")  # a ball with an Euler box: one hinge per axis, in its order
    for k, letter in enumerate(sk.joints[hip].axes.lower()):
        j = m.joint(f"l_hip_{letter}")
        np.testing.assert_allclose(j.range, [sk.lower[hip, k], sk.upper[hip, k]])
    assert m.body_mass.sum() == pytest.approx(70.0)
    thigh = m.body("l_hip").mass[0]
    assert thigh == pytest.approx(SEGMENT_MASS_FRACTIONS["thigh"] * 70.0)
    legs = sum(m.body(n).mass[0] for n in sk.names if n.startswith("l_") and any(
        s in n for s in ("hip", "knee", "talo", "tarso", "metatarso", "tarsal")))
    assert legs == pytest.approx(0.161 * 70.0)


def test_clip_as_keyframes_and_npy(tmp_path):
    clip = manikin.load_bvh(DATA / "bvh" / "cmu_131_03_maxfriendly_meters.bvh")
    clip = manikin.Motion(clip.skeleton, clip.rotations[:20], clip.root_positions[:20],
                          frame_time=clip.frame_time)
    out = tmp_path / "clip.xml"
    save_mjcf(clip, out)
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nkey == 20
    assert m.key_time[3] == pytest.approx(3 * clip.frame_time)
    d = mujoco.MjData(m)
    wr, wp = manikin.forward_kinematics(clip.skeleton, clip.rotations, clip.root_positions)
    for k in (0, 7, 19):
        mujoco.mj_resetDataKeyframe(m, d, k)
        mujoco.mj_kinematics(m, d)
        for b in range(1, m.nbody):
            i = clip.skeleton.index(m.body(b).name)
            assert np.abs(quat_apply(Z_UP, wp[k, i]) - d.xpos[b]).max() < 1e-9
    assert main(["convert", str(DATA / "bvh" / "cmu_131_03_maxfriendly_meters.bvh"),
                 str(tmp_path / "clip.npy"), "-q"]) == 0
    qpos = np.load(tmp_path / "clip.npy")
    assert qpos.shape[1] == m.nq
    np.testing.assert_allclose(qpos[:20], m.key_qpos, atol=1e-12)


def test_convert_hanim_file_to_mjcf_and_back(tmp_path):
    out = tmp_path / "joe.xml"
    assert main(["convert", str(DATA / "hanim" / "JoeDemo5JoeSkin5.x3d"), str(out), "-q"]) == 0
    figure = manikin.io.load(DATA / "hanim" / "JoeDemo5JoeSkin5.x3d").skeleton
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.nbody - 1 == len(figure.names)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = load_mjcf(out)
    assert back.names == figure.names and back.end_site_names == figure.end_site_names
    # the read-back model is the figure turned Z-up
    np.testing.assert_allclose(back.rest_points(), quat_apply(Z_UP, figure.rest_points()),
                               atol=1e-9)


def test_mjcf_round_trip_keeps_the_tree():
    sk = _mjcf("cmu_style_humanoid.xml")
    back = manikin.io.mjcf.parse_mjcf(format_mjcf(sk))
    assert back.names == sk.names and back.kinds == sk.kinds
    np.testing.assert_allclose(back.rest_points(), sk.rest_points(), atol=1e-12)
    np.testing.assert_allclose(back.lower, sk.lower)
    np.testing.assert_allclose(back.upper, sk.upper)


def test_bad_mass_and_reserved_name():
    with pytest.raises(manikin.ShapeError, match="mass"):
        format_mjcf(manikin.models.dog(), mass=-1)
    world = manikin.Skeleton((manikin.Joint("world", None, kind="free"),))
    with pytest.raises(manikin.ShapeError, match="reserves the name"):
        format_mjcf(world)
