"""The command line never prints a traceback: an unexpected failure is one line
``manikin <cmd>: error: ...`` and exit 1 (``--debug`` shows the traceback), a bad argument is a
usage error (exit 2), and bad paths are refused before any work starts (issue 14 §3)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from manikin.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"
SINUS = DATA / "bvh" / "fairmotion_sinusoidal.bvh"


def _one_line_error(capsys, argv, *needles, code=1):
    rc = main(argv)
    out, err = capsys.readouterr()
    assert rc == code, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"manikin {argv[0]}: error: "), err
    for n in needles:
        assert n in lines[0], err
    return out, lines[0]


@pytest.mark.parametrize("exc", [ZeroDivisionError("boom"), RecursionError("deep"),
                                 MemoryError(), KeyError("k"), ValueError("v")])
def test_unexpected_exception_is_one_line(capsys, monkeypatch, exc):
    import manikin._cli.info as info

    def fail(source):
        raise exc

    monkeypatch.setattr(info, "describe", fail)
    _, line = _one_line_error(capsys, ["info", "humanoid"], type(exc).__name__, "--debug")


def test_debug_shows_the_traceback(capsys, monkeypatch):
    import manikin._cli.info as info

    monkeypatch.setattr(info, "describe", lambda s: 1 / 0)
    for argv in (["--debug", "info", "humanoid"], ["info", "humanoid", "--debug"]):
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert "Traceback" in err and "ZeroDivisionError" in err
        assert err.strip().splitlines()[-1].startswith("manikin info: error: ")


def _usage_error(capsys, argv, needle):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err, err


@pytest.mark.parametrize("port", ["-1", "70000", "http"])
def test_bad_port_is_a_usage_error(capsys, port):
    _usage_error(capsys, ["studio", f"--port={port}"], "--port")


@pytest.mark.parametrize("argv", [["--fps", "1e9"], ["--fps", "0"], ["--fps", "nan"],
                                  ["--scale", "1e300"], ["--scale", "0"], ["--scale", "-2"],
                                  ["--scale", "inf"]])
def test_fps_and_scale_are_bounded(capsys, tmp_path, argv):
    _usage_error(capsys, ["convert", "humanoid", str(tmp_path / "x.bvh"), *argv], argv[0])
    assert not (tmp_path / "x.bvh").exists()


def test_batch_scale_is_bounded(capsys, tmp_path):
    _usage_error(capsys, ["batch", "convert", str(SINUS), "--out", str(tmp_path), "--scale",
                          "1e300"], "--scale")


def test_info_of_an_empty_name(capsys):
    _one_line_error(capsys, ["info", ""], "empty")
    _one_line_error(capsys, ["positions", ""], "empty")


def test_studio_project_that_is_a_file(capsys, tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    _one_line_error(capsys, ["studio", "--project", str(f), "--port", "0"], "is a file")


def test_studio_missing_file_before_the_server(capsys, tmp_path):
    _one_line_error(capsys, ["studio", str(tmp_path / "nope.bvh"), "--port", "0"],
                    "no such file")


def test_convert_onto_a_folder(capsys, tmp_path):
    d = tmp_path / "out.bvh"
    d.mkdir()
    _one_line_error(capsys, ["convert", str(SINUS), str(d)], "is a folder")


def test_study_out_that_is_a_file(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    f = tmp_path / "afile"
    f.write_text("x")
    _one_line_error(capsys, ["study", "ik", "--quick", "--out", str(f)], "is a file")


def test_positions_never_prints_nan_or_infinity(capsys, tmp_path):
    lines = SINUS.read_text().splitlines()
    k = [i for i, ln in enumerate(lines) if ln.strip().startswith("OFFSET")]
    lines[k[1]] = "OFFSET 1e308 1e308 1e308"
    lines[k[2]] = "OFFSET 1e308 1e308 1e308"
    p = tmp_path / "big.bvh"
    p.write_text("\n".join(lines) + "\n")
    for argv in (["positions", str(p)], ["positions", str(p), "--json"]):
        out, line = _one_line_error(capsys, argv, "overflows")
        assert "nan" not in out.lower() and "inf" not in out.lower()


def test_unprintable_names_in_an_ascii_terminal(tmp_path):
    """The environment: stdout that cannot encode the joint names is one line, not a
    traceback."""
    p = tmp_path / "names.bvh"
    p.write_text(SINUS.read_text().replace("ROOT ", "ROOT Hüfte_", 1), encoding="utf-8")
    env = dict(os.environ, PYTHONIOENCODING="ascii",
               PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run([sys.executable, "-m", "manikin.cli", "positions", str(p),
                        "--frames", "0"], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 1, r
    assert "Traceback" not in r.stderr and r.stderr.strip().splitlines()[-1].startswith(
        "manikin positions: error: "), r.stderr


def test_reader_warnings_are_one_line(capsys, tmp_path, monkeypatch):
    import warnings

    monkeypatch.setattr(warnings, "showwarning", warnings.showwarning)  # restored afterwards
    p = tmp_path / "geom.x3dv"
    p.write_text('#X3D V4.0 utf8\nDEF H HAnimHumanoid { skeleton [ DEF R HAnimJoint { name '
                 '"humanoid_root" children [ Shape { geometry USE NoBox } ] } ] }\n')
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        assert main(["info", str(p)]) == 0
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [f"manikin info: warning: {p}:2: USE 'NoBox': no node was "
                                        "DEFined with that name before this point; skipped"]
