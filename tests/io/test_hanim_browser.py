"""Exported H-Anim files in a real X3D browser: X_ITE 15 in headless Chromium.

Every file must load without an error or warning, list every joint, and move as the clip says:
at two moments the joint positions X_ITE composes (its own Transform matrices) match manikin's
forward kinematics of the clip at the TimeSensor fraction X_ITE reports. One browser page for
the whole session. Needs ``npm ci --prefix tests/validators`` and Debian's chromium (skipped
with the reason otherwise; a failure under ``CI=true``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from validators import harness

import manikin
from manikin import Joint, Motion, Skeleton
from manikin.io.hanim import load_hanim, save_hanim
from manikin.rotations import quat_from_axis_angle, quat_multiply, quat_normalize, quat_slerp

TESTS = Path(__file__).resolve().parents[1]

BVH = TESTS / "data" / "bvh"
HANIM = TESTS / "data" / "hanim"


@pytest.fixture(scope="session")
def xite(tmp_path_factory, chromium):
    browser = harness.XiteBrowser(tmp_path_factory.mktemp("xite"), chromium)
    yield browser
    browser.close()


def _baked_figure():
    """Random rest rotations (baked into the file) and a root that walks and turns."""
    rng = np.random.default_rng(7)

    def rest():
        return tuple(quat_normalize(rng.normal(size=4)))

    sk = Skeleton((
        Joint("root", None, (0.0, 1.0, 0.0), "free", rest=rest()),
        Joint("spine", "root", (0.0, 0.3, 0.0), rest=rest()),
        Joint("head", "spine", (0.0, 0.4, 0.05), rest=rest()),
        Joint("l_hip", "root", (0.1, -0.05, 0.0), rest=rest()),
        Joint("l_knee", "l_hip", (0.0, -0.45, 0.0), rest=rest()),
        Joint("r_hip", "root", (-0.1, -0.05, 0.0), rest=rest()),
        Joint("r_knee", "r_hip", (0.0, -0.45, 0.0), rest=rest()),
    ), name="baked")
    T = 41
    t = np.linspace(0.0, 1.0, T)[:, None]
    axes = np.broadcast_to(rng.normal(size=(1, 7, 3)), (T, 7, 3))
    local = quat_from_axis_angle(axes, np.broadcast_to(1.2 * np.sin(2 * np.pi * t), (T, 7)))
    rot = quat_multiply(np.broadcast_to(sk.rest_rotations, local.shape), local)
    root = np.concatenate([0.3 * t, 1.0 + 0.05 * np.sin(4 * np.pi * t), 0 * t], axis=1)
    return Motion(sk, rot, root, frame_time=0.05, name="baked")


def _motion_at(m: Motion, fraction: float):
    x = min(max(fraction, 0.0), 1.0) * (m.n_frames - 1)
    i = min(int(math.floor(x)), m.n_frames - 2)
    u = x - i
    rot = quat_slerp(m.rotations[i], m.rotations[i + 1], u)
    root = m.root_positions[i] + u * (m.root_positions[i + 1] - m.root_positions[i])
    return rot, root


def _check_moves_as_clip(xite, m: Motion):
    size = float(np.ptp(m.positions().reshape(-1, 3), axis=0).max())
    samples = []
    for _ in range(2):
        got = xite.positions("hanim_Humanoid", "hanim_Clock")
        rot, root = _motion_at(m, got["fraction"])
        expected = manikin.forward_kinematics(m.skeleton, rot, root)[1]
        pos = np.array([got["positions"][n] for n in m.skeleton.names])
        assert np.abs(pos - expected).max() <= 1e-6 * size, got["fraction"]
        samples.append((got["fraction"], pos))
        xite.wait(400)
    (f0, p0), (f1, p1) = samples
    assert f0 != f1
    assert np.abs(p0 - p1).max() > 1e-3 * size  # the humanoid moved


CASES = {
    "bvh": lambda: manikin.load_bvh(BVH / "pybvh_bvh_test1_mixed_orders.bvh"),
    "baked_rest": _baked_figure,
}


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
@pytest.mark.parametrize("case", list(CASES))
def test_exported_file_plays_in_xite(xite, tmp_path, ext, case):
    m = CASES[case]()
    path = tmp_path / f"{case}{ext}"
    save_hanim(m, path)
    error, problems = xite.load(path)
    assert error is None
    assert problems == []
    info = xite.humanoid("hanim_Humanoid")
    assert info["joints"] == list(m.skeleton.names)
    if ext == ".wrl":
        assert info["type"] == "Humanoid" and {"Humanoid", "Joint", "Segment", "Site"} <= set(
            info["protos"])
        assert info["encoding"] == "VRML"
    else:
        assert info["type"] == "HAnimHumanoid"
    _check_moves_as_clip(xite, m)


def test_joint_rotation_matches_clip(xite, tmp_path):
    """Identity rest rotations: the X3D joint rotation X_ITE computes is our local rotation."""
    m = manikin.load_bvh(BVH / "pybvh_bvh_test1_mixed_orders.bvh")
    save_hanim(m, tmp_path / "rot.x3d")
    assert xite.load(tmp_path / "rot.x3d") == (None, [])
    name = m.skeleton.names[2]
    j = m.skeleton.index(name)
    seen = []
    for _ in range(2):
        s = xite.sample(f"hanim_{name}", "hanim_Clock")
        rot, _ = _motion_at(m, s["fraction"])
        w, x, y, z = rot[j]
        angle = 2 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
        assert harness.same_rotation(s["rotation"], [x, y, z, angle], 1e-9)
        seen.append(s["rotation"])
        xite.wait(400)
    assert not harness.same_rotation(*seen)


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
def test_static_model_loads(xite, tmp_path, ext):
    """The LOA2 figure with every joint's limits (llimit / ulimit, zero ranges on locked axes)
    and kinds (the humanoid's info strings) loads without a warning in every encoding."""
    from manikin.models import humanoid

    sk = humanoid(loa=2)
    save_hanim(sk, tmp_path / f"model{ext}")
    assert xite.load(tmp_path / f"model{ext}") == (None, [])
    got = xite.positions("hanim_Humanoid", None)["positions"]
    np.testing.assert_allclose([got[n] for n in sk.names], sk.rest_positions(), atol=1e-6)


@pytest.mark.parametrize("name", ["JoeHAnimKick1a.x3dv", "JoeDemo5JoeSkin5.x3d"])
def test_real_joe_same_joints_as_our_reader(xite, name):
    """X_ITE and manikin agree on Joe's joints (the file's missing sibling files, an Inline and
    a texture, and its routes to undefined nodes make X_ITE log 404s and warnings)."""
    error, problems = xite.load(HANIM / name)
    assert error is None
    assert not [p for p in problems if p.startswith("pageerror")]
    humanoid_def = "JoeHuman"
    info = xite.humanoid(humanoid_def)
    ours = load_hanim(HANIM / name)
    assert sorted(info["joints"]) == sorted(ours.skeleton.names)


@pytest.mark.parametrize("name, humanoid_def, sensor", [
    ("JoeHAnimKick1a.x3dv", "JoeHuman", "Ex_Time"),
    ("NancyPrototypes.wrl", "Humanoid", "Walk_Time"),
])
def test_real_files_move_as_our_reader_says(xite, name, humanoid_def, sensor):
    """Our reading of another tool's animation agrees with the X3D browser's playback."""
    error, _ = xite.load(HANIM / name)
    assert error is None
    # Nancy's walk is started by a TouchSensor; start it by hand (Joe's kick loops by itself)
    xite.evaluate("""(d) => { const b = X3D.getBrowser();
        b.currentScene.getNamedNode(d).startTime = b.getCurrentTime(); }""", sensor)
    xite.wait(300)
    ours = load_hanim(HANIM / name, clip=sensor, fps=2000)  # dense samples of the clip
    size = float(np.ptp(ours.positions().reshape(-1, 3), axis=0).max())
    got = xite.positions(humanoid_def, sensor)
    rot, root = _motion_at(ours, got["fraction"])
    expected = manikin.forward_kinematics(ours.skeleton, rot, root)[1]
    pos = np.array([got["positions"][n] for n in ours.skeleton.names])
    assert np.abs(pos - expected).max() <= 2e-4 * size


@pytest.mark.parametrize("ext", [".x3d", ".x3dv", ".wrl"])
def test_awkward_joint_names(xite, tmp_path, ext):
    """Names that are not identifiers get safe DEF names; the name strings survive."""
    names = ["mixamorig:Hips", "Left Up Leg", 'say "knee"', "<foot>&co", "Hips"]
    sk = Skeleton(tuple(Joint(n, None if k == 0 else names[k - 1], (0, 0.9 if k == 0 else -0.2,
                                                                   0)) for k, n in
                        enumerate(names)))
    m = Motion(sk, np.broadcast_to(sk.rest_rotations, (3, 5, 4)).copy(),
               np.array([[0, 0.9, 0], [0.1, 0.9, 0], [0.2, 0.9, 0]]))
    save_hanim(m, tmp_path / f"n{ext}")
    assert xite.load(tmp_path / f"n{ext}") == (None, [])
    assert xite.humanoid("hanim_Humanoid")["joints"] == names
    assert load_hanim(tmp_path / f"n{ext}").skeleton.names == tuple(names)


@pytest.mark.parametrize("ext", [".x3d", ".wrl"])
def test_clip_keys_play_in_xite(xite, tmp_path, ext):
    """A Clip written at its own keys (slerp, linear and step tracks, rest rotations baked)
    plays in X_ITE as the clip says."""
    from manikin.animation import Clip, RotationTrack, TranslationTrack

    sk = _baked_figure().skeleton
    rng = np.random.default_rng(2)
    clip = Clip("keys", [
        TranslationTrack("root", [0.0, 0.7, 1.5], [[0, 1, 0], [0.3, 1.1, 0], [0.6, 1, 0.2]]),
        RotationTrack("l_hip", [0.0, 0.5, 1.5], quat_normalize(rng.normal(size=(3, 4)))),
        RotationTrack("spine", [0.0, 0.75, 1.5], quat_normalize(rng.normal(size=(3, 4))),
                      "step"),
    ], loop=True, skeleton=sk)
    save_hanim(clip, tmp_path / f"clip{ext}")
    assert xite.load(tmp_path / f"clip{ext}") == (None, [])
    size = float(np.ptp(sk.rest_positions(), axis=0).max())
    for _ in range(2):
        got = xite.positions("hanim_Humanoid", "hanim_Clock")
        rot, root, tr = clip.sample_arrays(np.array(got["fraction"] * clip.duration))
        expected = manikin.forward_kinematics(sk, rot, root, tr)[1]
        pos = np.array([got["positions"][n] for n in sk.names])
        assert np.abs(pos - expected).max() <= 1e-6 * size
        xite.wait(300)
