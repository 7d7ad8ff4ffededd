"""``manikin studio`` from the command line: starts, prints the URL, saves on SIGTERM."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import urllib.error
import urllib.request

import pytest
from helpers.studio_client import start

pytest.importorskip("viser")


def test_studio_starts_prints_url_and_autosaves_on_stop(tmp_path):
    project = tmp_path / "p"
    proc, url, lines = start("--port", "0", "--project", str(project))
    try:
        assert url.startswith("http://127.0.0.1:") and "?token=" in url  # clickable, with it
        with urllib.request.urlopen(url, timeout=20) as r:
            assert r.status == 200 and b"<html" in r.read().lower()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    doc = json.loads((project / "scene.json").read_text())
    assert [f["id"] for f in doc["figures"]] == ["adult", "child", "dog"]
    assert not [p for p in os.listdir(project) if p.endswith(".tmp")]


def test_studio_with_a_token_refuses_requests_without_it():
    proc, url, lines = start("--port", "0", "--token", "cli-token-123456", "--no-family")
    try:
        assert url.endswith("?token=cli-token-123456")
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(url.split("?")[0], timeout=20)
        assert info.value.code == 403
        with urllib.request.urlopen(url, timeout=20) as r:
            assert r.status == 200
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)


def test_public_host_with_empty_token_is_refused_before_binding():
    out = subprocess.run([sys.executable, "-m", "manikin.cli", "studio", "--host", "0.0.0.0",
                          "--port", "0", "--token", ""], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 1
    assert "token must not be empty" in out.stderr
    assert "http://" not in out.stdout


def test_unreadable_file_is_one_clear_line(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0\n")
    out = subprocess.run([sys.executable, "-m", "manikin.cli", "studio", "--port", "0",
                          "--no-family", str(bad)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1
    assert "broken.bvh" in out.stderr and "Traceback" not in out.stderr


def test_the_url_comes_before_the_scene_is_built_and_the_figures_follow():
    proc, url, lines = start("--port", "0")
    try:
        said = [ln.split("manikin studio: ", 1)[1].split(" ", 1)[0] for ln in lines
                if ln.startswith("manikin studio: ")]
        assert said.index("open") < said.index("ready,")  # the page loads while figures build
        assert lines[-1].strip() == "manikin studio: ready, 3 figures"
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    assert proc.returncode == 0


def test_a_corrupt_project_stops_the_server_it_had_started(tmp_path):
    project = tmp_path / "p"
    project.mkdir()
    (project / "scene.json").write_text('{"format": "manikin-studio", "figures": 3}')
    out = subprocess.run([sys.executable, "-m", "manikin.cli", "studio", "--port", "0",
                          "--project", str(project)], capture_output=True, text=True,
                         timeout=90)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "scene.json" in out.stderr and "Traceback" not in out.stderr
    assert "ready," not in out.stdout
