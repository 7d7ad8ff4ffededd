"""glTF 2.0 export checked by the Khronos glTF validator, and the importer's round trips."""

from __future__ import annotations

import base64
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest
from validators import harness

import manikin
from manikin import Joint, Motion, ParseError, Skeleton
from manikin.io.gltf import gltf_document, load_gltf, save_gltf
from manikin.rotations import quat_from_axis_angle, quat_multiply, quat_normalize

TESTS = Path(__file__).resolve().parents[1]

BVH = TESTS / "data" / "bvh"


def _walk():
    from manikin.io.formats import scale_motion

    return scale_motion(manikin.load_bvh(BVH / "cmu_12_01_walk.bvh"), 0.056444)


def _baked(frames=30):
    rng = np.random.default_rng(3)
    sk = Skeleton(tuple(
        Joint(n, p, o, "free" if p is None else "ball", rest=tuple(quat_normalize(rng.normal(
            size=4))))
        for n, p, o in [("root", None, (0, 1, 0)), ("a", "root", (0, 0.3, 0)),
                        ("b", "a", (0.1, 0.3, 0)), ("c", "root", (0.2, -0.1, 0))]),
        (manikin.EndSite("b_end", "b", (0, 0.1, 0)),), "baked")
    t = np.linspace(0, 1, frames)
    axes = np.broadcast_to(rng.normal(size=(1, 4, 3)), (frames, 4, 3))
    local = quat_from_axis_angle(axes, np.broadcast_to(np.sin(6 * t)[:, None], (frames, 4)))
    rot = quat_multiply(np.broadcast_to(sk.rest_rotations, local.shape), local)
    root = np.stack([t, 1 + 0.1 * t, -t], axis=1)
    return Motion(sk, rot, root, frame_time=1 / 25)


def _clean(report):
    assert report["numErrors"] == 0, report["messages"]
    assert report["numWarnings"] == 0, report["messages"]


@pytest.mark.parametrize("ext", [".gltf", ".glb"])
@pytest.mark.parametrize("interpolation", ["LINEAR", "CUBICSPLINE", "STEP"])
def test_validator_accepts_walk(tmp_path, ext, interpolation):
    path = tmp_path / f"walk{ext}"
    save_gltf(_walk(), path, interpolation=interpolation)
    report = harness.gltf_validate(path)
    _clean(report)
    assert report["numInfos"] == 0 and report["numHints"] == 0


@pytest.mark.parametrize("what", ["baked", "model", "bvh_fingers"])
def test_validator_accepts_others(tmp_path, what):
    if what == "baked":
        obj = _baked()
    elif what == "model":
        from manikin.models import humanoid

        obj = humanoid(loa=2)
    else:
        obj = manikin.load_bvh(BVH / "pybvh_bvh_test3_fingers.bvh")
    save_gltf(obj, tmp_path / "x.glb")
    _clean(harness.gltf_validate(tmp_path / "x.glb"))


def test_validator_catches_broken_file(tmp_path):
    """The harness really fails: a non-unit rotation key is an error."""
    doc, data = gltf_document(_baked())
    arr = bytearray(data)
    an = doc["animations"][0]
    acc = doc["accessors"][an["samplers"][0]["output"]]
    off = doc["bufferViews"][acc["bufferView"]]["byteOffset"]
    struct.pack_into("<4f", arr, off, 0.0, 0.0, 0.0, 2.0)
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(
        bytes(arr)).decode()
    (tmp_path / "bad.gltf").write_text(json.dumps(doc))
    report = harness.gltf_validate(tmp_path / "bad.gltf")
    assert report["numErrors"] >= 1
    assert any("NON_NORMALIZED_QUATERNION" in m for m in report["messages"])


@pytest.mark.parametrize("ext", [".gltf", ".glb"])
@pytest.mark.parametrize("interpolation", ["LINEAR", "CUBICSPLINE"])
def test_round_trip_world_positions(tmp_path, ext, interpolation):
    for m in (_walk(), _baked()):
        save_gltf(m, tmp_path / f"m{ext}", interpolation=interpolation)
        back = load_gltf(tmp_path / f"m{ext}")
        assert back.skeleton.names == m.skeleton.names
        assert back.n_frames == m.n_frames and back.frame_time == m.frame_time
        assert back.skeleton.end_site_names == m.skeleton.end_site_names
        size = np.ptp(m.positions().reshape(-1, 3), axis=0).max()
        assert np.abs(back.positions(True) - m.positions(True)).max() <= 1e-6 * size


def test_bvh_gltf_bvh_round_trip(tmp_path):
    src = manikin.load_bvh(BVH / "pybvh_bvh_test1_mixed_orders.bvh")
    save_gltf(src, tmp_path / "a.glb")
    manikin.save_bvh(load_gltf(tmp_path / "a.glb"), tmp_path / "b.bvh")
    back = manikin.load_bvh(tmp_path / "b.bvh")
    size = np.ptp(src.positions().reshape(-1, 3), axis=0).max()
    assert np.abs(back.positions() - src.positions()).max() <= 1e-6 * size


