"""A project folder read back when its ``scene.json`` is malformed or hostile: a ``ParseError``
naming the file, and the scene it was loaded into unchanged."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers.studio_figures import family

from manikin.errors import ParseError
from manikin.studio.app import default_family
from manikin.studio.persistence import SCENE_FILE, load_project, save_project
from manikin.studio.state import StudioState


def test_json_project_thousand_deep(tmp_path):
    (tmp_path / "scene.json").write_text('{"format": "manikin-studio", "version": 1, '
                                         '"figures": ' + "[" * 3000 + "]" * 3000 + "}")
    with pytest.raises(ParseError, match="scene.json"):
        load_project(StudioState(), tmp_path)


def test_project_with_offsets_overflowing_fk(tmp_path):
    st = StudioState()
    default_family(st)
    save_project(st, tmp_path)
    doc = json.loads((tmp_path / "scene.json").read_text())
    for j in doc["figures"][1]["skeleton"]["joints"][1:4]:
        j["offset"] = [-1e308, 1e308, 1e308]
    (tmp_path / "scene.json").write_text(json.dumps(doc))
    fresh = StudioState()
    with pytest.raises(ParseError, match="scene.json.*overflows"):
        load_project(fresh, tmp_path)
    assert not fresh.figures()


def test_malformed_project_names_the_file_and_changes_nothing(tmp_path):
    st = family()
    save_project(st, tmp_path)
    doc = json.loads((tmp_path / SCENE_FILE).read_text())
    del doc["figures"][1]["pose"]
    (tmp_path / SCENE_FILE).write_text(json.dumps(doc))
    target = family()
    target.set_dof("adult", "neck", 0, 0.2)
    before = target.figure("adult").pose.rotations.copy()
    with pytest.raises(ParseError, match=r"scene.json.*figure 1 \(child\).*pose"):
        load_project(target, tmp_path)
    np.testing.assert_array_equal(target.figure("adult").pose.rotations, before)
    (tmp_path / SCENE_FILE).write_text("{\n  bad json")
    with pytest.raises(ParseError, match=r"scene.json:2"):
        load_project(target, tmp_path)


@pytest.mark.parametrize("key", ["figures", "poses"])
def test_project_lists_of_the_wrong_type_are_a_parse_error(tmp_path, key):
    # found by the long fuzz run: "figures": true raised a TypeError
    st = family()
    save_project(st, tmp_path)
    doc = json.loads((tmp_path / SCENE_FILE).read_text())
    doc[key] = True
    (tmp_path / SCENE_FILE).write_text(json.dumps(doc))
    with pytest.raises(ParseError, match=rf"scene.json.*{key}: expected a list"):
        load_project(family(), tmp_path)


def test_a_project_cannot_write_outside_its_folder(tmp_path):
    st = family()
    save_project(st, tmp_path / "p")
    doc = json.loads((tmp_path / "p" / SCENE_FILE).read_text())
    doc["figures"][0]["id"] = "../../escape"
    (tmp_path / "p" / SCENE_FILE).write_text(json.dumps(doc))
    with pytest.raises(ParseError, match="figure id"):
        load_project(StudioState(), tmp_path / "p")
    doc["figures"][0]["id"] = "adult"
    doc["figures"][0]["clip"] = "../outside.npz"
    (tmp_path / "p" / SCENE_FILE).write_text(json.dumps(doc))
    with pytest.raises(ParseError, match="leaves the project folder"):
        load_project(StudioState(), tmp_path / "p")
