"""The batch jobs on real clips in this process: outputs, name maps, units, limits, resume,
atomic writes, the command line (and one run on the default local Dask cluster)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from helpers.batch_corpus import DATA, make_corpus, truncated_bvh

import manikin
from manikin.batch import fit_motion, load_name_map, run_batch
from manikin.batch.fit import estimate_units
from manikin.batch.jobs import atomic_save, run_clip
from manikin.cli import main
from manikin.errors import ManikinError, ParseError, UnknownJointError


def rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    return make_corpus(tmp_path_factory.mktemp("small") / "clips", repeats=2, frames=10)


def short_motion(name: str, frames: int = 20):
    m = manikin.load_bvh(DATA / f"{name}.bvh")
    tr = None if m.translations is None else m.translations[:frames]
    return manikin.Motion(m.skeleton, m.rotations[:frames], m.root_positions[:frames], tr,
                          m.frame_time, m.name)


# ------------------------------------------------------------------------ positions
def test_positions_npz_matches_forward_kinematics(small, tmp_path):
    report = run_batch("positions", [small], tmp_path, workers=0, progress=False)
    assert report.clips == 7 and len(report.failed) == 1
    clip = small / "cmu_12_01_walk_01.bvh"
    data = np.load(tmp_path / "cmu_12_01_walk_01.positions.npz")
    m = manikin.load_bvh(clip)
    assert data["positions"].shape == (11, 31 + 7, 3)
    np.testing.assert_array_equal(data["positions"], m.positions(end_sites=True))
    assert list(data["names"][:31]) == list(m.skeleton.names)
    assert data["names"][31] == "LeftToeBase_end"
    assert data["parents"][0] == -1 and data["parents"][31] == m.skeleton.index("LeftToeBase")
    assert data["end_site"].sum() == 7
    assert float(data["frame_time"]) == pytest.approx(0.0083333)
    # Blender's reference positions of the untruncated file, frame 0 (file units)
    ref = json.loads((DATA / "reference_positions" / "cmu_12_01_walk.blender.json")
                     .read_text())["0"]
    full = np.load(tmp_path / "cmu_12_01_walk_00.positions.npz")
    names = list(full["names"])
    for joint in ("Head", "LeftHand", "RightToeBase"):
        np.testing.assert_allclose(full["positions"][0, names.index(joint)], ref[joint],
                                   atol=1e-4)
    summary = {r["clip"]: r for r in rows(tmp_path / "summary.csv")}
    assert summary["cmu_12_01_walk_01"]["frames"] == "11"
    assert float(summary["cmu_12_01_walk_01"]["height"]) == pytest.approx(
        m.skeleton.height())
    assert float(summary["cmu_12_01_walk_01"]["duration"]) == pytest.approx(10 * 0.0083333)


# ------------------------------------------------------------------------ name maps, units
def test_presets_and_user_maps(tmp_path):
    for preset in manikin.batch.PRESETS:
        nm = load_name_map(preset)
        assert nm.joints["Hips"] == "humanoid_root"
    bad = tmp_path / "bad.json"
    bad.write_text('{"joints": {"Hips": "humanoid_root",\n "LeftLeg": }}')
    with pytest.raises(ParseError, match=r"bad.json:2: invalid JSON"):
        load_name_map(bad)
    typo = tmp_path / "typo.json"
    typo.write_text(json.dumps({"joints": {"Hips": "humanoid_root", "LeftLeg": "l_kne"}}))
    with pytest.raises(UnknownJointError, match=r"typo.json.*'l_kne'.*l_knee"):
        load_name_map(typo)
    with pytest.raises(ParseError, match="weights"):
        load_name_map({"joints": {"Hips": "humanoid_root"}, "weights": {"Hips": -1}})
    # a partial user map is completed from the names and the hierarchy
    partial = fit_motion(short_motion("cmu_12_01_walk", 5), {"joints": {"Hips": "humanoid_root"}})
    assert "l_knee" in partial.targets and partial.name_map == "<name map>"
    with pytest.raises(ManikinError, match="not a humanoid skeleton.*left leg"):
        fit_motion(short_motion("fairmotion_sinusoidal"))


def test_unit_estimates():
    assert estimate_units(1.7) == (1.0, "metres")
    assert estimate_units(172.0)[0] == 0.01
    assert estimate_units(60.6)[0] == 0.0254
    assert estimate_units(25.3)[0] == pytest.approx(0.0254 / 0.45)
    with pytest.raises(ManikinError, match="--scale"):
        estimate_units(5.0)


def test_mixamo_prefix_and_user_map_matches(tmp_path):
    nm = load_name_map("mixamo")
    found = nm.match(["mixamorig:Hips", "mixamorig:Spine", "Other"])
    assert [(f[1], f[2]) for f in found] == [("mixamorig:Hips", "humanoid_root"),
                                             ("mixamorig:Spine", "vl3")]


# ------------------------------------------------------------------------ fit
def test_fit_units_stature_limits_and_directions():
    from manikin.constraints import within_limits

    cmu = fit_motion(short_motion("cmu_12_01_walk"))
    metres = fit_motion(short_motion("cmu_131_03_maxfriendly_meters"))
    assert cmu.name_map == "auto" and metres.name_map == "auto"
    assert cmu.scale == pytest.approx(0.0254 / 0.45) and metres.scale == 1.0
    # two CMU releases of one database, in other units: similar humanoids
    assert 1.2 < cmu.stature < 1.8 and abs(cmu.stature - metres.stature) < 0.1
    for r in (cmu, metres):
        sk = r.motion.skeleton
        assert sk.metadata["model"] == "humanoid" and len(sk.names) == 71
        assert within_limits(sk, r.motion.rotations).all()
        assert r.errors.shape == (20, len(r.targets)) and len(r.sources) == len(r.targets)
        assert np.all(np.isfinite(r.errors))
        assert set(r.directions) >= {"upper arm", "thigh", "shank", "trunk"}
        # the limbs point along the capture's
        assert np.median(r.directions["upper arm"]) < 1.0
    assert "l_knee" in cmu.targets and cmu.sources[cmu.targets.index("l_knee")] == "LeftLeg"
    # the fitted root follows the capture's hips, the stride scaled by the leg ratio, give or
    # take the stance feet's drift that the root takes up (at most ROOT_DRIFT per 0.85 m leg)
    from manikin.retarget.solve import ROOT_DRIFT

    hips = short_motion("cmu_12_01_walk").root_positions * cmu.scale
    travel = np.linalg.norm(cmu.motion.root_positions[-1] - cmu.motion.root_positions[0])
    expect = np.linalg.norm(hips[-1, [0, 2]] - hips[0, [0, 2]]) * cmu.retarget.ratio
    leg = 0.85 * cmu.stature / 1.75
    assert travel == pytest.approx(expect, rel=0.2, abs=0.01 + ROOT_DRIFT * leg / 0.85)
    # without limits the directions are closer still
    free = fit_motion(short_motion("cmu_12_01_walk"), limits=False)
    assert np.mean(free.directions["shank"]) <= np.mean(cmu.directions["shank"]) + 1e-9


def test_fit_given_scale_and_z_up():
    from manikin.io.formats import change_up

    m = short_motion("cmu_131_03_maxfriendly_meters", 5)
    r = fit_motion(m, "cmu-max", scale=1.0, stature=1.75)
    assert r.stature == 1.75 and r.units == "given"
    # the same capture turned to Z-up (+90° about X: three −90° turns), declared or detected
    z_up = change_up(change_up(change_up(m, "Z"), "Z"), "Z")
    head = z_up.positions()[:, z_up.skeleton.index("Head")]
    hips = z_up.positions()[:, 0]
    assert np.all(head[:, 2] - hips[:, 2] > 0.3)  # the head is above the hips along +Z
    rz = fit_motion(z_up, "cmu-max", scale=1.0, stature=1.75, up="Z")
    found = fit_motion(z_up, "cmu-max", scale=1.0, stature=1.75)  # up found from the motion
    assert found.up == "+Z"
    for f in (rz, found):
        np.testing.assert_allclose(f.motion.rotations[:, 1:], r.motion.rotations[:, 1:],
                                   atol=1e-6)
        p = f.motion.positions()
        assert np.all(p[:, f.motion.skeleton.index("skullbase"), 1] - p[:, 0, 1] > 0.5)
    with pytest.raises(ManikinError, match="up must be"):
        fit_motion(m, up="W")


def test_fit_clip_outputs(tmp_path):
    clip = tmp_path / "walk.bvh"
    truncated_bvh(DATA / "cmu_12_01_walk.bvh", clip, 8)
    rec = run_clip("fit", str(clip), str(tmp_path / "out"), "walk", {})
    assert rec["ok"], rec
    fitted = manikin.load_bvh(tmp_path / "out" / "walk.fit.bvh")
    assert fitted.n_frames == 8 and "l_knee" in fitted.skeleton
    err = rows(tmp_path / "out" / "walk.fit_errors.csv")
    assert len(err) == 8 and "l_knee" in err[0] and err[3]["frame"] == "3"
    assert "dir:thigh:l" in err[0] and "contact:r" in err[0]
    assert rec["row"]["max_error"] == max(float(v) for r in err for k, v in r.items()
                                          if k not in ("frame", "time") and ":" not in k)


# ------------------------------------------------------------------------ stats
def test_stats_of_a_fitted_clip_stay_inside_the_limits(tmp_path):
    clip = tmp_path / "walk.bvh"
    truncated_bvh(DATA / "cmu_12_01_walk.bvh", clip, 8)
    run_clip("fit", str(clip), str(tmp_path), "walk", {})
    rec = run_clip("stats", str(tmp_path / "walk.fit.bvh"), str(tmp_path), "walk.fit", {})
    assert rec["ok"], rec
    assert rec["row"]["source"] == "hanim loa2" and rec["row"]["method"] == "euler"
    table = rows(tmp_path / "walk.fit.stats.csv")
    assert {r["method"] for r in table} == {"euler"}
    knee = next(r for r in table if r["joint"] == "l_knee")
    assert float(knee["lower_deg"]) == 0.0 and float(knee["upper_deg"]) == 130.0
    assert all(r["frames_outside"] == "0" for r in table)  # the fit kept every limit
    assert float(knee["min_deg"]) >= -1e-6


def test_stats_of_a_capture_count_frames_past_the_limits(tmp_path):
    clip = tmp_path / "walk.bvh"
    truncated_bvh(DATA / "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", clip, 10)
    rec = run_clip("stats", str(clip), str(tmp_path), "walk", {})
    assert rec["ok"], rec
    # not an H-Anim skeleton: measured from the captured joint positions
    assert rec["row"]["method"] == "geometry"
    assert rec["row"]["source"] == "geometry (cmu, up Y)"
    table = rows(tmp_path / "walk.stats.csv")
    assert {r["joint"] for r in table} >= {"l_knee", "r_hip", "l_elbow", "vl5", "l_shoulder"}
    for r in table:
        assert r["method"] == "geometry"
        outside = int(r["frames_below"]) + int(r["frames_above"])
        assert int(r["frames_outside"]) == outside
        assert float(r["fraction_outside"]) == pytest.approx(outside / 10)
        assert float(r["range_deg"]) == pytest.approx(float(r["max_deg"])
                                                      - float(r["min_deg"]))
        lo, hi = float(r["lower_deg"]), float(r["upper_deg"])
        if float(r["min_deg"]) >= lo and float(r["max_deg"]) <= hi:
            assert outside == 0
        else:
            assert outside > 0


# ------------------------------------------------------------------------ resume, atomic
def test_resume_redoes_missing_outputs_and_changed_options(small, tmp_path):
    first = run_batch("convert", [small], tmp_path, workers=0, progress=False, to="bvh")
    assert first.ran == 7 and first.skipped == 0
    again = run_batch("convert", [small], tmp_path, workers=0, progress=False, to="bvh")
    assert again.ran == 1 and again.skipped == 6  # only the corrupt file is retried
    (tmp_path / "cmu_12_01_walk_00.bvh").unlink()
    third = run_batch("convert", [small], tmp_path, workers=0, progress=False, to="bvh")
    assert third.ran == 2 and (tmp_path / "cmu_12_01_walk_00.bvh").exists()
    other = run_batch("convert", [small], tmp_path, workers=0, progress=False, to="bvh",
                      scale=0.5)
    assert other.ran == 7  # other options: every clip again
    converted = manikin.load_bvh(tmp_path / "cmu_12_01_walk_00.bvh")
    original = manikin.load_bvh(small / "cmu_12_01_walk_00.bvh")
    np.testing.assert_allclose(converted.skeleton.offsets, original.skeleton.offsets * 0.5)


def test_atomic_save_leaves_nothing_behind_on_failure(tmp_path):
    target = tmp_path / "clip.bvh"
    target.write_text("old")

    def broken(tmp):
        Path(tmp).write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError):
        atomic_save(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["clip.bvh"]


def test_clip_keys_mirror_folders_and_reject_clashes(tmp_path):
    from manikin.batch import collect_clips

    (tmp_path / "a" / "sub").mkdir(parents=True)
    truncated_bvh(DATA / "cmu_12_01_walk.bvh", tmp_path / "a" / "sub" / "walk.bvh", 3)
    truncated_bvh(DATA / "cmu_12_01_walk.bvh", tmp_path / "a" / "walk.bvh", 3)
    (tmp_path / "a" / "notes.txt").write_text("not a clip")
    keys = [k for k, _ in collect_clips([tmp_path / "a"])]
    assert keys == ["sub/walk", "walk"]
    report = run_batch("positions", [tmp_path / "a"], tmp_path / "out", workers=0,
                       progress=False)
    assert report.ok and (tmp_path / "out" / "sub" / "walk.positions.npz").exists()
    with pytest.raises(ManikinError, match="share the output name 'walk'"):
        collect_clips([str(tmp_path / "a" / "*.bvh"), str(tmp_path / "a" / "sub" / "*.bvh")])
    with pytest.raises(ManikinError, match="no such file"):
        collect_clips([tmp_path / "missing"])


# ------------------------------------------------------------------------ command line
def test_cli_reports_failures_and_exit_code(small, tmp_path, capsys):
    code = main(["batch", "positions", str(small), "--out", str(tmp_path), "--workers", "0"])
    assert code == 1
    err = capsys.readouterr().err
    assert "7 clips" in err and "1 failed" in err and "frames/s" in err
    assert "zz_corrupt.bvh:140: MOTION data: '1.0e' is not a number" in err
    code = main(["batch", "positions", str(small / "cmu*.bvh"), "--out", str(tmp_path / "q"),
                 "--workers", "0", "--quiet"])
    assert code == 0
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""
    assert len(rows(tmp_path / "q" / "summary.csv")) == 4
    assert rows(tmp_path / "q" / "failures.csv") == []


def test_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["batch", "convert", str(DATA / "fairmotion_sinusoidal.bvh"), "--out",
                 str(tmp_path), "--workers", "0"]) == 1
    assert "convert needs --to" in capsys.readouterr().err
    assert main(["batch", "fit", str(DATA / "fairmotion_sinusoidal.bvh"), "--out",
                 str(tmp_path), "--workers", "0", "--map", str(tmp_path / "nope.json")]) == 1
    assert "no such file, and not a preset" in capsys.readouterr().err


def test_cli_default_local_dask_cluster(small, tmp_path, capsys):
    pytest.importorskip("distributed")
    code = main(["batch", "positions", str(small), "--out", str(tmp_path), "--workers", "2"])
    assert code == 1
    err = capsys.readouterr().err
    assert "on 2 worker(s)" in err
    assert len(rows(tmp_path / "summary.csv")) == 6
    assert math.isfinite(float(rows(tmp_path / "summary.csv")[0]["height"]))


def test_out_that_is_a_file_is_one_clear_error(tmp_path):
    not_a_folder = tmp_path / "results"
    not_a_folder.write_text("mine")
    with pytest.raises(manikin.ManikinError, match="is a file, not a folder"):
        run_batch("positions", [DATA / "fairmotion_sinusoidal.bvh"], not_a_folder, workers=0)
    assert not_a_folder.read_text() == "mine"
