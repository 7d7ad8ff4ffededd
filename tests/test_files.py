"""Atomic writes: outputs get the permissions the umask gives (not mkstemp's 0600), nothing is
left behind on failure, and ``manikin convert`` refuses to overwrite its own input."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

import manikin
from manikin._files import atomic_save, atomic_write_bytes, file_mode
from manikin.cli import main

DATA = Path(__file__).resolve().parent / "data"
BVH = DATA / "bvh" / "cmu_131_03_maxfriendly_meters.bvh"


@pytest.fixture(params=[0o022, 0o077, 0o002])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


@pytest.mark.parametrize("suffix", [".bvh", ".glb", ".gltf", ".x3d", ".x3dv", ".wrl", ".xml",
                                    ".npy"])
def test_writers_honour_the_umask(tmp_path, umask, suffix):
    out = tmp_path / f"figure{suffix}"
    manikin.io.save(manikin.models.humanoid(loa=1), out)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask
    assert file_mode() == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_batch_outputs_honour_the_umask(tmp_path, umask):
    from manikin.batch.jobs import atomic_write_text

    atomic_write_text(tmp_path / "summary.csv", "a,b\n")
    atomic_save(tmp_path / "c.bvh", lambda tmp: manikin.save_bvh(manikin.models.dog(), tmp))
    for name in ("summary.csv", "c.bvh"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask


def test_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "x.bin"
    target.write_bytes(b"old")

    with pytest.raises(TypeError):
        atomic_write_bytes(target, "not bytes")  # type: ignore[arg-type]
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["x.bin"]


def test_convert_refuses_to_overwrite_its_input(tmp_path, capsys):
    src = tmp_path / "a.bvh"
    src.write_bytes(BVH.read_bytes())
    before = src.read_bytes()
    link = tmp_path / "link.bvh"
    link.symlink_to(src)
    (tmp_path / "sub").mkdir()
    for out in (src, tmp_path / "." / "a.bvh", tmp_path / "sub" / ".." / "a.bvh", link):
        assert main(["convert", str(src), str(out)]) != 0
        assert "the output is the input" in capsys.readouterr().err
    assert main(["convert", str(link), str(src)]) != 0
    assert src.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bvh", "link.bvh", "sub"]
