"""Hostile files: every reader ends in a finite file or a ParseError naming file and line (or
JSON pointer); no RecursionError, LookupError, allocation bomb or silent NaN (issue 14 §2)."""

from __future__ import annotations

import gzip
import json
import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest

import manikin
from manikin import Joint, ParseError, Skeleton
from manikin.errors import ManikinWarning
from manikin.io import formats
from manikin.io.gltf import gltf_document

DATA = Path(__file__).resolve().parents[1] / "data"
SINUS = DATA / "bvh" / "fairmotion_sinusoidal.bvh"


def _err(path, *needles, **kw) -> ParseError:
    with pytest.raises(ParseError) as info:
        formats.load(path, **kw)
    msg = str(info.value)
    assert str(path) in msg, msg
    for n in needles:
        assert n in msg, msg
    return info.value


# ---- glTF: types and ranges --------------------------------------------------------------
def _gltf(tmp_path, edit, name="doc.gltf") -> Path:
    doc, data = gltf_document(manikin.load_bvh(SINUS))
    import base64

    doc["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(data).decode())
    edit(doc)
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


@pytest.mark.parametrize("edit, pointer", [
    (lambda d: d["nodes"][0].update(translation="0 1 0"), "/nodes/0/translation"),
    (lambda d: d["nodes"][0].update(rotation=[0, 0, 0]), "/nodes/0/rotation"),
    (lambda d: d["nodes"][0].update(children=[1.0]), "/nodes/0/children/0"),
    (lambda d: d["nodes"].__setitem__(1, 7), "/nodes/1"),
    (lambda d: d.update(nodes={"a": 1}), "/nodes"),
    (lambda d: d["skins"][0]["joints"].append(10_000), "/skins/0/joints/"),
    (lambda d: _inp(d).update(count=-3), "/accessors/{inp}/count"),
    (lambda d: _inp(d).update(count="9"), "/accessors/{inp}/count"),
    (lambda d: _inp(d).update(count=4_000_000_000), "/accessors/{inp}/count"),
    (lambda d: _inp(d).update(componentType=5126.5), "/accessors/{inp}/componentType"),
    (lambda d: _inp(d).update(normalized="yes"), "/accessors/{inp}/normalized"),
    (lambda d: d["bufferViews"][_inp(d)["bufferView"]].update(byteOffset=-8),
     "/bufferViews/{view}/byteOffset"),
    (lambda d: d["bufferViews"][_inp(d)["bufferView"]].update(buffer=3),
     "/bufferViews/{view}/buffer"),
    (lambda d: d["buffers"][0].update(byteLength=2**40), "/buffers/0/byteLength"),
    (lambda d: d["animations"][0]["channels"][0].update(sampler=0.0),
     "/animations/0/channels/0/sampler"),
    (lambda d: d["animations"][0]["channels"][0].update(target=5),
     "/animations/0/channels/0/target"),
    (lambda d: d["animations"][0]["samplers"][0].update(interpolation=3),
     "/animations/0/samplers/0/interpolation"),
    (lambda d: d["animations"][0].update(samplers="x"), "/animations/0/samplers"),
    (lambda d: d.update(asset=[]), "/asset/version"),
])
def test_gltf_wrong_types_and_ranges(tmp_path, edit, pointer):
    doc, _ = gltf_document(manikin.load_bvh(SINUS))
    inp = doc["animations"][0]["samplers"][0]["input"]
    _err(_gltf(tmp_path, edit), pointer.format(inp=inp, view=doc["accessors"][inp]["bufferView"]))


def _inp(d) -> dict:
    """The accessor of the first animation sampler's key times."""
    return d["accessors"][d["animations"][0]["samplers"][0]["input"]]


def test_gltf_nan_literal_refused(tmp_path):
    p = _gltf(tmp_path, lambda d: d["nodes"][0].update(translation=[0, 0, 0]))
    p.write_text(p.read_text().replace('"translation": [0, 0, 0]',
                                       '"translation": [NaN, 0, 0]'))
    _err(p, "NaN")


def test_gltf_deep_json(tmp_path):
    p = _gltf(tmp_path, lambda d: d.update(extras="DEEP"))
    p.write_text(p.read_text().replace('"DEEP"', "[" * 5000 + "]" * 5000))
    _err(p, "nested too deeply")


def test_gltf_node_cycle_above_the_root(tmp_path):
    def edit(d):
        n = len(d["nodes"])
        d["nodes"] += [{"children": [0, n + 1]}, {"children": [n]}]
    _err(_gltf(tmp_path, edit), "cycle")


def _zero_key(d):
    acc = d["accessors"][d["animations"][0]["samplers"][0]["output"]]
    acc["bufferView"] = len(d["bufferViews"])
    d["bufferViews"].append({"buffer": 1, "byteLength": acc["count"] * 16})
    d["buffers"].append({"byteLength": acc["count"] * 16, "uri": "data:;base64,"
                         + __import__("base64").b64encode(bytes(acc["count"] * 16)).decode()})


def test_gltf_zero_quaternion_key(tmp_path):
    _err(_gltf(tmp_path, _zero_key), "/animations/0/samplers/0", "key 0",
         "not a rotation quaternion")


def test_gltf_key_span_bomb(tmp_path):
    """Two channels on different inputs, one spanning 1e9 s: resampling at 30 fps would be
    3e10 frames."""
    def edit(d):
        an = d["animations"][0]
        s0 = an["samplers"][0]
        t = d["accessors"][s0["input"]]
        d["accessors"].append(dict(t, max=[1e9]))
        d["bufferViews"].append({"buffer": 1, "byteLength": 4 * t["count"]})
        times = struct.pack(f"<{t['count']}f", *np.linspace(0, 1e9, t["count"]))
        import base64
        d["buffers"].append({"byteLength": len(times), "uri": "data:;base64,"
                             + base64.b64encode(times).decode()})
        d["accessors"][-1]["bufferView"] = len(d["bufferViews"]) - 1
        d["accessors"][-1]["byteOffset"] = 0
        an["samplers"][1]["input"] = len(d["accessors"]) - 1
    _err(_gltf(tmp_path, edit), "samples")


def test_gltf_animated_scale_is_reported(tmp_path):
    def edit(d):
        an = d["animations"][0]
        root_t = next(c for c in an["channels"] if c["target"]["path"] == "translation")
        an["channels"].append({"sampler": root_t["sampler"],
                               "target": {"node": 0, "path": "scale"}})
    with pytest.warns(ManikinWarning, match="animated scale"):
        m = formats.load(_gltf(tmp_path, edit))
    assert m.n_frames > 1


# ---- deep nesting, cycles, encodings, bombs ---------------------------------------------
HUMANOID = """#X3D V4.0 utf8
DEF H HAnimHumanoid { skeleton [ DEF R HAnimJoint { name "humanoid_root" center 0 1 0
  children [ %s ] } ] }
"""


@pytest.mark.parametrize("ext, header", [(".x3dv", "#X3D V4.0 utf8"), (".wrl", "#VRML V2.0 utf8")])
def test_classic_thousand_deep(tmp_path, ext, header):
    p = tmp_path / ("deep" + ext)
    p.write_text(header + "\n" + "Transform { children [ " * 1000 + "] } " * 1000)
    _err(p, "nested more than")


def test_classic_def_use_cycle(tmp_path):
    p = tmp_path / "cycle.x3dv"
    p.write_text(HUMANOID % "DEF G Group { children [ USE G ] }")
    assert _err(p, "cycle").line == 3


def test_xml_def_use_cycle(tmp_path):
    p = tmp_path / "cycle.x3d"
    p.write_text("<X3D><Scene><HAnimHumanoid><HAnimJoint name='humanoid_root' "
                 "containerField='skeleton'>\n<Group DEF='G'>\n<Group USE='G'/></Group>"
                 "</HAnimJoint></HAnimHumanoid></Scene></X3D>")
    assert _err(p, "cycle").line == 3


def test_xml_thousand_deep_chain_round_trip(tmp_path):
    sk = Skeleton(tuple(Joint(f"j{i}", None if i == 0 else f"j{i - 1}", (0, 0.01, 0),
                              "free" if i == 0 else "ball") for i in range(1000)))
    for ext in (".x3d", ".bvh"):
        formats.save(sk, tmp_path / f"chain{ext}")  # no RecursionError in the writers
        assert formats.load(tmp_path / f"chain{ext}").skeleton.names == sk.names
    for ext in (".x3dv", ".wrl"):
        formats.save(sk, tmp_path / f"chain{ext}")
        _err(tmp_path / f"chain{ext}", "nested more than")


@pytest.mark.parametrize("encoding", ["bogus-1", "ebcdic", "x-mac-roman", "utf-7"])
def test_unknown_xml_encoding(tmp_path, encoding):
    for src, ext in ((DATA / "urdf" / "all_kinds.urdf", ".urdf"),
                     (DATA / "hanim" / "JoeDemo5JoeSkin5.x3d", ".x3d")):
        text = src.read_text()
        body = text.split("?>", 1)[1] if text.startswith("<?xml") else text
        p = tmp_path / ("enc" + ext)
        p.write_text(f'<?xml version="1.0" encoding="{encoding}"?>' + body)
        _err(p, "encoding")


def test_gzip_bomb(tmp_path):
    """~300 KB of gzip that expands to 300 MB: refused before it is inflated."""
    c = zlib.compressobj(9, zlib.DEFLATED, 31)
    parts = [c.compress(b"#VRML V2.0 utf8\n")]
    block = b" " * 2**24
    parts += [c.compress(block) for _ in range(18)]
    parts.append(c.flush())
    p = tmp_path / "bomb.wrl"
    p.write_bytes(b"".join(parts))
    assert p.stat().st_size < 2**20
    _err(p, "expands to more than")


def test_gzip_of_a_real_file_loads(tmp_path):
    p = tmp_path / "nancy.wrl"
    p.write_bytes(gzip.compress((DATA / "hanim" / "NancyPrototypes.wrl").read_bytes()))
    assert formats.load(p).skeleton.names


def test_cycle_interval_bomb(tmp_path):
    p = tmp_path / "bomb.x3dv"
    p.write_text(HUMANOID % 'DEF K HAnimJoint { name "l_hip" center 0.1 0.9 0 }'
                 + "DEF T TimeSensor { cycleInterval 1e12 }\n"
                 "DEF I OrientationInterpolator { key [ 0 0.3 1 ] keyValue [ 1 0 0 0, 1 0 0 1, "
                 "1 0 0 0 ] }\nROUTE T.fraction_changed TO I.set_fraction\n"
                 "ROUTE I.value_changed TO K.set_rotation\n")
    _err(p, "cycleInterval", "samples")


def test_hex_number_overflow(tmp_path):
    p = tmp_path / "hex.x3dv"
    p.write_text(HUMANOID % ('DEF K HAnimJoint { name "l_hip" center 0x' + "f" * 400
                             + " 0.9 0 }"))
    _err(p, "finite")


def test_bvh_frames_without_channels_bomb(tmp_path):
    p = tmp_path / "bomb.bvh"
    p.write_text("HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 1 0\n}\n"
                 "}\nMOTION\nFrames: 4000000000\nFrame Time: 0.01\n")
    _err(p, "Frames")


# ---- values that load but are wrong -----------------------------------------------------
def test_bvh_offsets_overflowing_fk(tmp_path):
    text = SINUS.read_text()
    lines = text.splitlines()
    k = [i for i, ln in enumerate(lines) if ln.strip().startswith("OFFSET")]
    for i in k[1:3]:
        lines[i] = lines[i].split("OFFSET")[0] + "OFFSET 1e308 1e308 1e308"
    p = tmp_path / "big.bvh"
    p.write_text("\n".join(lines) + "\n")
    _err(p, "overflows")


def test_sfrotation_with_huge_axis_is_a_unit_rotation(tmp_path):
    p = tmp_path / "axis.x3dv"
    p.write_text(HUMANOID % 'DEF K HAnimJoint { name "l_hip" center 0.1 0.9 0 '
                 'rotation 1e308 1e308 0 1 }')
    m = formats.load(p)
    assert np.allclose(np.linalg.norm(m.rotations, axis=-1), 1.0)


def test_urdf_huge_axis_normalised(tmp_path):
    text = (DATA / "urdf" / "all_kinds.urdf").read_text()
    import re

    p = tmp_path / "axis.urdf"
    p.write_text(re.sub(r'<axis xyz="[^"]*"', '<axis xyz="1e200 0 0"', text, count=1))
    sk = formats.load(p)
    assert np.all(np.isfinite(sk.axes)) and np.allclose(np.linalg.norm(sk.axes[sk.axes.any(
        axis=-1)], axis=-1), 1.0)


def test_gltf_huge_translation_overflowing_fk(tmp_path):
    def edit(d):
        for n in d["nodes"][:3]:
            n["translation"] = [1e308, 1e308, 1e308]
    _err(_gltf(tmp_path, edit), "overflows")


# ---- H-Anim: USE of an undefined DEF (issue 13 §5) ---------------------------------------
def test_undefined_use_in_geometry_is_skipped_with_a_warning(tmp_path):
    p = tmp_path / "geom.x3dv"
    p.write_text(HUMANOID % ('DEF K HAnimJoint { name "l_hip" center 0.1 0.9 0 children [ '
                             'Shape { geometry USE NoSuchBox } ] }'))
    with pytest.warns(ManikinWarning, match=r"geom.x3dv:3: USE 'NoSuchBox'"):
        m = formats.load(p)
    assert m.skeleton.names == ("humanoid_root", "l_hip")


def test_undefined_use_in_sites_xml_is_skipped_with_a_warning(tmp_path):
    p = tmp_path / "site.x3d"
    p.write_text("<X3D><Scene><HAnimHumanoid>\n<HAnimJoint name='humanoid_root' "
                 "containerField='skeleton'/>\n<HAnimSite USE='NoSite' containerField='sites'/>"
                 "\n<Viewpoint USE='NoView' containerField='viewpoints'/>\n"
                 "</HAnimHumanoid></Scene></X3D>")
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        formats.load(p)
    msgs = [str(w.message) for w in got if issubclass(w.category, ManikinWarning)]
    assert any("'NoSite'" in m for m in msgs) and any("'NoView'" in m for m in msgs)


def test_undefined_use_in_the_joint_hierarchy_is_an_error(tmp_path):
    p = tmp_path / "joint.x3dv"
    p.write_text(HUMANOID % "USE NoSuchJoint")
    assert _err(p, "USE 'NoSuchJoint'", "joint hierarchy").line == 3


