"""three.js's own BVHLoader and GLTFLoader (npm ``three``, pinned in tests/validators) read
manikin's BVH and glTF exports, and its AnimationMixer puts every joint (and BVH end site) where
manikin's forward kinematics does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from validators import harness

import manikin
from manikin.constraints import random_rotations

TESTS = Path(__file__).resolve().parents[1]

CMU = TESTS / "data" / "bvh" / "cmu_131_03_maxfriendly_meters.bvh"


def _humanoid_motion(frames=4):
    sk = manikin.models.humanoid()
    rot = random_rotations(sk, frames, seed=11)
    root = sk.offsets[0] + np.random.default_rng(11).uniform(-0.3, 0.3, (frames, 3))
    return manikin.Motion(sk, rot, root, frame_time=1 / 30)


def _cmu_clip():
    m = manikin.load_bvh(CMU)
    return manikin.Motion(m.skeleton, m.rotations[:30], m.root_positions[:30],
                          frame_time=m.frame_time, metadata=dict(m.metadata))


def _check(got: dict, motion, frames, end_sites: dict | None = None, tol=None):
    """``end_sites`` maps three.js's ``ENDSITE@parent#k`` labels to manikin end-site names."""
    tol = tol or 2e-6 * max(motion.skeleton.height(), 1.0)
    wp = motion.positions(True)
    names = list(motion.skeleton.names) + list(motion.skeleton.end_site_names)
    checked = 0
    for k, frame in enumerate(frames):
        at = got["positions"][k]
        for label, p in at.items():
            name = (end_sites or {}).get(label, label)
            if name not in names:
                continue
            np.testing.assert_allclose(p, wp[frame, names.index(name)], atol=tol,
                                       err_msg=f"frame {frame} {name}")
            checked += 1
    return checked


def _site_labels(text: str) -> dict:
    """three.js labels of the end sites in a BVH text, in file order, and their names."""
    labels, count, stack = {}, {}, []
    lines = [ln.strip() for ln in text.split("MOTION")[0].splitlines()]
    for line in lines:
        if line.startswith(("ROOT", "JOINT")):
            stack.append(line.split(None, 1)[1])
        elif line.startswith("End Site"):
            parent = stack[-1]
            n = count.get(parent, 0)
            count[parent] = n + 1
            labels[f"ENDSITE@{parent}#{n}"] = line[len("End Site"):].strip() or f"{parent}_end"
            stack.append(None)
        elif line == "}":
            stack.pop()
    return labels


@pytest.mark.parametrize("case", ["cmu_clip", "humanoid", "humanoid_inner_sites"])
def test_bvhloader_reads_manikin_bvh(case, tmp_path):
    motion = _cmu_clip() if case == "cmu_clip" else _humanoid_motion()
    path = tmp_path / "out.bvh"
    manikin.save_bvh(motion, path, inner_sites=case == "humanoid_inner_sites")
    frames = [0, 2, motion.n_frames - 1]
    got = harness.threejs_positions(path, [f * motion.frame_time for f in frames])
    assert got["errors"] == []
    labels = _site_labels(path.read_text())
    checked = _check(got, motion, frames, labels)
    J, E = len(motion.skeleton.names), len(labels)
    assert checked == len(frames) * (J + E)
    if case == "humanoid_inner_sites":
        assert "l_calcaneous_post" in labels.values()


@pytest.mark.parametrize("suffix", [".glb", ".gltf"])
def test_gltfloader_reads_manikin_gltf(suffix, tmp_path):
    motion = _humanoid_motion()
    path = tmp_path / f"out{suffix}"
    manikin.io.save(motion, path)
    frames = [0, 1, motion.n_frames - 1]
    got = harness.threejs_positions(path, [f * motion.frame_time for f in frames])
    assert got["errors"] == []
    assert got["duration"] == pytest.approx((motion.n_frames - 1) * motion.frame_time, abs=1e-6)
    checked = _check(got, motion, frames)
    assert checked >= len(frames) * len(motion.skeleton.names)


def test_harness_fails_on_a_wrong_position(tmp_path):
    """The comparison is live: a moved joint is caught."""
    motion = _humanoid_motion(frames=2)
    path = tmp_path / "out.bvh"
    manikin.save_bvh(motion, path)
    got = harness.threejs_positions(path, [0.0])
    got["positions"][0]["l_knee"][1] += 1e-3
    with pytest.raises(AssertionError, match="l_knee"):
        _check(got, motion, [0])