def test_document_structure():
    m = _baked()
    doc, data = gltf_document(m)
    J = len(m.skeleton.names)
    mesh_node = doc["nodes"][J]
    assert doc["scenes"][0]["nodes"] == [0, J]  # skinned mesh node at the scene root
    assert not {"translation", "rotation", "scale", "matrix"} & set(mesh_node)

    def read(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        assert v["byteOffset"] % 4 == 0
        dt = {5126: np.float32, 5121: np.uint8, 5123: np.uint16, 5125: np.uint32}[
            a["componentType"]]
        n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[a["type"]]
        return np.frombuffer(data, dt, a["count"] * n, v["byteOffset"]).reshape(a["count"], n)

    # inverse bind matrices (column-major) times the bind pose world matrices = identity
    ibm = read(doc["skins"][0]["inverseBindMatrices"]).reshape(J, 4, 4).transpose(0, 2, 1)
    rest = m.skeleton.rest_pose()
    wr, wp = manikin.forward_kinematics(m.skeleton, rest.rotations, rest.root_position)
    world = manikin.world_matrices(wr, wp)
    np.testing.assert_allclose(ibm @ world, np.broadcast_to(np.eye(4), (J, 4, 4)), atol=1e-6)
    assert np.all(ibm[:, 3] == [0, 0, 0, 1])
    prim = doc["meshes"][0]["primitives"][0]
    w = read(prim["attributes"]["WEIGHTS_0"])
    np.testing.assert_allclose(w.sum(axis=1), 1.0)
    joints = read(prim["attributes"]["JOINTS_0"])
    assert set(joints[:, 0]) == set(range(J))  # a visible piece for every joint
    for v in doc["bufferViews"]:
        assert v.get("target") in (None, 34962, 34963)
    # xyzw at the boundary: a 90° turn about X is (sin 45°, 0, 0, cos 45°), not wxyz
    sk = Skeleton((Joint("r", None, (0, 0, 0), "free"),))
    qx = quat_from_axis_angle(np.array([1.0, 0, 0]), math.pi / 2)
    turn = Motion(sk, np.stack([np.array([[1.0, 0, 0, 0]]), qx[None]]), np.zeros((2, 3)))
    doc, data = gltf_document(turn)
    out = read(doc["animations"][0]["samplers"][0]["output"])
    np.testing.assert_allclose(out[1], [math.sqrt(0.5), 0, 0, math.sqrt(0.5)], atol=1e-7)


def test_bad_files(tmp_path):
    (tmp_path / "bad.gltf").write_text('{"asset": {"version": "2.0"},\n "nodes": [\n')
    with pytest.raises(ParseError) as info:
        load_gltf(tmp_path / "bad.gltf")
    assert info.value.path == str(tmp_path / "bad.gltf") and info.value.line == 3
    save_gltf(_baked(), tmp_path / "a.glb")
    raw = (tmp_path / "a.glb").read_bytes()
    (tmp_path / "t.glb").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ParseError, match="truncated"):
        load_gltf(tmp_path / "t.glb")
    doc, data = gltf_document(_baked())
    doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(
        data).decode()
    doc["accessors"][doc["animations"][0]["samplers"][0]["output"]]["count"] -= 1
    (tmp_path / "c.gltf").write_text(json.dumps(doc))
    with pytest.raises(ParseError, match="need 30 outputs, got 29"):
        load_gltf(tmp_path / "c.gltf")
    (tmp_path / "v1.gltf").write_text('{"asset": {"version": "1.0"}}')
    with pytest.raises(ParseError, match="not a glTF 2.0"):
        load_gltf(tmp_path / "v1.gltf")


def test_round_trip_with_translations(tmp_path):
    m = _baked()
    T, J = m.rotations.shape[:2]
    tr = np.broadcast_to(m.skeleton.offsets, (T, J, 3)).copy()
    tr[:, 2] += np.linspace(0, 0.2, T)[:, None] * [0, 1, 1]
    m = Motion(m.skeleton, m.rotations, m.root_positions, tr, m.frame_time)
    save_gltf(m, tmp_path / "t.glb")
    _clean(harness.gltf_validate(tmp_path / "t.glb"))
    back = load_gltf(tmp_path / "t.glb")
    assert back.translations is not None
    np.testing.assert_allclose(back.positions(), m.positions(), atol=1e-6)


def test_clip_keeps_keys_and_spline_tangents(tmp_path):
    """An animation.Clip exports each track at its own keys; spline tracks as CUBICSPLINE with
    the track's tangents, which reproduce a Catmull-Rom translation curve between the keys."""
    from manikin.animation import Clip, RotationTrack, TranslationTrack

    m = _baked()
    sk = m.skeleton
    rng = np.random.default_rng(5)
    keys_t = np.array([0.0, 0.4, 1.0, 1.3, 2.0])
    root = TranslationTrack("root", keys_t, [0, 1, 0] + rng.normal(scale=0.2, size=(5, 3)),
                            "catmull_rom")
    q = quat_normalize(rng.normal(size=(4, 4)))
    spin = RotationTrack("a", [0.0, 0.5, 1.5, 2.0], q, "slerp")
    bend = RotationTrack("b", [0.0, 1.0, 2.0], quat_normalize(rng.normal(size=(3, 4))), "step")
    clip = Clip("moves", [root, spin, bend], skeleton=sk)
    save_gltf(clip, tmp_path / "c.glb")
    _clean(harness.gltf_validate(tmp_path / "c.glb"))
    doc, _ = gltf_document(clip)
    kinds = {doc["nodes"][c["target"]["node"]]["name"] + "." + c["target"]["path"]:
             doc["animations"][0]["samplers"][c["sampler"]]["interpolation"]
             for c in doc["animations"][0]["channels"]}
    assert kinds == {"root.translation": "CUBICSPLINE", "a.rotation": "LINEAR",
                     "b.rotation": "STEP"}
    counts = [doc["accessors"][s["input"]]["count"] for s in doc["animations"][0]["samplers"]]
    assert counts == [5, 4, 3]  # the keys, not frames
    back = load_gltf(tmp_path / "c.glb", fps=50)
    baked = clip.bake(fps=50)
    assert back.n_frames == baked.n_frames
    np.testing.assert_allclose(back.root_positions, baked.root_positions, atol=1e-5)
    np.testing.assert_allclose(back.positions(), baked.positions(), atol=1e-5)
