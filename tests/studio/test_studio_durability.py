"""Project durability: the edit journal (what one edit costs, torn lines, generations, old
folders, avatar claims), and repeated ``kill -9`` of a real ``manikin studio`` process while a
websocket client edits through the panel as a browser does: every restart loads, and loses at
most the last second of edits."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers.studio_client import start

from manikin import models
from manikin.studio.persistence import (
    JOURNAL_FILE,
    NEXT_JOURNAL_FILE,
    SCENE_FILE,
    Autosaver,
    load_project,
    read_journal,
    save_project,
)
from manikin.studio.state import StudioError, StudioState


def family() -> StudioState:
    st = StudioState()
    st.add_figure(models.humanoid(stature=1.75, loa=2, age="adult"), name="Adult",
                  figure_id="adult")
    st.add_figure(models.dog(), name="Dog", figure_id="dog")
    return st


def loaded(folder) -> StudioState:
    st = StudioState()
    assert load_project(st, folder)
    return st


def same_scene(a: StudioState, b: StudioState) -> None:
    assert [f.id for f in a.figures()] == [f.id for f in b.figures()]
    for fa in a.figures():
        fb = b.figure(fa.id)
        np.testing.assert_array_equal(fa.pose.rotations, fb.pose.rotations)
        np.testing.assert_array_equal(fa.pose.root_position, fb.pose.root_position)
        np.testing.assert_array_equal(fa.angles, fb.angles)
        assert (fa.time, fa.duration, fa.loop, fa.interpolation, fa.name) == \
            (fb.time, fb.duration, fb.loop, fb.interpolation, fb.name)
        assert [k.time for k in fa.keys] == [k.time for k in fb.keys]
        for ka, kb in zip(fa.keys, fb.keys, strict=True):
            np.testing.assert_array_equal(ka.rotations, kb.rotations)
    assert a.pose_names() == b.pose_names()
    assert a.claims() == b.claims()


def test_every_kind_of_edit_is_journaled_and_replays_exactly(tmp_path):
    st = family()
    saver = Autosaver(st, tmp_path, interval=0.01)
    try:
        st.set_dof("adult", "l_shoulder", 0, 0.4)
        st.set_key("adult", 0.0)
        st.set_dof("adult", "l_shoulder", 0, -0.3)
        st.set_key("adult", 0.5)
        st.set_key("adult", 1.0)
        st.delete_key("adult", 0.5)
        st.move_key("adult", 1.0, 1.25)
        st.set_interpolation("adult", "nlerp")
        st.set_loop("adult", True)
        st.set_time("adult", 0.25)
        st.save_named_pose("wave", "adult")
        st.set_root_position("dog", (0.5, 0.0, 0.25))
        st.add_figure(models.dog(), name="Puppy", figure_id="puppy")
        st.remove_figure("dog")
        st.claim("puppy", 7, "alice")
        saver.flush()
        assert saver.saves == 1 and saver.flushes >= 1
        same_scene(st, loaded(tmp_path))  # snapshot + journal
        journal = read_journal(tmp_path / JOURNAL_FILE, 1)
        assert journal.current and journal.records
        assert {r["op"] for r in journal.records} >= {"set", "add", "remove", "poses", "claims"}
    finally:
        saver.stop()
    same_scene(st, loaded(tmp_path))  # the final snapshot


def test_one_edit_costs_the_same_in_a_small_and_a_big_project(tmp_path):
    sizes = {}
    for n_keys in (0, 300):
        st = family()
        for k in range(n_keys):
            st.set_dof("adult", "l_shoulder", 0, 0.001 * k)
            st.set_key("adult", 0.01 * k)
        folder = tmp_path / f"k{n_keys}"
        saver = Autosaver(st, folder, interval=60, compact_bytes=2**30)
        try:
            st.set_dof("adult", "skullbase", 1, 0.25)
            sizes[n_keys] = (saver.flush(), (folder / SCENE_FILE).stat().st_size)
        finally:
            saver.stop()
    (small_edit, small_scene), (big_edit, big_scene) = sizes[0], sizes[300]
    assert big_scene > 10 * small_scene  # the project grew by its keys ...
    assert big_edit < 1.1 * small_edit < 20_000  # ... what one edit writes did not


def test_a_torn_last_line_is_dropped_and_the_journal_goes_on(tmp_path):
    st = family()
    saver = Autosaver(st, tmp_path, interval=60)
    st.set_dof("adult", "skullbase", 1, 0.25)
    saver.flush()
    good = StudioState()
    load_project(good, tmp_path)
    st.set_dof("adult", "skullbase", 1, -0.5)
    saver.flush()
    saver._journal.close()  # "killed": no final snapshot
    path = tmp_path / JOURNAL_FILE
    data = path.read_bytes()
    path.write_bytes(data[:-40])  # the last write cut short
    back = loaded(tmp_path)
    same_scene(good, back)
    assert read_journal(path, 1).dropped == 1
    # the next server truncates the torn line before it appends
    saver2 = Autosaver(back, tmp_path, interval=60)
    back.set_dof("adult", "skullbase", 1, 0.125)
    saver2.flush()
    saver2._journal.close()
    same_scene(back, loaded(tmp_path))


def test_a_journal_of_another_generation_is_not_replayed(tmp_path):
    st = family()
    j = st.figure("adult").skeleton.index("skullbase")
    saver = Autosaver(st, tmp_path, interval=60)
    st.set_dof("adult", "skullbase", 1, 0.25)
    saver.flush()
    first = st.figure("adult").angles[j, 1]
    stale = (tmp_path / JOURNAL_FILE).read_bytes()
    st.set_dof("adult", "skullbase", 1, -0.5)
    second = st.figure("adult").angles[j, 1]
    saver.save_now()  # a kill between this snapshot and its new journal leaves the old one
    saver._journal.close()
    (tmp_path / JOURNAL_FILE).write_bytes(stale)
    assert first != second
    assert loaded(tmp_path).figure("adult").angles[j, 1] == second  # the stale edit: not replayed


def test_a_kill_while_a_snapshot_is_written_loses_nothing(tmp_path):
    import shutil

    st = family()
    saver = Autosaver(st, tmp_path / "p", interval=60)
    st.set_dof("adult", "skullbase", 1, 0.25)
    saver.flush()
    doc, generation = saver._capture()  # the snapshot thread has captured the scene ...
    st.set_dof("dog", 1, 0, 0.2)  # ... edits go on into the next journal
    st.set_key("adult", 0.5)
    saver.flush()
    assert (tmp_path / "p" / NEXT_JOURNAL_FILE).exists()
    shutil.copytree(tmp_path / "p", tmp_path / "before_scene")  # killed now: old scene
    (tmp_path / "p" / SCENE_FILE).write_text(json.dumps(doc))  # ... or after the new scene
    shutil.copytree(tmp_path / "p", tmp_path / "before_rename")
    saver._journal.close()
    for folder in ("before_scene", "before_rename"):
        same_scene(st, loaded(tmp_path / folder))
        # and the next server starts from there (a fresh snapshot, one journal again)
        back = loaded(tmp_path / folder)
        again = Autosaver(back, tmp_path / folder, interval=60)
        assert not (tmp_path / folder / NEXT_JOURNAL_FILE).exists()
        back.set_dof("dog", 1, 0, -0.1)
        again.flush()
        again._journal.close()
        same_scene(back, loaded(tmp_path / folder))
    assert generation == 2


def test_an_old_project_folder_loads_and_gains_a_journal(tmp_path):
    st = family()
    save_project(st, tmp_path)  # scene.json alone, as before the journal
    doc = json.loads((tmp_path / SCENE_FILE).read_text())
    doc.pop("generation")
    doc.pop("claims")
    for f in doc["figures"]:
        f["clip"] = None
    (tmp_path / SCENE_FILE).write_text(json.dumps(doc))
    back = loaded(tmp_path)
    same_scene(st, back)
    saver = Autosaver(back, tmp_path, interval=60)
    back.set_dof("dog", 1, 0, 0.2)
    saver.flush()
    saver._journal.close()
    assert (tmp_path / JOURNAL_FILE).exists()
    same_scene(back, loaded(tmp_path))


def test_avatar_claims_are_saved_and_taken_back_by_the_same_name(tmp_path):
    st = family()
    saver = Autosaver(st, tmp_path, interval=60)
    st.claim("dog", 3, "alice")
    saver.flush()
    saver._journal.close()
    back = loaded(tmp_path)
    assert back.claims() == {"dog": "alice"}
    with back.acting(11), pytest.raises(StudioError, match="alice's avatar"):
        back.set_dof("dog", 1, 0, 0.3)
    with pytest.raises(StudioError):
        back.claim("dog", 11, "bob")
    back.claim("dog", 12, "alice")  # alice, reconnected with a new client id
    with back.acting(12):
        back.set_dof("dog", 1, 0, 0.3)


# ---- kill -9 of a real server ----------------------------------------------------------------
viser = pytest.importorskip("viser")


def _decode(raw: bytes) -> list[dict]:
    """The messages in one server -> client websocket message (viser's wire format)."""
    import msgspec
    import zstandard

    size = int.from_bytes(raw[:8], "little")
    clen = int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16:16 + clen], max_output_size=size)
    return msgspec.msgpack.decode(inner)["messages"]


