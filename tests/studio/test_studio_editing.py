"""Editing in the studio without a browser: IK drag, keyframes, pose library, mirror, avatars,
persistence of clips and poses, export and import."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers.studio_figures import family, make_dog, make_humanoid

from manikin.studio.exchange import export_bytes, import_upload  # noqa: E402
from manikin.studio.ikdrag import IKDrag  # noqa: E402
from manikin.studio.keyframes import build_clip, mirror_names, mirror_pose  # noqa: E402
from manikin.studio.persistence import load_project, save_project  # noqa: E402
from manikin.studio.scene import display_points  # noqa: E402
from manikin.studio.state import StudioError, StudioState  # noqa: E402


class _FakeClient:  # IKDrag.drag only needs an id (the gizmo is not touched)
    client_id = 7


@pytest.mark.parametrize("method", ["vector", "jacobian_transpose", "ccd", "dls", "fabrik"])
def test_ik_drag_brings_the_hand_to_the_target_and_pins_hold(method):
    st = family()
    fig = st.figure("adult")
    sk = fig.skeleton
    j = sk.index("l_wrist")
    jp, _, _ = display_points(fig)
    ik = IKDrag(_FakeClient(), st)
    ik.settings.method = method
    ik.settings.precision = 1e-3
    ik.pins["adult"] = {"r_wrist", "l_ankle"}
    pinned = {n: jp[sk.index(n)].copy() for n in ik.pins["adult"]}
    target = jp[j] + np.array([-0.12, 0.1, 0.15])
    ik.drag("adult", j, "start", jp[j])
    for k in range(1, 6):  # a drag: the target moves in steps, the chain follows each
        result = ik.drag("adult", j, "update", jp[j] + (target - jp[j]) * k / 5)
    after = display_points(st.figure("adult"))[0]
    assert result.converged, (method, result.position_errors)
    assert np.linalg.norm(after[j] - target) < 1.5e-3
    np.testing.assert_allclose(ik.last.reached, after[j], atol=1e-9)
    assert ik.last.error < 1.5e-3 and ik.last.effector == "l_wrist"
    for n, p in pinned.items():
        assert np.linalg.norm(after[sk.index(n)] - p) < 2e-3, (method, n)
    # the solved pose stays inside the joint limits and the DOF angles match it
    f = st.figure("adult")
    for jj in range(len(sk.names)):
        n = int(sk.n_axes[jj])
        if sk.kinds[jj] in ("hinge", "universal", "ball") and n:
            assert np.all(f.angles[jj, :n] >= sk.lower[jj, :n] - 1e-6), sk.names[jj]
            assert np.all(f.angles[jj, :n] <= sk.upper[jj, :n] + 1e-6), sk.names[jj]


def test_ik_drag_base_and_bad_requests():
    st = family()
    ik = IKDrag(_FakeClient(), st)
    fig = st.figure("adult")
    sk = fig.skeleton
    j = sk.index("l_wrist")
    jp, _, _ = display_points(fig)
    ik.settings.base = "l_shoulder"
    before = fig.pose.rotations.copy()
    ik.drag("adult", j, "start", jp[j] + np.array([0.0, 0.1, 0.1]))
    moved = np.flatnonzero(np.any(np.abs(st.figure("adult").pose.rotations - before) > 1e-12,
                                  axis=1))
    assert set(sk.names[m] for m in moved) <= {"l_shoulder", "l_elbow", "l_wrist"}
    assert len(moved) > 0
    with pytest.raises(StudioError, match="below the root"):
        ik.drag("adult", 0, "start", jp[0])
    ik.settings.base = "r_shoulder"  # not above the effector
    from manikin.errors import ManikinError

    with pytest.raises(ManikinError):
        ik.drag("adult", j, "start", jp[j])


def test_two_keys_interpolate_like_clip_sample():
    st = family()
    sk = st.figure("adult").skeleton
    st.set_dof("adult", "l_elbow", 0, math.radians(-20))
    st.set_key("adult", 0.0)
    st.set_dof("adult", "l_elbow", 0, math.radians(-120))
    st.set_dof("adult", "spine", 1, math.radians(30))
    st.set_key("adult", 1.0)
    fig = st.figure("adult")
    assert [k.time for k in fig.keys] == [0.0, 1.0] and fig.duration == 2.0
    for method in ("slerp", "squad", "c2"):
        st.set_interpolation("adult", method)
        st.set_time("adult", 0.4)
        clip = build_clip(sk, st.figure("adult").keys, method)
        want = clip.sample(0.4, sk)
        got = st.figure("adult")
        dots = np.abs(np.sum(got.pose.rotations * np.asarray(want.rotations), axis=1))
        np.testing.assert_allclose(dots, 1.0, atol=1e-12)
    e = sk.index("l_elbow")
    slerped = st.set_interpolation("adult", "slerp") or st.set_time("adult", 0.5)
    assert slerped == 0.5
    assert math.isclose(st.figure("adult").angles[e, 0], math.radians(-70), abs_tol=1e-9)
    # after the last key the pose holds; before the first too
    st.set_time("adult", 1.7)
    assert math.isclose(st.figure("adult").angles[e, 0], math.radians(-120), abs_tol=1e-9)
    # deleting a key: the nearest one within half a frame, else a clear error
    with pytest.raises(StudioError, match="no key at"):
        st.delete_key("adult", 0.5)
    assert st.delete_key("adult", 1.01) == 1.0
    assert [k.time for k in st.figure("adult").keys] == [0.0]
    with pytest.raises(StudioError, match="unknown interpolation"):
        st.set_interpolation("adult", "cubic")
    # a loop wraps time
    st.set_key("adult", 1.0)
    st.set_loop("adult", True)
    assert math.isclose(st.set_time("adult", 2.5), 0.5)


def test_mirror_swaps_sides_and_reflects_rotations():
    sk = make_humanoid()
    partner = mirror_names(sk.names)
    assert sk.names[partner[sk.index("l_elbow")]] == "r_elbow"
    assert partner[sk.index("spine")] == sk.index("spine")
    st = family()
    st.set_dof("adult", "l_shoulder", 0, 0.4)  # Z
    st.set_dof("adult", "l_shoulder", 1, 0.3)  # X
    st.set_dof("adult", "spine", 1, 0.2)  # Y turn of the spine
    before = st.figure("adult").pose
    st.mirror("adult")
    after = st.figure("adult").pose
    ls, rs, sp = sk.index("l_shoulder"), sk.index("r_shoulder"), sk.index("spine")
    w, x, y, z = before.rotations[ls]
    np.testing.assert_allclose(after.rotations[rs], [w, x, -y, -z], atol=1e-12)
    np.testing.assert_allclose(after.rotations[sp], before.rotations[sp] * [1, 1, -1, -1],
                               atol=1e-12)
    # the mirrored world positions are the originals reflected x -> -x about the body
    from manikin.kinematics import forward_kinematics

    p0 = forward_kinematics(sk, before.rotations, before.root_position)[1]
    p1 = forward_kinematics(sk, after.rotations, after.root_position)[1]
    refl = p0[partner] * [-1, 1, 1]
    refl[:, 0] += 2 * sk.offsets[0, 0]
    np.testing.assert_allclose(p1, refl, atol=1e-9)
    twice = mirror_pose(sk, mirror_pose(sk, before))
    np.testing.assert_allclose(twice.rotations, before.rotations, atol=1e-15)


def test_pose_library_save_apply_reset():
    st = family()
    st.set_dof("adult", "l_elbow", 0, -1.0)
    st.save_named_pose("wave", "adult")
    st.reset_pose("adult")
    assert np.allclose(st.figure("adult").angles, 0.0)
    assert st.apply_named_pose("wave", "child") == len(st.figure("child").skeleton.names)
    e = st.figure("child").skeleton.index("l_elbow")
    assert math.isclose(st.figure("child").angles[e, 0], -1.0, abs_tol=1e-12)
    assert st.apply_named_pose("wave", "dog") == 3  # root, neck, head: matched by name
    st.add_named_pose("robot", ["base", "arm"], [[1, 0, 0, 0]] * 2, [0, 0, 0])
    with pytest.raises(StudioError, match="shares no joint"):
        st.apply_named_pose("robot", "dog")
    with pytest.raises(StudioError, match="no pose named"):
        st.apply_named_pose("nope", "adult")
    assert st.pose_names() == ["robot", "wave"]


def test_avatar_claim_blocks_other_clients_only():
    st = family()
    st.claim("adult", 1, "Ann")
    assert st.owner("adult") == (1, "Ann")
    with st.acting(2), pytest.raises(StudioError, match="Ann's avatar"):
        st.set_dof("adult", "l_elbow", 0, -0.5)
    with st.acting(2), pytest.raises(StudioError, match="already Ann's avatar"):
        st.claim("adult", 2, "Bob")
    with st.acting(1):
        st.set_dof("adult", "l_elbow", 0, -0.5)  # the owner may
    with st.acting(2):
        st.set_dof("child", "l_elbow", 0, -0.5)  # other figures are free
    ik = IKDrag(_FakeClient(), st)
    fig = st.figure("adult")
    jp = display_points(fig)[0]
    with st.acting(2), pytest.raises(StudioError):
        ik.drag("adult", fig.skeleton.index("l_wrist"), "start", jp[7] + 0.05)
    assert np.allclose(st.figure("adult").pose.rotations, fig.pose.rotations)
    st.forget_client(1)  # the owner leaves: the claim goes
    assert st.owner("adult") is None
    with st.acting(2):
        st.set_dof("adult", "l_elbow", 0, -0.2)


def test_keys_and_pose_library_persist_exactly(tmp_path):
    st = family()
    st.set_dof("dog", "neck", 0, 0.3)
    st.set_key("dog", 0.0)
    st.set_dof("dog", "neck", 0, -0.4)
    st.set_key("dog", 0.75)
    st.set_interpolation("dog", "catmull_rom")
    st.set_loop("dog", True)
    st.set_time("dog", 0.3)
    st.save_named_pose("sit", "dog")
    save_project(st, tmp_path)
    doc = json.loads((tmp_path / "scene.json").read_text())
    assert doc["poses"][0]["name"] == "sit"
    back = StudioState()
    assert load_project(back, tmp_path)
    a, b = st.figure("dog"), back.figure("dog")
    assert (b.interpolation, b.loop, b.time, b.duration) == (a.interpolation, a.loop, a.time,
                                                               a.duration)
    for ka, kb in zip(a.keys, b.keys, strict=True):
        assert ka.time == kb.time
        np.testing.assert_array_equal(ka.rotations, kb.rotations)
        np.testing.assert_array_equal(ka.root_position, kb.root_position)
    np.testing.assert_array_equal(back.named_pose("sit")["rotations"],
                                  st.named_pose("sit")["rotations"])
    # a broken key names the figure and changes nothing
    doc["figures"][2]["timeline"]["keys"][0]["rotations"] = [[1, 0, 0, 0]]
    (tmp_path / "scene.json").write_text(json.dumps(doc))
    from manikin.errors import ParseError

    with pytest.raises(ParseError, match="dog.*timeline key 0"):
        load_project(back, tmp_path)
    assert len(back.figure("dog").keys) == 2


def test_export_reads_back_and_bad_upload_changes_nothing(tmp_path):
    from manikin.io.formats import load

    st = family()
    st.set_key("adult", 0.0)
    st.set_dof("adult", "l_elbow", 0, -1.2)
    st.set_key("adult", 1.0)
    for fmt, ext in (("BVH", ".bvh"), ("glTF", ".gltf"), ("X3D", ".x3d")):
        name, data = export_bytes(st, "adult", fmt, workdir=tmp_path)
        assert name == "Adult" + ext
        path = tmp_path / name
        path.write_bytes(data)
        m = load(path)
        assert m.n_frames == 61, fmt  # the 2 s timeline at 30 fps, both ends
        e = m.skeleton.index("l_elbow")
        mid = np.asarray(m.rotations[15, e])
        want = np.asarray(build_clip(st.figure("adult").skeleton, st.figure("adult").keys)
                          .sample(0.5).rotations)[st.figure("adult").skeleton.index("l_elbow")]
        assert abs(abs(float(np.dot(mid, want))) - 1.0) < 1e-6, fmt
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".export")]
    # a malformed upload: the parser's message, nothing added
    before = [f.id for f in st.figures()]
    bad = b"HIERARCHY\nROOT hips\n{\n  OFFSET 0 0\n"
    with pytest.raises(StudioError, match=r"broken\.bvh"):
        import_upload(st, "broken.bvh", bad, workdir=tmp_path)
    with pytest.raises(StudioError, match="cannot import .exe"):
        import_upload(st, "evil.exe", b"MZ")
    assert [f.id for f in st.figures()] == before
    # a good upload (our own export) becomes a figure
    name, data = export_bytes(st, "adult", "BVH")
    fig, _ = import_upload(st, "../../walk me.bvh", data, x=3.0, workdir=tmp_path)
    assert fig.source == {"upload": "walk me.bvh"} and fig.clip is not None
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".upload")]


def test_placement_to_world_inverts_to_figure():
    st = family()
    fig = st.figure("dog")
    p = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(fig.drawing.to_figure(fig.drawing.to_world(p)), p, atol=1e-12)


def test_angles_of_some_joints_match_the_whole_pose_and_rebuild_the_rotation():
    from manikin.studio import posing

    rng = np.random.default_rng(3)
    for sk in (make_humanoid(), make_dog()):
        J = len(sk.names)
        q = rng.normal(size=(J, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        prev = rng.uniform(-4, 4, (J, 3))
        one = np.array([posing.angles_from_rotations(sk, [j], q[j], prev[j])[0]
                        for j in range(J)])
        both = posing.angles_from_rotations(sk, np.arange(J), q, prev)
        np.testing.assert_allclose(both, one, atol=1e-12)
        sub = np.array([1, 5, 6])
        np.testing.assert_allclose(posing.angles_from_rotations(sk, sub, q[sub], prev[sub]),
                                   one[sub], atol=1e-12)
        for j in range(J):  # three axes: exact, whichever branch is nearest
            if len(posing.joint_dofs(sk, j)) == 3:
                back = posing.rotation_from_angles(sk, j, both[j])
                assert abs(float(np.dot(back, q[j]))) > 1.0 - 1e-12, sk.names[j]
