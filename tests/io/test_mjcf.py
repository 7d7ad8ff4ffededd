"""MJCF import checked against MuJoCo itself: body world positions and orientations from
``mj_kinematics`` equal manikin's forward kinematics of ``pose_from_qpos`` to 1e-9."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin.cli import main
from manikin.io.mjcf import load_mjcf, pose_from_qpos, qpos_size, reference_qpos
from manikin.kinematics import end_site_positions, forward_kinematics

mujoco = pytest.importorskip("mujoco")

DATA = Path(__file__).resolve().parents[1] / "data" / "mjcf"
CMU = DATA / "cmu_style_humanoid.xml"
HUMANOID = DATA / "mujoco_style_humanoid.xml"
ROBOT = DATA / "slide_robot.xml"
MODELS = [CMU, HUMANOID, ROBOT]


def _load(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tendon / equality warnings have their own test
        return load_mjcf(path)


def _random_qpos(m, rng, scale=1.0):
    q = m.qpos0.copy() + rng.uniform(-scale, scale, m.nq)
    for j in range(m.njnt):
        if m.jnt_type[j] in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            a = m.jnt_qposadr[j] + (3 if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE else 0)
            q[a:a + 4] /= np.linalg.norm(q[a:a + 4])
    return q


def _quat_close(a, b) -> float:
    return float(min(np.abs(a - b).max(), np.abs(a + b).max()))


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.stem)
def test_fk_equals_mujoco_on_every_body(path):
    sk = _load(path)
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    assert len(sk.names) == m.nbody - 1 + ("world" in sk.names)
    assert qpos_size(sk) == m.nq
    np.testing.assert_allclose(reference_qpos(sk), m.qpos0, atol=1e-12)
    rng = np.random.default_rng(13)
    qs = [m.qpos0.copy()] + [_random_qpos(m, rng) for _ in range(6)]
    poses = pose_from_qpos(sk, np.stack(qs))  # batched over the 7 configurations
    wr, wp = forward_kinematics(sk, poses.rotations, poses.root_position, poses.translations)
    sites = end_site_positions(sk, wr, wp)
    for k, q in enumerate(qs):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for b in range(1, m.nbody):
            i = sk.index(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b))
            assert np.abs(wp[k, i] - d.xpos[b]).max() < 1e-9, (k, sk.names[i])
            assert _quat_close(wr[k, i], d.xquat[b]) < 1e-9, (k, sk.names[i])
        for s in range(m.nsite):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, s)
            e = sk.end_site_names.index(name)
            assert np.abs(sites[k, e] - d.site_xpos[s]).max() < 1e-9, (k, name)


def test_rest_pose_is_the_reference_configuration():
    """Frame 0 of a model is qpos0: the plain rest-pose FK (no pose_from_qpos) matches."""
    for path in MODELS:
        sk = _load(path)
        m = mujoco.MjModel.from_xml_path(str(path))
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        wp = sk.rest_positions()
        for b in range(1, m.nbody):
            i = sk.index(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b))
            assert np.abs(wp[i] - d.xpos[b]).max() < 1e-9


def test_cmu_style_humanoid_joint_mapping_and_limits():
    sk = _load(CMU)
    m = mujoco.MjModel.from_xml_path(str(CMU))
    assert sum(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE) == 56
    assert sk.joint("root").kind == "free"
    femur = sk.joint("lfemur")  # rz, ry, rx hinges -> a ball with Euler axes ZYX
    assert (femur.kind, femur.axes) == ("ball", "ZYX")
    np.testing.assert_allclose(femur.lower, np.radians([-60, -70, -160]))
    np.testing.assert_allclose(femur.upper, np.radians([70, 70, 20]))
    assert (sk.joint("lfoot").kind, sk.joint("lfoot").axes) == ("universal", "ZX")
    assert sk.joint("ltibia").kind == "hinge"
    assert sk.joint("lhipjoint").kind == "fixed"
    # every hinge's range, as MuJoCo compiled it, is on the skeleton
    for j in range(m.njnt):
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.jnt_bodyid[j])
        i = sk.index(body)
        k = [mj["name"] for mj in sk.metadata["mjcf_joints"] if mj["body"] == body].index(name)
        assert bool(m.jnt_limited[j])
        assert sk.lower[i, k] == pytest.approx(m.jnt_range[j, 0], abs=1e-12)
        assert sk.upper[i, k] == pytest.approx(m.jnt_range[j, 1], abs=1e-12)


def test_oblique_and_signed_axes():
    sk = _load(HUMANOID)
    # shoulders: two hinges about oblique axes -> a 3-DOF ball, MJCF hinges kept in metadata
    assert sk.joint("upper_arm_right").kind == "ball"
    knee = sk.joint("shin_right")  # one hinge about -Y with a range
    assert knee.kind == "hinge"
    np.testing.assert_allclose(sk.axes[sk.index("shin_right"), 0], [0, -1, 0])
    np.testing.assert_allclose([knee.lower[0], knee.upper[0]], np.radians([-160, 2]))
    # thigh_left: hinges about -X, -Z, +Y -> a ball XZY whose angles flip sign on -X and -Z
    thigh = sk.joint("thigh_left")
    assert (thigh.kind, thigh.axes) == ("ball", "XZY")
    np.testing.assert_allclose(thigh.lower, np.radians([-10, -35, -150]))
    np.testing.assert_allclose(thigh.upper, np.radians([30, 60, 20]))


def test_slides_refs_and_ball_range():
    sk = _load(ROBOT)
    assert sk.root == "world" and sk.children("world") == ("base", "cart")
    assert sk.joint("carriage").kind == "prismatic"
    assert (sk.joint("carriage").lower, sk.joint("carriage").upper) == ((-0.5,), (0.5,))
    assert sk.joint("column").kind == "free"  # a slide and a hinge in one body
    arm = sk.joint("arm")  # radian range [-1.5, 1.5] about ref 0.2
    assert arm.lower[0] == pytest.approx(-1.7) and arm.upper[0] == pytest.approx(1.3)
    wrist = sk.joint("wrist")
    assert wrist.kind == "ball" and wrist.swing == pytest.approx(1.2)
    assert "tool_tip" in sk.end_site_names


def test_ignored_elements_are_reported():
    with pytest.warns(UserWarning, match=r"ignored <tendon> \(mujoco_style_humanoid.xml:\d+\)"):
        sk = load_mjcf(HUMANOID)
    assert sk.metadata["mjcf_ignored"][0].startswith("<tendon>")
    with pytest.warns(UserWarning, match="ignored <equality>"):
        load_mjcf(ROBOT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # actuators, contacts and geoms are not worth a warning
        load_mjcf(CMU)


def test_public_api_and_load_by_extension(tmp_path):
    assert manikin.load_mjcf is load_mjcf
    sk = manikin.io.load(CMU)
    assert isinstance(sk, manikin.Skeleton) and sk.metadata["format"] == "mjcf"
    copy = tmp_path / "robot.mjcf"
    copy.write_bytes(CMU.read_bytes())
    assert manikin.io.load(copy).names == sk.names


def test_cli_info_and_positions(capsys):
    assert main(["info", str(CMU), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "xml" and info["joints"] == 31 and info["dof"] == 62
    assert info["up"] == "Z" and info["height"] == pytest.approx(info["extent"][2])
    assert main(["positions", str(CMU), "--frames", "0", "--end-sites", "--json"]) == 0
    pos = json.loads(capsys.readouterr().out)["0"]
    m = mujoco.MjModel.from_xml_path(str(CMU))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for b in range(1, m.nbody):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
        assert np.allclose(pos[name], d.xpos[b], atol=1e-9), name
    assert np.allclose(pos["head_top"], d.site_xpos[m.site("head_top").id], atol=1e-9)


def test_pose_from_qpos_checks_its_input():
    sk = _load(CMU)
    with pytest.raises(manikin.ShapeError, match=r"qpos: expected \(\.\.\., 63\)"):
        pose_from_qpos(sk, np.zeros(5))
    with pytest.raises(manikin.ShapeError, match="finite"):
        pose_from_qpos(sk, np.full(63, math.nan))
    with pytest.raises(manikin.ShapeError, match="did not come from an MJCF"):
        pose_from_qpos(manikin.models.dog(), np.zeros(3))
