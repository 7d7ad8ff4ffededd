"""BVH end sites: written where readers expect them (leaf joints), named so the names survive a
round trip, a site on a joint with children (the humanoid's heel) left out unless asked for;
read back by manikin and by the ``bvh`` PyPI package with the same positions."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import manikin
from manikin.constraints import random_rotations
from manikin.io.bvh import format_bvh, load_bvh, parse_bvh, save_bvh
from manikin.io.formats import to_motion


def _humanoid_motion(loa=2, frames=4):
    sk = manikin.models.humanoid(loa=loa)
    rot = random_rotations(sk, frames, seed=5)
    root = sk.offsets[0] + np.random.default_rng(5).uniform(-0.2, 0.2, (frames, 3))
    return manikin.Motion(sk, rot, root, frame_time=1 / 30)


def _leaf_sites(sk):
    leaves = {i for i in range(len(sk)) if not np.any(sk.parents == i)}
    return [n for n, p in zip(sk.end_site_names, sk.end_site_parents, strict=True)
            if int(p) in leaves]


def test_inner_sites_left_out_leaf_sites_kept_by_name():
    m = _humanoid_motion()
    sk = m.skeleton
    text = format_bvh(m)
    assert "l_calcaneous_post" in sk.end_site_names and "l_calcaneous_post" not in text
    back = parse_bvh(text)
    assert sorted(back.skeleton.end_site_names) == sorted(_leaf_sites(sk))
    assert "End Site skull_tip" in text
    # positions of joints and of the kept end sites are unchanged
    names = list(sk.names) + list(sk.end_site_names)
    keep = [names.index(n) for n in list(back.skeleton.names) + list(back.skeleton.end_site_names)]
    np.testing.assert_allclose(back.positions(True), m.positions(True)[:, keep], atol=1e-9)


def test_inner_sites_on_request_and_names_round_trip(tmp_path):
    m = _humanoid_motion(loa=1)
    save_bvh(m, tmp_path / "h.bvh", inner_sites=True)
    back = load_bvh(tmp_path / "h.bvh")
    assert sorted(back.skeleton.end_site_names) == sorted(m.skeleton.end_site_names)
    names = list(m.skeleton.names) + list(m.skeleton.end_site_names)
    keep = [names.index(n) for n in list(back.skeleton.names) + list(back.skeleton.end_site_names)]
    np.testing.assert_allclose(back.positions(True), m.positions(True)[:, keep], atol=1e-9)
    # a motion read from BVH writes back the inner end sites its file had
    again = parse_bvh(format_bvh(back))
    assert again.skeleton.end_site_names == back.skeleton.end_site_names


def test_default_names_stay_plain_and_root_offset_is_zero_with_position_channels():
    sk = manikin.Skeleton((
        manikin.Joint("hips", None, (0, 1, 0), kind="free"),
        manikin.Joint("knee", "hips", (0, -0.5, 0), kind="hinge", axes="X"),
        manikin.Joint("arm", "hips", (0.3, 0.2, 0), kind="hinge", axes="Z"),
    ), (manikin.EndSite("knee_end", "knee", (0, -0.4, 0)),
        manikin.EndSite("fingertip", "arm", (0.5, 0, 0))))
    text = format_bvh(sk)
    assert re.search(r"End Site\n", text) and "End Site fingertip" in text
    assert "End Site knee_end" not in text
    root_offset = text.splitlines()[3].split()
    assert root_offset == ["OFFSET", "0", "0", "0"]  # the position channels carry it
    back = parse_bvh(text)
    assert back.skeleton.end_site_names == ("knee_end", "fingertip")
    np.testing.assert_allclose(back.positions(True)[0], to_motion(sk).positions(True)[0],
                               atol=1e-12)


# ---- the `bvh` PyPI package reads manikin's exports ------------------------------------------
def _bvh_package_positions(text: str, frame: int) -> dict:
    """World positions by forward kinematics over what the ``bvh`` package parsed (position
    channels replace OFFSET, rotation channels intrinsic in file order, as Blender reads)."""
    bvh = pytest.importorskip("bvh")
    doc = bvh.Bvh(text)
    out, world = {}, {}
    for name in doc.get_joints_names():
        chans = doc.joint_channels(name)
        values = dict(zip(chans, doc.frame_joint_channels(frame, name, chans), strict=True))
        offset = np.array(doc.joint_offset(name))
        if any(c.endswith("position") for c in chans):
            offset = np.array([values.get(f"{a}position", 0.0) for a in "XYZ"])
        rot_chans = [c for c in chans if c.endswith("rotation")]
        local = Rotation.from_euler("".join(c[0] for c in rot_chans),
                                    [values[c] for c in rot_chans], degrees=True) \
            if rot_chans else Rotation.identity()
        parent = doc.joint_parent(name)
        if parent is None:
            world[name] = (local, offset)
        else:
            pr, pp = world[parent.name]
            world[name] = (pr * local, pp + pr.apply(offset))
        out[name] = world[name][1]
    return out


@pytest.mark.parametrize("inner", [False, True])
def test_bvh_package_reads_the_export(inner):
    m = _humanoid_motion(frames=3)
    text = format_bvh(m, inner_sites=inner)
    bvh = pytest.importorskip("bvh")
    doc = bvh.Bvh(text)
    assert doc.get_joints_names() == list(m.skeleton.names)
    assert doc.nframes == 3 and doc.frame_time == pytest.approx(1 / 30)
    end_sites = [" ".join(n.value[2:]) for n in doc.search("End", "Site")]
    assert set(_leaf_sites(m.skeleton)) <= set(end_sites)
    assert ("l_calcaneous_post" in end_sites) == inner
    wp = m.positions()
    for frame in range(3):
        pos = _bvh_package_positions(text, frame)
        for j, name in enumerate(m.skeleton.names):
            np.testing.assert_allclose(pos[name], wp[frame, j], atol=1e-6, err_msg=name)
