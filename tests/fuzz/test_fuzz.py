"""The fuzzer in the normal suite: seeded mutations of every seed file per reader, and hypothesis
strategies (JSON documents, token soups). Any exception other than a ``ManikinError``, a loaded
non-finite value or an input over the time bound fails. ``python -m tests.fuzz`` is the long run.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from manikin.errors import ManikinError

from .runner import READERS, non_finite, read, run

#: inputs per reader in the normal suite, sized to about a minute in all on the 2 shared cores
#: (the VRML tokenizer is the slow one); the long run is ``make fuzz``
COUNTS = {"bvh": 2000, "gltf": 600, "glb": 600, "urdf": 1000, "x3d": 300, "x3dv": 150,
          "wrl": 120, "wrz": 120, "project": 100}


@pytest.mark.parametrize("reader", READERS)
def test_mutations(reader, tmp_path):
    rep = run(reader, COUNTS[reader], seed=0, out=tmp_path, slow=2.0, hard_timeout=5.0)
    assert rep.tried == COUNTS[reader]
    assert rep.loaded > 0 and rep.parse_errors > 0  # the mutations reach both outcomes
    assert not rep.failures, rep.failures[:5]


def _check(reader: str, data: bytes):
    ext = {"project": "scene.json"}.get(reader, "input." + reader)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / ext
        path.write_bytes(data)
        try:
            obj = read(reader, path)
        except ManikinError:
            return
        assert non_finite(obj) is None


_numbers = st.one_of(st.integers(-2**64, 2**64), st.floats(allow_nan=True, allow_infinity=True),
                     st.sampled_from([0, 1, -1, 4e9, 1e308, 5126, 5123, 4294967295]))
_leaf = st.one_of(st.none(), st.booleans(), _numbers, st.text(max_size=8),
                  st.sampled_from(["VEC3", "VEC4", "SCALAR", "MAT4", "LINEAR", "STEP",
                                   "CUBICSPLINE", "rotation", "translation", "scale", "2.0",
                                   "data:application/octet-stream;base64,AAAAAAAAgD8="]))
_json = st.recursive(_leaf, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.sampled_from(
        ["nodes", "children", "skins", "joints", "animations", "channels", "samplers",
         "target", "node", "path", "sampler", "input", "output", "interpolation", "accessors",
         "bufferView", "componentType", "count", "type", "bufferViews", "buffer", "byteLength",
         "byteOffset", "byteStride", "buffers", "uri", "translation", "rotation", "scale",
         "matrix", "name", "asset", "version", "scenes"]), inner, max_size=6)), max_leaves=40)


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.fixed_dictionaries({"asset": st.just({"version": "2.0"})}, optional={
    k: _json for k in ("nodes", "skins", "animations", "accessors", "bufferViews", "buffers",
                       "scenes")}))
def test_hypothesis_gltf_documents(doc):
    _check("gltf", json.dumps(doc).encode())


_bvh_tokens = st.sampled_from(["HIERARCHY", "ROOT", "JOINT", "End", "Site", "{", "}", "OFFSET",
                               "CHANNELS", "3", "6", "0", "1e308", "nan", "-1", "Xposition",
                               "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation",
                               "MOTION", "Frames:", "Frame", "Time:", "0.033", "\n", "hip"])


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(_bvh_tokens, max_size=80))
def test_hypothesis_bvh_token_soup(tokens):
    _check("bvh", ("HIERARCHY\nROOT hip\n" + " ".join(tokens)).encode())


_vrml_tokens = st.sampled_from(["DEF", "USE", "H", "J", "HAnimHumanoid", "HAnimJoint",
                                "TimeSensor", "OrientationInterpolator", "{", "}", "[", "]",
                                "skeleton", "children", "center", "rotation", "translation",
                                "key", "keyValue", "cycleInterval", "name", '"j"', "0", "1",
                                "1e308", "nan", "0x7fffffffffffffffffffffffffffffffff", "ROUTE",
                                "TO", "H.fraction_changed", "J.set_rotation", "PROTO", "IS",
                                "TRUE"])


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.lists(_vrml_tokens, max_size=80))
def test_hypothesis_vrml_token_soup(tokens):
    _check("x3dv", ("#X3D V4.0 utf8\n" + " ".join(tokens)).encode())
