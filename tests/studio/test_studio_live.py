"""Live avatars (issue 11 §6): tracker messages checked, solved by the natural IK, coalesced;
the ``/drive`` websocket behind the studio's gate; recordings replayed (``--drive FILE.csv``).

Tracker points come from the real recording ``tests/data/trackers/cmu_12_01_walk_trackers.csv``
(CMU 12_01 fitted onto the adult, ``scripts/make_tracker_csv.py``)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_figures import family_state

from manikin.errors import ParseError
from manikin.studio.live import (
    MAX_MESSAGE,
    TRACKERS,
    DriveError,
    LiveDriver,
    Replayer,
    TrackerRecording,
    load_tracker_csv,
    parse_message,
    save_tracker_csv,
)
from manikin.studio.state import StudioState

DATA = Path(__file__).resolve().parents[1] / "data" / "trackers"
WALK = DATA / "cmu_12_01_walk_trackers.csv"


@pytest.fixture(scope="module")
def walk() -> TrackerRecording:
    return load_tracker_csv(WALK)


@pytest.fixture
def state():
    return family_state()


def tracker_world(fig, rec: TrackerRecording, i: int, names=None) -> dict:
    """Where the recording's trackers of row ``i`` are in the figure's frame (joint -> (3,))."""
    return {TRACKERS[n]: rec.positions[n][i] for n in (names or rec.positions)}


def joint_errors(fig, targets: dict) -> dict:
    wp = fig.world_pose.positions
    return {j: float(np.linalg.norm(wp[fig.skeleton.index(j)] - p)) for j, p in targets.items()}


def three(rec, i):
    return {n: v for n, v in rec.trackers(i).items() if n in ("head", "lhand", "rhand")}


# ---- the recording --------------------------------------------------------------------------
def test_the_recorded_walk_reads_as_60_hz_six_trackers(walk):
    assert len(walk) == 262
    assert set(walk.positions) == set(TRACKERS) == set(walk.orientations)
    assert np.allclose(np.diff(walk.times), 1 / 60, atol=1e-4)
    assert abs(walk.period - 262 / 60) < 1e-3
    head = walk.positions["head"]
    assert 1.5 < head[:, 1].min() and head[:, 1].max() < 1.75  # a standing adult's head
    assert np.abs(walk.positions["pelvis"][:, [0, 2]]).max() < 0.3  # on the spot
    for q in walk.orientations.values():
        assert np.allclose(np.linalg.norm(q, axis=1), 1.0)


def test_a_saved_recording_reads_back(walk, tmp_path):
    out = tmp_path / "copy.csv"
    save_tracker_csv(out, walk, comments=["a copy"])
    back = load_tracker_csv(out)
    assert np.allclose(back.times, walk.times, atol=1e-5)
    for n in TRACKERS:
        assert np.allclose(back.positions[n], walk.positions[n], atol=1e-5)
        assert np.allclose(back.orientations[n], walk.orientations[n], atol=2e-5)


@pytest.mark.parametrize(("text", "line", "words"), [
    ("t,head_x,head_y\n0,1,2\n", 1, "needs all of head_x, head_y, head_z"),
    ("t,head_x,head_y,head_z,lhand_x,lhand_y,lhand_z\n0,0,1,0,0,1,0\n", 1, "missing tracker rhand"),
    ("t,nose_x\n", 1, "unknown column 'nose_x'"),
    ("head_x,head_y,head_z\n", 1, "no 't' column"),
    ("t,t\n", 1, "appears twice"),
    ("{H}\n0,0,1.6,0,0.2,1,0,-0.2,1,0\n1,0,1.6,0,0.2,1,0\n", 3, "7 values, the header has 10"),
    ("{H}\n0,0,1.6,0,0.2,1,0,-0.2,abc,0\n", 2, "column rhand_y: 'abc' is not a number"),
    ("{H}\n0,0,1.6,0,0.2,1,0,-0.2,nan,0\n", 2, "column rhand_y: nan is not finite"),
    ("{H}\n0,0,1.6,0,0.2,1,0,-0.2,1,0\n0,0,1.6,0,0.2,1,0,-0.2,1,0\n", 3, "times must increase"),
    ("{H}\n0,0,1.6,0,0.2,1e9,0,-0.2,1,0\n", 2, "more than 100 m"),
    ("# only a comment\n", None, "no header line"),
    ("{H}\n", None, "no rows"),
])
def test_a_malformed_recording_names_file_line_and_column(tmp_path, text, line, words):
    path = tmp_path / "bad.csv"
    path.write_text(text.replace("{H}", "t,head_x,head_y,head_z,lhand_x,lhand_y,lhand_z,"
                                        "rhand_x,rhand_y,rhand_z"))
    with pytest.raises(ParseError) as info:
        load_tracker_csv(path)
    assert info.value.path == str(path) and info.value.line == line
    assert words in str(info.value)


def test_a_zero_quaternion_in_a_recording_is_refused(tmp_path):
    path = tmp_path / "q.csv"
    path.write_text("t,head_x,head_y,head_z,head_qw,head_qx,head_qy,head_qz,lhand_x,lhand_y,"
                    "lhand_z,rhand_x,rhand_y,rhand_z\n0,0,1.6,0,0,0,0,0,0.2,1,0,-0.2,1,0\n")
    with pytest.raises(ParseError, match=r"q.csv:2: tracker head: zero quaternion"):
        load_tracker_csv(path)


# ---- checking messages ----------------------------------------------------------------------
GOOD = {"head": {"p": [0, 1.6, 0]}, "lhand": {"p": [0.3, 1.0, 0.2]},
        "rhand": {"p": [-0.3, 1.0, 0.2], "q": [1, 0, 0, 0]}}


@pytest.mark.parametrize(("raw", "words"), [
    ("{not json", "not JSON"),
    ("[" * 4000 + "]" * 4000, "nested too deeply"),
    ("[1, 2]", "expected a JSON object"),
    ('{"figure": "adult"}', 'needs "figure" and "trackers"'),
    ('{"figure": 3, "trackers": {}}', "figure: expected a figure id"),
    ('{"figure": "adult", "trackers": {}, "token": "x"}', "unknown field 'token'"),
    ('{"figure": "adult", "trackers": {"head": {"p": [NaN, 1, 0]}}}', "not JSON"),
    (" " * (MAX_MESSAGE + 1), f"at most {MAX_MESSAGE}"),
    (b"\xff\xfe{}", "not UTF-8"),
])
def test_a_malformed_message_is_refused_with_the_reason(raw, words):
    with pytest.raises(DriveError, match=words.replace("(", r"\(").replace("[", r"\[")):
        parse_message(raw)


def with_tracker(name, value):
    tr = json.loads(json.dumps(GOOD))
    tr[name] = value
    return tr


@pytest.mark.parametrize(("figure", "trackers", "t", "words"), [
    ("robot", GOOD, None, "unknown figure 'robot'; figures: adult, child, dog"),
    ("dog", GOOD, None, "figure 'dog' has no joint skullbase for tracker head"),
    ("adult", {}, None, "trackers: expected an object of trackers"),
    ("adult", [1, 2], None, "trackers: expected an object of trackers"),
    ("adult", with_tracker("nose", {"p": [0, 1, 0]}), None, "unknown tracker 'nose'"),
    ("adult", {"head": GOOD["head"], "lhand": GOOD["lhand"]}, None, "missing rhand"),
    ("adult", with_tracker("head", [0, 1.6, 0]), None, "trackers/head: expected"),
    ("adult", with_tracker("head", {"q": [1, 0, 0, 0]}), None, "trackers/head/p: missing"),
    ("adult", with_tracker("head", {"p": [0, 1.6]}), None, "trackers/head/p: expected 3 numbers"),
    ("adult", with_tracker("head", {"p": [0, "1.6", 0]}), None, "trackers/head/p: expected 3"),
    ("adult", with_tracker("head", {"p": [0, True, 0]}), None, "trackers/head/p: expected 3"),
    ("adult", with_tracker("head", {"p": [0, float("inf"), 0]}), None, "finite numbers"),
    ("adult", with_tracker("head", {"p": [0, 1e6, 0]}), None, "more than 100 m"),
    ("adult", with_tracker("head", {"p": [0, 1.6, 0], "q": [0, 0, 0, 0]}), None,
     "trackers/head/q: a zero quaternion"),
    ("adult", with_tracker("head", {"p": [0, 1.6, 0], "q": [1, 0, 0]}), None,
     "trackers/head/q: expected 4 numbers"),
    ("adult", with_tracker("head", {"p": [0, 1.6, 0], "v": [0, 0, 0]}), None,
     "trackers/head: unknown field 'v'"),
    ("adult", GOOD, float("nan"), "t: expected a finite number"),
    ("adult", GOOD, "now", "t: expected a number of seconds"),
])
def test_a_bad_message_is_refused_and_changes_nothing(state, figure, trackers, t, words):
    driver = LiveDriver(state)
    before = state.figure("adult").pose.rotations.copy()
    with pytest.raises(DriveError) as info:
        driver.post(figure, trackers, t)
    assert words in str(info.value)
    assert driver.rejected == 1 and driver.received == 0 and driver.solve_pending() == 0
    assert np.array_equal(state.figure("adult").pose.rotations, before)


def test_huge_numbers_written_in_json_are_refused():
    msg = parse_message('{"figure": "adult", "trackers": {"head": {"p": [0, 1e999, 0]}}}')
    with pytest.raises(DriveError, match="trackers/head/p: expected finite numbers"):
        LiveDriver(StudioState()).frame("adult", msg["trackers"])


# ---- solving ----------------------------------------------------------------------------------
def test_the_driven_figure_reaches_its_trackers_warm_from_frame_to_frame(state, walk):
    driver = LiveDriver(state)
    fig = state.figure("adult")
    rest_errors = joint_errors(fig, tracker_world(fig, walk, 0))
    for i in range(0, 40, 4):
        driver.post("adult", walk.trackers(i), float(walk.times[i]))
        assert driver.solve_pending() == 1
        fig = state.figure("adult")
        errors = joint_errors(fig, tracker_world(fig, walk, i))
        assert max(errors.values()) < 0.01, (i, errors)  # every tracked joint within 1 cm
    status = driver.status("adult")
    assert status.solved == 10 and status.time == pytest.approx(walk.times[36])
    assert status.error < 0.01 and status.latency >= status.solve > 0
    assert max(rest_errors.values()) > 0.1  # it did move: the rest pose is far from them
    other = state.figure("child")
    assert np.array_equal(other.pose.rotations, other.skeleton.rest_pose().rotations)


def test_three_trackers_move_the_hands_and_head_the_pose_stays_human(state, walk):
    driver = LiveDriver(state)
    for i in range(0, 60, 6):
        driver.post("adult", three(walk, i))
        driver.solve_pending()
    fig = state.figure("adult")
    errors = joint_errors(fig, tracker_world(fig, walk, 54, ("head", "lhand", "rhand")))
    assert max(errors.values()) < 0.01, errors
    wp = fig.world_pose.positions
    sk = fig.skeleton
    head, root = wp[sk.index("skullbase")], wp[sk.index("humanoid_root")]
    ankles = wp[[sk.index("l_talocrural"), sk.index("r_talocrural")]]
    assert 0.6 < head[1] - root[1] < 0.9  # the pelvis follows under the head, upright
    assert np.all(ankles[:, 1] < root[1] - 0.6)  # the legs hang below it


def test_trackers_are_relative_to_the_figures_spot_and_drawn_scale(walk):
    """A figure drawn at 1/100 (a centimetre BVH) or placed elsewhere takes the same trackers
    in metres from its spot."""
    from manikin.studio.live import tracker_targets

    st = family_state()
    fig = st.figure("adult")
    from dataclasses import replace

    scaled = replace(fig, display_scale=0.01, placement=np.array([5.0, 0.0, 2.0]))
    t = tracker_targets(scaled, {"head": np.array([0.1, 1.6, 0.0])}, {})
    assert np.allclose(t["skullbase"].position, [10.0, 160.0, 0.0])


def test_messages_faster_than_the_solve_are_coalesced_to_the_newest(state, walk):
    driver = LiveDriver(state)
    for i in range(10):
        driver.post("adult", walk.trackers(i), float(i))
    driver.post("child", walk.trackers(0), 0.0)
    assert driver.received == 11 and driver.coalesced == 9
    assert driver.solve_pending() == 2  # the newest of the adult's ten, and the child's one
    assert driver.status("adult").time == 9.0
    fig = state.figure("adult")
    assert max(joint_errors(fig, tracker_world(fig, walk, 9)).values()) < 0.01


def test_the_live_thread_keeps_up_by_dropping_what_it_cannot_solve(state, walk):
    driver = LiveDriver(state).start()
    try:
        for i in range(120):  # 120 messages sent at once: faster than any solve
            driver.post("adult", walk.trackers(i), float(i))
        deadline = time.time() + 120
        while driver.status("adult") is None or driver.status("adult").time != 119.0:
            assert time.time() < deadline, "the newest message was never solved"
            time.sleep(0.05)
    finally:
        driver.stop()
    assert driver.solved + driver.coalesced == 120 and driver.coalesced > 0


def test_a_figure_removed_while_pending_is_reported_not_raised(state, walk):
    seen = []
    driver = LiveDriver(state, on_error=lambda fid, msg: seen.append((fid, msg)))
    driver.post("adult", walk.trackers(0))
    state.remove_figure("adult")
    assert driver.solve_pending() == 1
    assert seen and seen[0][0] == "adult" and "unknown figure 'adult'" in seen[0][1]


def test_a_recording_replays_its_rows_in_order_looping(state):
    rec = TrackerRecording(np.array([0.0, 0.01, 0.02]),
                           {n: np.array([[0, 1.6, 0], [0, 1.5, 0], [0, 1.4, 0.0]]) +
                            (0.2 if n == "lhand" else -0.2 if n == "rhand" else 0) * np.eye(3)[0]
                            for n in ("head", "lhand", "rhand")}, {})
    times = []
    driver = LiveDriver(state)
    post = driver.post
    driver.post = lambda fid, tr, t: (times.append(t), post(fid, tr, t))[1]
    rep = Replayer(driver, "adult", rec).start()
    deadline = time.time() + 30
    while len(times) < 7 and time.time() < deadline:
        time.sleep(0.01)
    rep.stop()
    assert len(times) >= 7
    # rows in order; a skipped row (the thread woke late) is skipped, never played late
    assert all(b > a for a, b in zip(times, times[1:], strict=False))
    assert times[0] == 0.0 and max(times) >= 0.03  # it looped (period 0.03 s)
    with pytest.raises(DriveError, match="has no joint skullbase"):
        Replayer(driver, "dog", rec)


# ---- the /drive websocket, behind the studio's gate -----------------------------------------
viser = pytest.importorskip("viser")


def drive_url(studio) -> str:
    return f"ws://127.0.0.1:{studio.port}/drive"


def wait_for(cond, seconds=120.0):
    deadline = time.time() + seconds
    while not cond():
        assert time.time() < deadline, "timed out"
        time.sleep(0.02)


def test_a_websocket_message_with_the_token_drives_the_figure(studio, walk):
    from websockets.sync.client import connect

    before = studio.live.solved
    with connect(drive_url(studio), additional_headers=studio.auth_headers()) as ws:
        ws.send(json.dumps({"figure": "adult", "trackers": {
            n: {"p": v["p"].tolist(), "q": v["q"].tolist()}
            for n, v in walk.trackers(20).items()}, "t": 20.5}))
        ws.send(json.dumps({"figure": "adult", "trackers": {"nose": {"p": [0, 1, 0]}}}))
        reply = json.loads(ws.recv(timeout=30))  # the bad one is answered, the socket stays
        assert "unknown tracker 'nose'" in reply["error"]
        ws.send(b"\x00\x01")
        assert "not binary" in json.loads(ws.recv(timeout=30))["error"]
        wait_for(lambda: studio.live.solved > before
                 and studio.live.status("adult").time == 20.5)
    fig = studio.state.figure("adult")
    assert max(joint_errors(fig, tracker_world(fig, walk, 20)).values()) < 0.01


def test_the_drive_socket_needs_the_token_and_a_good_origin(studio):
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    refused = studio.gate.refused
    with pytest.raises(InvalidStatus) as info:
        connect(drive_url(studio))
    assert info.value.response.status_code == 403
    assert "access token" in info.value.response.body.decode()
    with pytest.raises(InvalidStatus) as info:  # a web page elsewhere, even with the token
        connect(drive_url(studio), origin="http://evil.example",
                additional_headers=studio.auth_headers())
    assert info.value.response.status_code == 403
    assert studio.gate.refused == refused + 2
    with connect(drive_url(studio) + f"?token={studio.token}",
                 origin=f"http://127.0.0.1:{studio.port}") as ws:  # the studio's own page
        ws.send("{}")
        assert "needs \"figure\"" in json.loads(ws.recv(timeout=30))["error"]


def test_studio_drive_is_the_python_entry_point(studio, walk):
    studio.drive("adult", walk.trackers(100), time=100.25)
    wait_for(lambda: (s := studio.live.status("adult")) is not None and s.time == 100.25)
    fig = studio.state.figure("adult")
    assert max(joint_errors(fig, tracker_world(fig, walk, 100)).values()) < 0.01
    with pytest.raises(DriveError, match="unknown figure"):
        studio.drive("nobody", walk.trackers(0))


# ---- the command line -----------------------------------------------------------------------
def parse_cli(*argv):
    import argparse

    from manikin._cli import studio as cli

    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers())
    return cli.build_studio(parser.parse_args(["studio", *argv]))


def test_cli_drive_picks_the_first_humanoid_or_the_named_figure(tmp_path):
    _s, _p, _n, drive = parse_cli("--drive", str(WALK))
    assert drive[1] == "adult" and len(drive[0]) == 262
    _s, _p, _n, drive = parse_cli("--drive", str(WALK), "--drive-figure", "child")
    assert drive[1] == "child"
    with pytest.raises(DriveError, match="figure 'dog' has no joint"):
        parse_cli("--drive", str(WALK), "--drive-figure", "dog")
    with pytest.raises(DriveError, match="no figure in the scene can be driven"):
        parse_cli("--drive", str(WALK), "--no-family")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,head_x\n")
    with pytest.raises(ParseError, match="bad.csv:1:"):
        parse_cli("--drive", str(bad))


def test_manikin_studio_drive_replays_into_the_adult():
    import signal

    from helpers.studio_client import start

    proc, url, lines = start("--port", "0", "--drive", str(WALK))
    try:
        assert any(f"replaying {WALK} (262 rows, 4.37 s, looping) into adult" in ln
                   for ln in lines), lines
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    assert proc.returncode == 0