class PanelDriver:
    """A websocket client that uses the studio's panel as a browser does: it picks a figure
    in the "Figure" dropdown and moves the "Time (s)" slider."""

    def __init__(self, url: str):
        from urllib.parse import parse_qs, urlsplit

        from viser import _messages
        from websockets.sync.client import connect

        self._messages = _messages
        parts = urlsplit(url)
        token = parse_qs(parts.query)["token"][0]
        self.ws = connect(f"ws://{parts.netloc}/", subprotocols=[f"viser-v{viser.__version__}"],
                          additional_headers={"Authorization": f"token {token}"},
                          max_size=None, open_timeout=60)
        self.widgets: dict[str, dict] = {}
        self._ready = threading.Event()
        threading.Thread(target=self._read, daemon=True).start()
        self.send(_messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 1.4, 4.0), fov=1.0, near=0.01, far=100.0,
            image_height=600, image_width=800, look_at=(0.0, 0.75, 0.0),
            up_direction=(0.0, 1.0, 0.0)))

    def _read(self):
        try:
            for raw in self.ws:
                for m in _decode(raw):
                    label = (m.get("props") or {}).get("label")
                    if label in ("Figure", "Time (s)"):
                        self.widgets[label] = m
                if {"Figure", "Time (s)"} <= set(self.widgets):
                    self._ready.set()
        except Exception:
            pass

    def send(self, message) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def set(self, label: str, value) -> None:
        self.send(self._messages.GuiUpdateMessage(self.widgets[label]["uuid"],
                                                  {"value": value}))

    def pick(self, figure_option: str) -> None:
        assert self._ready.wait(120), f"panel widgets never arrived: {set(self.widgets)}"
        assert figure_option in self.widgets["Figure"]["props"]["options"]
        self.set("Figure", figure_option)

    def close(self):
        try:
            self.ws.close()
        except Exception:
            pass


