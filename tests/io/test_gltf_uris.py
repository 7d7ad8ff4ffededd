"""glTF buffer and image URIs: only data URIs and files inside the document's own folder.

A document naming another file of the machine (absolute, ``..``, a symbolic link out, a device,
a folder, a file longer than its ``byteLength``) is refused with a ``ParseError`` naming the JSON
pointer, before anything is read; ``allow_external=False`` refuses every referenced file.
"""

from __future__ import annotations

import base64
import json
import os
from pathlib import Path

import numpy as np
import pytest

from manikin import ParseError
from manikin.io import formats
from manikin.io.gltf import gltf_document

BVH = Path(__file__).resolve().parents[1] / "data" / "bvh" / "fairmotion_sinusoidal.bvh"


def _document(tmp_path: Path, uri_for) -> tuple[Path, bytes]:
    """``tmp_path/inner/doc.gltf`` whose buffer is the file ``uri_for(data)`` returns."""
    from manikin.io.bvh import load_bvh

    doc, data = gltf_document(load_bvh(BVH))
    inner = tmp_path / "inner"
    inner.mkdir(exist_ok=True)
    doc["buffers"][0]["uri"] = uri_for(tmp_path, inner, data)
    path = inner / "doc.gltf"
    path.write_text(json.dumps(doc))
    return path, data


def _secret(tmp_path: Path, data: bytes) -> Path:
    out = tmp_path / "secret.bin"  # outside the document's folder
    out.write_bytes(data)
    return out


def _refused(path: Path, pointer: str = "/buffers/0/uri", **kw) -> str:
    with pytest.raises(ParseError) as err:
        formats.load(path, **kw)
    assert f"{pointer}:" in str(err.value), str(err.value)
    assert str(path) in str(err.value)
    return str(err.value)


def test_relative_file_inside_the_folder_loads(tmp_path):
    def uri(tmp, inner, data):
        (inner / "sub").mkdir()
        (inner / "sub" / "my buffer.bin").write_bytes(data)
        return "sub/my%20buffer.bin"

    path, _ = _document(tmp_path, uri)
    m = formats.load(path)
    assert m.n_frames > 1 and np.all(np.isfinite(m.rotations))


def test_absolute_path_refused(tmp_path):
    path, _ = _document(tmp_path, lambda tmp, inner, data: str(_secret(tmp, data)))
    assert "not a relative path" in _refused(path)


def test_file_uri_refused(tmp_path):
    path, _ = _document(tmp_path, lambda tmp, inner, data: _secret(tmp, data).as_uri())
    _refused(path)


def test_dotdot_escape_refused(tmp_path):
    def uri(tmp, inner, data):
        _secret(tmp, data)
        return "../secret.bin"

    path, _ = _document(tmp_path, uri)
    assert "outside" in _refused(path)


def test_percent_encoded_dotdot_refused(tmp_path):
    def uri(tmp, inner, data):
        _secret(tmp, data)
        return "sub/%2E%2E/%2E%2E/secret.bin"

    path, _ = _document(tmp_path, uri)
    _refused(path)


def test_symlink_out_refused(tmp_path):
    def uri(tmp, inner, data):
        os.symlink(_secret(tmp, data), inner / "link.bin")
        return "link.bin"

    path, _ = _document(tmp_path, uri)
    assert "outside" in _refused(path)


def test_dev_zero_refused(tmp_path):
    path, _ = _document(tmp_path, lambda tmp, inner, data: "/dev/zero")
    _refused(path)


def test_device_through_a_link_in_the_folder_refused(tmp_path):
    def uri(tmp, inner, data):
        os.symlink("/dev/zero", inner / "zero.bin")
        return "zero.bin"

    path, _ = _document(tmp_path, uri)
    _refused(path)


def test_fifo_inside_the_folder_refused(tmp_path):
    def uri(tmp, inner, data):
        os.mkfifo(inner / "pipe.bin")
        return "pipe.bin"

    path, _ = _document(tmp_path, uri)
    assert "not a regular file" in _refused(path)


def test_folder_refused(tmp_path):
    def uri(tmp, inner, data):
        (inner / "folder").mkdir()
        return "folder"

    path, _ = _document(tmp_path, uri)
    _refused(path)


def test_file_longer_than_byte_length_refused(tmp_path):
    def uri(tmp, inner, data):
        (inner / "big.bin").write_bytes(data + b"\0" * 4096)
        return "big.bin"

    path, _ = _document(tmp_path, uri)
    assert "more than" in _refused(path)


def test_file_shorter_than_byte_length_refused(tmp_path):
    def uri(tmp, inner, data):
        (inner / "short.bin").write_bytes(data[:-8])
        return "short.bin"

    path, _ = _document(tmp_path, uri)
    _refused(path, "/buffers/0/byteLength")


def test_allow_external_false_refuses_any_file(tmp_path):
    def uri(tmp, inner, data):
        (inner / "ok.bin").write_bytes(data)
        return "ok.bin"

    path, _ = _document(tmp_path, uri)
    formats.load(path)  # fine by default
    assert "refused" in _refused(path, allow_external=False)


def test_allow_external_false_accepts_data_uri(tmp_path):
    def uri(tmp, inner, data):
        return "data:application/octet-stream;base64," + base64.b64encode(data).decode()

    path, _ = _document(tmp_path, uri)
    assert formats.load(path, allow_external=False).n_frames > 1


def test_image_uri_outside_refused(tmp_path):
    def uri(tmp, inner, data):
        return "data:application/octet-stream;base64," + base64.b64encode(data).decode()

    path, _ = _document(tmp_path, uri)
    doc = json.loads(path.read_text())
    doc["images"] = [{"uri": "../../etc/passwd"}]
    path.write_text(json.dumps(doc))
    _refused(path, "/images/0/uri")
