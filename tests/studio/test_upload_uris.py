"""An uploaded glTF may reference no file of the server (the studio's import, state level)."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import pytest

from manikin.io.bvh import load_bvh
from manikin.io.gltf import gltf_document
from manikin.studio.exchange import import_upload
from manikin.studio.state import StudioError, StudioState

BVH = Path(__file__).resolve().parents[1] / "data" / "bvh" / "fairmotion_sinusoidal.bvh"


def _upload(uri) -> bytes:
    doc, data = gltf_document(load_bvh(BVH))
    doc["buffers"][0]["uri"] = uri(data)
    return json.dumps(doc).encode()


def test_upload_naming_a_server_file_is_refused(tmp_path):
    secret = tmp_path / "secret.bin"
    st = StudioState()
    content = _upload(lambda data: (secret.write_bytes(data), str(secret))[1])
    for uri in (str(secret), "../" * 12 + str(secret).lstrip("/"), "/dev/zero", "/etc/passwd",
                "secret.bin"):
        doc = json.loads(content)
        doc["buffers"][0]["uri"] = uri
        with pytest.raises(StudioError) as err:
            import_upload(st, "evil.gltf", json.dumps(doc).encode(), workdir=tmp_path)
        assert "evil.gltf" in str(err.value) and "/buffers/0/uri" in str(err.value)
    assert not st.figures()


def test_upload_next_to_its_buffer_is_refused(tmp_path):
    """Even a file the upload's own folder holds (here: the upload itself) is not read."""
    st = StudioState()
    content = _upload(lambda data: "evil.gltf")
    with pytest.raises(StudioError, match="refused"):
        import_upload(st, "evil.gltf", content, workdir=tmp_path)
    assert not st.figures()


def test_upload_with_data_uri_is_imported(tmp_path):
    st = StudioState()
    content = _upload(lambda data: "data:application/octet-stream;base64,"
                      + base64.b64encode(data).decode())
    fig, _ = import_upload(st, "fine.gltf", content, workdir=tmp_path)
    assert [f.id for f in st.figures()] == [fig.id]
