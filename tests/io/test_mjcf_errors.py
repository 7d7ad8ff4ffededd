"""Broken and hostile MJCF files: a ParseError naming the file and line, never a traceback from
deep inside, never a read outside the model's folder."""

from __future__ import annotations

import os

import pytest

from manikin.errors import ParseError
from manikin.io.mjcf import MAX_DEPTH, load_mjcf, parse_mjcf


def _model(body: str, head: str = "") -> str:
    return f"<mujoco>\n{head}<worldbody>\n{body}\n</worldbody>\n</mujoco>\n"


def _fails(tmp_path, text: str, match: str, line: int | None, name: str = "m.xml"):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ParseError, match=match) as info:
        load_mjcf(path)
    assert info.value.path == str(path)
    if line is not None:
        assert info.value.line == line, str(info.value)
    return info.value


@pytest.mark.parametrize("body, match, line", [
    ('<body name="a"><joint type="screw"/></body>', "unknown joint type 'screw'", 3),
    ('<body name="a" pos="0 0"/>', r"pos: expected 3 numbers, got '0 0'", 3),
    ('<body name="a" pos="0 nan 0"/>', "finite", 3),
    ('<body name="a" quat="1 0 0 0" euler="0 0 0"/>', "more than one orientation", 3),
    ('<body name="a" quat="0 0 0 0"/>', "non-zero", 3),
    ('<body name="a"><joint axis="0 0 0"/></body>', "axis: must be non-zero", 3),
    ('<body name="a"><joint range="2 1"/></body>', "range lower", 3),
    ('<body name="a"><joint type="ball" range="-1 1"/></body>', "ball joint's range", 3),
    ('<body name="a"><joint class="nope"/></body>', "unknown default class 'nope'", 3),
    ('<body name="a" childclass="nope"/>', "unknown childclass 'nope'", 3),
    ('<body name="a">\n<body name="b"><freejoint/></body></body>', "top-level body", 4),
    ('<body name="a"><freejoint/><joint/></body>', "cannot share its body", 3),
    ('<body name="a"/>\n<body name="a"/>', "repeated body name 'a'", 4),
    ('<body name="a"><joint name="j"/></body>\n<body name="b"><joint name="j"/></body>',
     "repeated joint name 'j'", 4),
    ('<body name="a"><joint limited="maybe"/></body>', "limited must be true, false or auto", 3),
    ('<replicate count="3"><body/></replicate>', "replicate", 3),
    ('<frame><joint/></frame>', "cannot hold joints", 3),
    ("", "has no <body>", 2),
])
def test_bad_bodies_and_joints(tmp_path, body, match, line):
    _fails(tmp_path, _model(body), match, line)


def test_bad_documents(tmp_path):
    _fails(tmp_path, "<mujoco>\n<worldbody>\n<body>\n</worldbody>", "malformed XML", 4)
    _fails(tmp_path, "<robot/>", "expected a <mujoco> root element", 1)
    _fails(tmp_path, '<!DOCTYPE m [<!ENTITY a "aaaa">]>\n<mujoco/>', "DTD", 1)
    _fails(tmp_path, _model('<body name="a"/>', '<compiler angle="grad"/>\n'),
           "angle must be degree or radian", 2)
    _fails(tmp_path, _model('<body name="a"/>', '<compiler eulerseq="xy"/>\n'), "eulerseq", 2)
    _fails(tmp_path, _model('<body name="a"/>', '<compiler coordinate="global"/>\n'),
           "coordinate='global'", 2)
    _fails(tmp_path, _model('<body name="a"><joint range="0 1"/></body>',
                            '<compiler autolimits="false"/>\n'), "autolimits", 4)
    _fails(tmp_path, _model('<body name="a"/>', "<default><default/></default>\n"),
           "nested <default> needs a 'class'", 2)


def test_deep_nesting_is_bounded(tmp_path):
    deep = "<body>" * (MAX_DEPTH + 5) + "</body>" * (MAX_DEPTH + 5)
    _fails(tmp_path, _model(deep), "nested deeper than", 3)
    # within the bound, a deep chain loads (no recursion in the reader)
    ok = "<body><joint/>" * 400 + "</body>" * 400
    path = tmp_path / "deep.xml"
    path.write_text(_model(ok))
    assert len(load_mjcf(path).names) == 400


def test_include_stays_inside_the_folder(tmp_path):
    outside = tmp_path / "secret.xml"
    outside.write_text('<mujoco><worldbody><body name="x"/></worldbody></mujoco>')
    model = tmp_path / "model"
    model.mkdir()
    _fails(model, _model('<include file="../secret.xml"/>'), "outside the model's folder", 3)
    _fails(model, _model(f'<include file="{outside}"/>'), "outside the model's folder", 3)
    link = model / "link.xml"
    os.symlink(outside, link)
    _fails(model, _model('<include file="link.xml"/>'), "outside the model's folder", 3)
    _fails(model, _model('<include file="missing.xml"/>'), "no such file", 3)
    _fails(model, _model("<include/>"), "needs a 'file'", 3)


def test_include_cycles_and_errors_in_included_files(tmp_path):
    (tmp_path / "a.xml").write_text('<mujoco>\n<include file="b.xml"/>\n</mujoco>')
    (tmp_path / "b.xml").write_text('<mujoco>\n\n<include file="a.xml"/>\n</mujoco>')
    path = tmp_path / "m.xml"
    path.write_text(_model('<include file="a.xml"/>'))
    with pytest.raises(ParseError, match=r"includes itself \(cycle through m.xml -> a.xml -> b.xml"
                                         r" -> a.xml\)") as info:
        load_mjcf(path)
    assert (info.value.path, info.value.line) == (str(tmp_path / "b.xml"), 3)
    (tmp_path / "bad.xml").write_text('<mujoco>\n<body name="q" pos="1"/>\n</mujoco>')
    path.write_text(_model('<include file="bad.xml"/>'))
    with pytest.raises(ParseError, match="pos: expected 3") as info:
        load_mjcf(path)
    assert info.value.path == str(tmp_path / "bad.xml") and info.value.line == 2
    (tmp_path / "notmj.xml").write_text("<robot/>")
    path.write_text(_model('<include file="notmj.xml"/>'))
    with pytest.raises(ParseError, match="<mujoco> root element") as info:
        load_mjcf(path)
    assert (info.value.path, info.value.line) == (str(tmp_path / "notmj.xml"), 1)


def test_parse_from_text_and_missing_file(tmp_path):
    sk = parse_mjcf(_model('<body name="a"><joint/><site name="tip" pos="0 0 1"/></body>'))
    assert sk.names == ("a",) and sk.end_site_names == ("tip",)
    with pytest.raises(ParseError, match="cannot read"):
        load_mjcf(tmp_path / "none.xml")


def test_site_named_like_a_body_is_renamed_with_a_warning(tmp_path):
    path = tmp_path / "m.xml"
    path.write_text(_model('<body name="a"><site name="a"/></body>'))
    with pytest.warns(UserWarning, match="its end site is called 'a_site'"):
        sk = load_mjcf(path)
    assert sk.end_site_names == ("a_site",)
