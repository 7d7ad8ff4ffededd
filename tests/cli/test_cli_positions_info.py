"""``manikin positions`` and ``manikin info`` on real BVH files, against Blender's positions."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from manikin.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "bvh"


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def reference(name: str) -> dict:
    return json.loads((DATA / "reference_positions" / f"{name}.blender.json").read_text())


@pytest.mark.parametrize("name", [
    "pymo_AV_8Walk_Meredith_HVHA_Rep1", "pybvh_bvh_test1_mixed_orders",
    "cmu_131_03_maxfriendly_meters", "pybvh_rotation_first_root",
])
def test_positions_json_matches_blender(capsys, name):
    ref = reference(name)
    frames = ",".join(ref)
    code, out, err = run(capsys, "positions", DATA / f"{name}.bvh", "--frames", frames,
                         "--end-sites", "--json")
    assert code == 0 and err == ""
    got = json.loads(out)
    assert list(got) == list(ref)  # the frames asked for, in order, as strings
    every = np.array([v for joints in ref.values() for v in joints.values()])
    tol = 1e-6 * float((every.max(0) - every.min(0)).max())  # size of the reference data
    for frame, joints in ref.items():
        assert set(got[frame]) == set(joints)  # joints + non-zero end sites, Blender's names
        for joint, xyz in joints.items():
            assert len(got[frame][joint]) == 3
            np.testing.assert_allclose(got[frame][joint], xyz, rtol=0, atol=tol,
                                       err_msg=f"{name} {frame} {joint}")


def test_positions_without_end_sites_and_default_frames(capsys):
    code, out, _ = run(capsys, "positions", DATA / "pybvh_rotation_first_root.bvh", "--json")
    assert code == 0
    got = json.loads(out)
    assert list(got) == ["0", "1", "2", "3"]
    assert list(got["2"]) == ["Hips", "Spine", "Head", "LeftLeg"]
    assert got["0"]["Hips"] == [10.0, 50.0, -20.0]  # frame 0 = first row of motion data
    assert got["3"]["Hips"] == [13.0, 53.0, -17.0]


def test_positions_frame_ranges_and_text_output(capsys):
    code, out, _ = run(capsys, "positions", DATA / "fairmotion_sinusoidal.bvh", "--frames",
                       "0:120:40,119", "--json")
    assert code == 0 and list(json.loads(out)) == ["0", "40", "80", "119"]
    code, out, _ = run(capsys, "positions", DATA / "fairmotion_sinusoidal.bvh", "--frames", "5")
    rows = [line.split("\t") for line in out.strip().splitlines()]
    assert [r[:2] for r in rows] == [["5", "base"], ["5", "child1"], ["5", "child2"],
                                     ["5", "child3"]]
    ref = reference("fairmotion_sinusoidal")["5"]
    for r in rows:
        np.testing.assert_allclose([float(x) for x in r[2:]], ref[r[1]], atol=1e-6)


@pytest.mark.parametrize("frames, words", [
    ("0,4", "frame 4 out of range"),
    ("-1", "frame -1 out of range"),
    ("zero", "'zero' is not a frame number"),
    ("0,,1", "empty item"),
    ("0:9", "past the last frame"),
    ("3:1", "selects no frames"),
])
def test_positions_bad_frames(capsys, frames, words):
    code, out, err = run(capsys, "positions", DATA / "pybvh_rotation_first_root.bvh",
                         "--frames", frames, "--json")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and words in err and err.startswith("manikin positions: error:")


def test_positions_missing_and_malformed_files(capsys, tmp_path):
    code, out, err = run(capsys, "positions", tmp_path / "missing.bvh", "--json")
    assert code == 1 and out == "" and err.count("\n") == 1
    assert "missing.bvh" in err and "no such file" in err
    bad = tmp_path / "bad.bvh"
    text = (DATA / "pybvh_rotation_first_root.bvh").read_text().replace("Zposition\n",
                                                                        "Wposition\n")
    bad.write_text(text)
    code, out, err = run(capsys, "positions", bad, "--json")
    assert code == 1 and out == "" and err.count("\n") == 1
    assert f"{bad}:5:" in err and "Wposition" in err


def test_no_traceback_through_the_real_command(tmp_path):
    cmd = [sys.executable, "-m", "manikin.cli", "positions",
           str(DATA / "pybvh_rotation_first_root.bvh"), "--frames", "0,100", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and proc.stdout == ""
    assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert "frame 100 out of range: the file has 4 frames (0..3)" in proc.stderr
    ok = subprocess.run(cmd[:-3] + ["--frames", "1", "--end-sites", "--json"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    ref = reference("pybvh_rotation_first_root")["1"]
    got = json.loads(ok.stdout)["1"]
    assert set(got) == set(ref)
    np.testing.assert_allclose([got[k] for k in ref], list(ref.values()), atol=1e-5)


def test_info_json_for_a_file(capsys):
    code, out, err = run(capsys, "info", DATA / "cmu_131_02_maxfriendly.bvh", "--json")
    assert code == 0 and err == ""
    info = json.loads(out)
    assert info["joints"] == 31 and info["end_sites"] == 7
    assert info["dof"] == 96 and info["channels"] == 96
    assert info["frames"] == 1247 and info["frame_time"] == 0.0083333
    assert info["frame_time_text"] == ".0083333"
    assert info["rotation_orders"] == {"ZYX": 19, "ZXY": 12}
    assert info["joints_with_position_channels"] == ["Hips"]
    assert info["joint_names"][:3] == ["Hips", "LHipJoint", "LeftHip"]
    # height = +Y extent of the rest pose: compare with the data's own rest pose
    from manikin import load_bvh

    assert info["height"] == pytest.approx(load_bvh(DATA / "cmu_131_02_maxfriendly.bvh")
                                           .skeleton.height(), rel=1e-12)
    assert 24 < info["height"] < 25


def test_info_text_for_a_file(capsys):
    code, out, _ = run(capsys, "info", DATA / "pybvh_bvh_test3_fingers.bvh")
    assert code == 0
    assert "joints:     60 (+ 13 end sites)" in out
    assert "DOF:        183" in out
    assert "frames:     100" in out
    assert "frame time: 0.008333 s" in out
    assert "height:" in out


def test_info_errors(capsys, tmp_path):
    code, out, err = run(capsys, "info", tmp_path / "none.bvh")
    assert code == 1 and out == "" and "no such file" in err and err.count("\n") == 1
    other = tmp_path / "notes.txt"
    other.write_text("hello")
    code, _, err = run(capsys, "info", other)
    assert code == 1 and "unknown file type '.txt'" in err


def test_info_model_name(capsys):
    try:
        from manikin.models import load_model  # noqa: F401 - written by another developer
    except (ImportError, AttributeError):
        code, out, err = run(capsys, "info", "humanoid", "--json")
        assert code == 1 and out == "" and err.count("\n") == 1
        assert "'humanoid' is not a file" in err and "models" in err
    else:
        code, out, err = run(capsys, "info", "humanoid", "--json")
        assert code == 0, err
        info = json.loads(out)
        assert info["joints"] > 10 and info["dof"] > 30 and info["frames"] is None
        assert 1.0 < info["height"] < 2.5


def test_info_of_a_folder_says_so(capsys, tmp_path):
    for cmd in ("info", "positions"):
        code, out, err = run(capsys, cmd, tmp_path)
        assert code == 1 and out == "" and err.count("\n") == 1
        assert str(tmp_path) in err and "is a folder" in err and "no such file" not in err


def test_file_without_frames(capsys, tmp_path):
    """``Frames: 0`` (a skeleton only): zero frames and a duration of 0, never negative."""
    path = tmp_path / "still.bvh"
    path.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 1 0\n"
                    "  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n"
                    "    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 0\nFrame Time: 0.04\n")
    code, out, err = run(capsys, "info", path, "--json")
    assert code == 0, err
    info = json.loads(out)
    assert info["frames"] == 0 and info["duration"] == 0.0
    code, out, err = run(capsys, "positions", path, "--frames", "0", "--json")
    assert code == 1 and out == "" and "the file has no frames" in err and "-1" not in err