def start_studio(project: Path) -> tuple[subprocess.Popen, str]:
    proc, url, _lines = start("--port", "0", "--project", str(project))
    threading.Thread(target=proc.stdout.read, daemon=True).start()  # keep its pipe drained
    return proc, url


def test_kill_9_during_edits_loses_at_most_one_second_and_never_corrupts(tmp_path):
    project = tmp_path / "proj"
    rng = random.Random(14)
    losses = []
    for cycle in range(4):
        proc, url = start_studio(project)
        driver = PanelDriver(url)
        try:
            driver.pick("adult: Adult")
            time.sleep(1.0)  # the selection reaches the server before the first edit
            sent = []  # (monotonic time, value)
            offset = 0.0025 * (cycle % 2)  # no value repeats the previous cycle's
            until = time.monotonic() + rng.uniform(1.3, 3.0)
            k = 0
            while time.monotonic() < until:
                k += 1
                value = round(offset + 0.005 * k, 6)
                driver.set("Time (s)", value)
                sent.append((time.monotonic(), value))
                time.sleep(0.01)
            killed_at = time.monotonic()
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            driver.close()
            if proc.poll() is None:
                proc.kill()
        back = loaded(project)  # never corrupt: it loads
        t = back.figure("adult").time
        values = [v for _, v in sent]
        kept = [i for i, v in enumerate(values) if abs(v - t) < 1e-9]
        due = [i for i, (ts, _) in enumerate(sent) if ts <= killed_at - 1.0]
        if due:
            assert kept, f"cycle {cycle}: none of the edits survived (time {t})"
            assert kept[0] >= due[-1], (f"cycle {cycle}: lost edits older than 1 s "
                                        f"({sent[kept[0]][0] - killed_at:.2f} s)")
        losses.append(killed_at - (sent[kept[0]][0] if kept else killed_at))
    print("seconds of edits lost per kill:", [round(x, 2) for x in losses])
    assert max(losses) <= 1.0
