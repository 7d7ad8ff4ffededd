"""Project folders: a snapshot (``scene.json`` + ``clips/*.npz``) and an append-only edit journal
(``journal.jsonl``) beside it, so that a server killed at any moment (``kill -9``) loses at most
the last second of edits and never leaves a project that does not load.

- Every edit reaches the journal within ``Autosaver.interval`` (0.3 s) of being made: the
  autosave thread appends one line per figure that changed since the last write, holding only
  what changed (the pose; the keys added and removed; the timeline's settings...), then
  ``fsync``s. Its cost grows with the edit, not with the project.
- A line is ``<crc32 hex> <json>``: a line cut short by a kill (the only damage an append can
  suffer) fails its check and is dropped with what came after it.
- Now and then (when the journal has grown past the snapshot's size or 1 MB, on Save and on
  stop) the whole scene is written as a new snapshot and the journal restarts. Snapshot and
  journal carry a generation number; a journal of another generation than its snapshot (a kill
  between the two writes) is left unread. Every file is written atomically (a temporary file in
  the same folder, then ``os.replace``), so a kill leaves the previous snapshot or the new one.
- Loading reads the snapshot and replays the journal over it. A folder from before the journal
  (``scene.json`` alone) loads as before and gains a journal on its first edit.

The JSON is self-contained (each skeleton is stored joint by joint) and exact: floats are
written with ``repr`` precision, so loading gives back bit-identical poses. Avatar claims are
saved by user name (``StudioState.restore_claim``).

Layout::

    DIR/scene.json          {"format": "manikin-studio", "version": 1, "generation": g,
                             "figures": [...], "poses": [...], "claims": {figure: user}}
    DIR/journal.jsonl       header {"journal": g}, then one record a line (``apply_record``)
    DIR/clips/<id>-<n>.npz  rotations, root_positions, [translations], frame_time
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import threading
import zlib
from pathlib import Path

import numpy as np

from ..errors import ParseError
from ..motion import Motion
from ..skeleton import EndSite, Joint, Pose, Skeleton
from .state import _ID, StudioState

FORMAT = "manikin-studio"
VERSION = 1
SCENE_FILE = "scene.json"
JOURNAL_FILE = "journal.jsonl"
#: the journal of a snapshot being written (renamed to ``JOURNAL_FILE`` once it is)
NEXT_JOURNAL_FILE = "journal.next.jsonl"


# ---- atomic writes ------------------------------------------------------------------------
def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temp file in the same folder + ``os.replace``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


# ---- skeletons ----------------------------------------------------------------------------
def _plain(v):
    if v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        return float(v)
    return [_plain(x) for x in v]


def skeleton_to_dict(sk: Skeleton) -> dict:
    joints = []
    for j in sk.joints:
        d = {"name": j.name, "parent": j.parent, "offset": _plain(j.offset), "kind": j.kind}
        for key in ("axes", "lower", "upper", "swing", "twist", "twist_axis"):
            v = getattr(j, key)
            if v is not None:
                d[key] = _plain(v)
        if tuple(float(x) for x in j.rest) != (1.0, 0.0, 0.0, 0.0):
            d["rest"] = _plain(j.rest)
        joints.append(d)
    sites = [{"name": s.name, "parent": s.parent, "offset": _plain(s.offset)}
             for s in sk.end_sites]
    return {"name": sk.name, "joints": joints, "end_sites": sites}


def skeleton_from_dict(d: dict) -> Skeleton:
    joints = []
    for jd in d["joints"]:
        kw = dict(jd)
        for key in ("offset", "lower", "upper", "twist_axis", "rest"):
            if kw.get(key) is not None:
                kw[key] = tuple(kw[key])
        if kw.get("twist") is not None:
            kw["twist"] = tuple(kw["twist"])
        if isinstance(kw.get("axes"), list):
            kw["axes"] = tuple(kw["axes"])
        joints.append(Joint(**kw))
    sites = [EndSite(s["name"], s["parent"], tuple(s["offset"])) for s in d.get("end_sites", [])]
    return Skeleton(tuple(joints), tuple(sites), d.get("name", ""))


# ---- the scene ----------------------------------------------------------------------------
def _key_dict(k) -> dict:
    return {"time": k.time, "rotations": k.rotations.tolist(),
            "root_position": k.root_position.tolist()}


def _pose_fields(fig) -> dict:
    p = fig.pose
    return {"pose": {"rotations": p.rotations.tolist(), "root_position": p.root_position.tolist(),
                     "translations": None if p.translations is None
                     else p.translations.tolist()},
            "angles": fig.angles.tolist(), "frame": fig.frame}


def _meta_fields(fig) -> dict:
    return {"name": fig.name, "color": list(fig.color), "placement": fig.placement.tolist(),
            "display_scale": fig.display_scale,
            "display_rotation": fig.display_rotation.tolist(), "source": fig.source}


def _timeline_fields(fig) -> dict:
    return {"interpolation": fig.interpolation, "loop": fig.loop, "time": fig.time,
            "duration": fig.duration}


def figure_to_dict(fig, clip_path: str | None) -> dict:
    """One figure as the JSON object stored in ``scene.json`` (and in a journal ``add``)."""
    d = {"id": fig.id, **_meta_fields(fig), "skeleton": skeleton_to_dict(fig.skeleton),
         **_pose_fields(fig), "clip": clip_path,
         "timeline": {**_timeline_fields(fig), "keys": [_key_dict(k) for k in fig.keys]}}
    return d


def _library(state: StudioState) -> list[dict]:
    out = []
    for name in state.pose_names():
        e = state.named_pose(name)
        out.append({"name": name, "joints": list(e["joints"]),
                    "rotations": e["rotations"].tolist(),
                    "root_position": e["root_position"].tolist()})
    return out


def _clip_bytes(clip) -> bytes:
    arrays = {"rotations": clip.rotations, "root_positions": clip.root_positions,
              "frame_time": np.array(clip.frame_time)}
    if clip.translations is not None:
        arrays["translations"] = clip.translations
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def new_clip_path(figure_id: str) -> str:
    """A fresh file name for a clip: never one an older snapshot or journal line may name."""
    import secrets

    return f"clips/{figure_id}-{secrets.token_hex(4)}.npz"


def store_clips(state: StudioState, folder: Path, known: dict) -> None:
    """Write every figure's clip not yet in ``folder`` (caller holds ``state.lock``);
    ``known``: figure id -> (clip, relative path), updated."""
    for fig in state.figures():
        if fig.clip is None:
            continue
        entry = known.get(fig.id)
        if entry is None or entry[0] is not fig.clip or not (folder / entry[1]).exists():
            rel = new_clip_path(fig.id)
            atomic_write_bytes(folder / rel, _clip_bytes(fig.clip))
            known[fig.id] = (fig.clip, rel)


def scene_to_dict(state: StudioState, clip_paths: dict) -> dict:
    """The JSON document of a scene (caller holds ``state.lock``); ``clip_paths``: figure id ->
    (clip, relative path) of the stored clips."""
    figures = [figure_to_dict(f, clip_paths[f.id][1] if f.clip is not None else None)
               for f in state.figures()]
    return {"format": FORMAT, "version": VERSION, "figures": figures, "poses": _library(state),
            "claims": state.claims()}


def save_project(state: StudioState, folder, written_clips: dict | None = None,
                 generation: int = 0) -> Path:
    """Save the scene into ``folder`` as a snapshot (created if needed); returns the scene
    file's path. ``written_clips`` (figure id -> (clip, relative path)) skips clips already in
    the folder; it is updated in place. ``generation``: the journal that goes with it."""
    folder = Path(folder)
    known = written_clips if written_clips is not None else {}
    with state.lock:
        store_clips(state, folder, known)
        doc = scene_to_dict(state, known)
    doc["generation"] = int(generation)
    scene = folder / SCENE_FILE
    atomic_write_bytes(scene, (json.dumps(doc, indent=1) + "\n").encode())
    return scene


def read_scene(scene: Path) -> dict:
    """The snapshot document, checked for format and version."""
    try:
        doc = json.loads(scene.read_bytes().decode("utf-8"), parse_constant=_no_constant)
    except UnicodeDecodeError as exc:
        raise ParseError(f"not UTF-8 text (byte {exc.start})", str(scene)) from None
    except json.JSONDecodeError as exc:
        raise ParseError(f"not valid JSON: {exc.msg}", str(scene), exc.lineno) from None
    except (ValueError, RecursionError) as exc:  # NaN / Infinity, or nested too deeply
        raise ParseError(f"not valid JSON: {exc}", str(scene)) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ParseError(f"not a manikin studio project (expected \"format\": \"{FORMAT}\")",
                         str(scene))
    if doc.get("version") != VERSION:
        raise ParseError(f"unsupported project version {doc.get('version')!r} "
                         f"(this manikin reads version {VERSION})", str(scene))
    return doc


def load_project(state: StudioState, folder, clip_paths: dict | None = None) -> bool:
    """Replace the scene with the one saved in ``folder`` (snapshot + journal); ``False`` if
    there is none yet. ``clip_paths`` (if given) receives figure id -> (clip, relative path).

    A malformed snapshot raises ``ParseError`` naming it, and leaves ``state`` unchanged; a
    journal's torn last line is left out (``read_journal``).
    """
    folder = Path(folder)
    scene = folder / SCENE_FILE
    if not scene.exists():
        return False
    doc = read_scene(scene)
    expected = doc.get("generation", 0)
    if not isinstance(expected, int) or isinstance(expected, bool) or expected < 0:
        raise ParseError(f"generation: expected a whole number >= 0, got {expected!r}",
                         str(scene))
    for path in (folder / JOURNAL_FILE, folder / NEXT_JOURNAL_FILE):  # in generation order
        journal = read_journal(path, expected)
        if journal.current:
            replay(doc, journal.records, path)
            expected += 1
    for key in ("figures", "poses"):
        if not isinstance(doc.get(key, []), list):
            raise ParseError(f"{key}: expected a list, got {type(doc[key]).__name__}", str(scene))
    specs, rels = [], {}
    for i, d in enumerate(doc.get("figures", [])):
        where = f"figure {i} ({d.get('id', '?') if isinstance(d, dict) else '?'})"
        try:
            fid = d["id"]
            if not isinstance(fid, str) or not _ID.fullmatch(fid):
                raise ValueError(f"figure id {fid!r} is not a plain name (letters, digits, _ -)")
            if any(spec["figure_id"] == fid for spec in specs):
                raise ValueError(f"figure id {fid!r} appears twice")
            sk = skeleton_from_dict(d["skeleton"])
            p = d["pose"]
            tr = p.get("translations")
            pose = Pose(np.array(p["rotations"], dtype=np.float64),
                        np.array(p["root_position"], dtype=np.float64),
                        None if tr is None else np.array(tr, dtype=np.float64))
            clip = None
            if d.get("clip"):
                rels[fid] = d["clip"]
                rel = Path(d["clip"])
                if rel.is_absolute() or ".." in rel.parts:
                    raise ValueError(f"clip path {d['clip']!r} leaves the project folder")
                with np.load(folder / rel) as z:
                    clip = Motion(sk, z["rotations"], z["root_positions"],
                                  z["translations"] if "translations" in z else None,
                                  float(z["frame_time"]), name=d.get("name", ""))
            timeline = _timeline(d.get("timeline") or {}, len(sk.names))
            specs.append(dict(**timeline, skeleton=sk, name=d["name"], pose=pose, clip=clip,
                              figure_id=d["id"], color=tuple(d["color"]),
                              placement=d["placement"], display_scale=d["display_scale"],
                              display_rotation=d.get("display_rotation", (1.0, 0, 0, 0)),
                              source=d.get("source", {}), angles=d["angles"],
                              frame=d.get("frame", 0)))
        except Exception as exc:  # any malformed field: name the figure and the field
            what = f"missing field {exc}" if isinstance(exc, KeyError) else str(exc)
            raise ParseError(f"{where}: {what}", str(scene)) from None
    poses = []
    for i, e in enumerate(doc.get("poses", [])):
        try:
            rot = np.array(e["rotations"], dtype=np.float64)
            if rot.shape != (len(e["joints"]), 4):
                raise ValueError(f"rotations: expected ({len(e['joints'])}, 4), got {rot.shape}")
            poses.append((str(e["name"]), e["joints"], rot,
                          np.array(e["root_position"], dtype=np.float64).reshape(3)))
        except Exception as exc:
            what = f"missing field {exc}" if isinstance(exc, KeyError) else str(exc)
            raise ParseError(f"pose library entry {i}: {what}", str(scene)) from None
    claims = doc.get("claims") or {}
    if not isinstance(claims, dict) or not all(
            isinstance(k, str) and isinstance(v, str) for k, v in claims.items()):
        raise ParseError("claims: expected {figure id: user name}", str(scene))
    for target in (StudioState(), state):  # a scratch state first: any bad value raises here
        if target is state:
            state.clear()
        try:
            for spec in specs:
                fig = target.add_figure(**spec)
                if target is not state:  # world positions finite (offsets of 1e308 overflow)
                    _check_finite(spec)
                elif clip_paths is not None and fig.clip is not None:
                    clip_paths[fig.id] = (fig.clip, rels[fig.id])
            for name, joints, rot, root in poses:
                target.add_named_pose(name, joints, rot, root)
        except Exception as exc:  # a value the state refuses: name the file
            if target is state:
                raise
            raise ParseError(f"invalid value: {exc}", str(scene)) from None
    for fid, user in claims.items():
        if fid in {s["figure_id"] for s in specs}:
            state.restore_claim(fid, user)
    return True


def _check_finite(spec: dict) -> None:
    """A ``ParseError`` if the figure's pose or clip has a non-finite world position."""
    from ..io._limits import check_motion

    sk, pose = spec["skeleton"], spec["pose"]
    check_motion(Motion(sk, pose.rotations[None], pose.root_position[None],
                        None if pose.translations is None else pose.translations[None]),
                 f"figure {spec['figure_id']}")
    if spec["clip"] is not None:
        check_motion(spec["clip"], f"figure {spec['figure_id']} clip")


def _no_constant(name):
    raise ValueError(f"{name} is not JSON")


def _timeline(t: dict, n_joints: int) -> dict:
    """A figure's keys and timeline settings from its ``"timeline"`` entry."""
    from .keyframes import Key, check_method

    keys = []
    for i, k in enumerate(t.get("keys", [])):
        rot = np.array(k["rotations"], dtype=np.float64)
        root = np.array(k["root_position"], dtype=np.float64)
        time_ = float(k["time"])
        if rot.shape != (n_joints, 4) or root.shape != (3,) or not np.isfinite(time_):
            raise ValueError(f"timeline key {i}: expected rotations ({n_joints}, 4), "
                             f"root_position (3,) and a finite time")
        keys.append(Key(time_, rot, root))
    method = check_method(str(t.get("interpolation", "slerp")))
    return {"keys": tuple(sorted(keys, key=lambda k: k.time)), "interpolation": method,
            "loop": bool(t.get("loop", False)), "time": float(t.get("time", 0.0)),
            "duration": float(t.get("duration", 2.0))}


# ---- the journal ----------------------------------------------------------------------------
def encode_line(obj: dict) -> bytes:
    """One journal line: ``<crc32 of the JSON, 8 hex digits> <JSON>\\n``."""
    body = json.dumps(obj, separators=(",", ":")).encode()
    return b"%08x " % zlib.crc32(body) + body + b"\n"


class Journal:
    """What ``read_journal`` found: the records, the byte offset after the last good line, and
    whether the file belongs to the snapshot's generation."""

    def __init__(self, records: list, good_bytes: int, current: bool, dropped: int):
        self.records, self.good_bytes = records, good_bytes
        self.current, self.dropped = current, dropped


def read_journal(path: Path, generation: int) -> Journal:
    """The records of ``path`` if its header names ``generation``; reading stops at the first
    line that fails its checksum (a write cut short by a kill: it and anything after it is
    left out, ``dropped`` counts those lines)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return Journal([], 0, False, 0)
    records, offset, dropped, header = [], 0, 0, None
    lines = data.split(b"\n")
    for n, line in enumerate(lines[:-1]):  # the part after the last newline is incomplete
        crc, _, body = line.partition(b" ")
        try:
            ok = len(crc) == 8 and int(crc, 16) == zlib.crc32(body)
            obj = json.loads(body, parse_constant=_not_json) if ok else None
        except (ValueError, RecursionError):
            ok, obj = False, None
        if not ok or not isinstance(obj, dict):
            dropped = len(lines) - 1 - n
            break
        if header is None:
            header = obj
            if header.get("journal") != generation:
                return Journal([], 0, False, 0)
        else:
            records.append(obj)
        offset += len(line) + 1
    if lines[-1]:
        dropped += 1
    return Journal(records, offset, header is not None, dropped)


def _not_json(name: str):
    raise ValueError(f"{name} is not JSON")


def replay(doc: dict, records: list, path: Path) -> None:
    """Apply journal records to a snapshot document, in place."""
    figs = {d["id"]: d for d in doc.get("figures", []) if isinstance(d, dict) and "id" in d}
    for n, rec in enumerate(records):
        try:
            apply_record(figs, doc, rec)
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ParseError(f"journal record {n + 1} ({rec.get('op')!r}): cannot apply "
                             f"({exc!r})", str(path), n + 2) from None
    doc["figures"] = list(figs.values())


def apply_record(figs: dict, doc: dict, rec: dict) -> None:
    """One record: ``add`` (a whole figure), ``set`` (some fields of one), ``remove``,
    ``order`` (the figures' order), ``poses`` (the pose library), ``claims``."""
    op = rec["op"]
    if op == "add":
        figs[rec["figure"]["id"]] = rec["figure"]
    elif op == "remove":
        figs.pop(rec["id"], None)
    elif op == "order":
        ordered = {fid: figs[fid] for fid in rec["ids"] if fid in figs}
        ordered.update(figs)
        figs.clear()
        figs.update(ordered)
    elif op == "set":
        d = figs[rec["id"]]
        for key in ("name", "color", "placement", "display_scale", "display_rotation", "source",
                    "pose", "angles", "frame"):
            if key in rec:
                d[key] = rec[key]
        t = d.setdefault("timeline", {})
        t.update(rec.get("timeline", {}))
        if "keys_del" in rec or "keys_add" in rec:
            gone = set(rec.get("keys_del", ()))
            t["keys"] = [k for k in t.get("keys", []) if k["time"] not in gone]
            t["keys"] += rec.get("keys_add", [])
    elif op == "poses":
        doc["poses"] = rec["poses"]
    elif op == "claims":
        doc["claims"] = rec["claims"]
    else:
        raise ValueError(f"unknown record {op!r}")


def figure_record(old, new, clip_path: str | None) -> dict | None:
    """The journal record that turns figure ``old`` (``None``: not there) into ``new``; only
    what changed (identity of the immutable parts, equality of the small ones)."""
    if old is None or old.skeleton is not new.skeleton or old.clip is not new.clip:
        return {"op": "add", "figure": figure_to_dict(new, clip_path)}
    rec: dict = {}
    meta = _meta_fields(new)
    if meta != _meta_fields(old):
        rec.update(meta)
    if old.pose is not new.pose or old.angles is not new.angles or old.frame != new.frame:
        rec.update(_pose_fields(new))
    timeline = _timeline_fields(new)
    if timeline != _timeline_fields(old):
        rec["timeline"] = timeline
    if old.keys is not new.keys:
        before, after = {id(k) for k in old.keys}, {id(k) for k in new.keys}
        gone = [k.time for k in old.keys if id(k) not in after]
        added = [_key_dict(k) for k in new.keys if id(k) not in before]
        if gone:
            rec["keys_del"] = gone
        if added:
            rec["keys_add"] = added
    if not rec:
        return None
    return {"op": "set", "id": new.id, **rec}


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class Autosaver:
    """Journals every edit within ``interval`` seconds (append + ``fsync``) and writes a new
    snapshot now and then; listens to the state, writes on its own threads.

    A snapshot does not hold the journal up: the scene is captured (under the state's lock) and
    a new journal started at that instant (``NEXT_JOURNAL_FILE``, one generation on); edits go
    on being journaled there while a second thread writes the snapshot, which then renames the
    new journal into place. A kill at any point leaves a snapshot and the journal(s) that bring
    it up to date (``load_project`` replays them in generation order).

    ``clip_paths``: figure id -> (clip, relative path) of the clips already in the folder
    (``load_project`` fills it). ``save_now()`` writes a snapshot and waits for it; ``stop()``
    journals the last edits and writes a final snapshot.
    """

    def __init__(self, state: StudioState, folder, interval: float = 0.3,
                 clip_paths: dict | None = None, compact_bytes: int = 2**20):
        self.state = state
        self.folder = Path(folder)
        self.interval = float(interval)
        self.compact_bytes = int(compact_bytes)
        self._dirty = threading.Event()
        self._stop = threading.Event()
        self.last_error: Exception | None = None
        self.saves = 0  # snapshots written
        self.flushes = 0  # journal writes
        self.journal_bytes = self._header_bytes = 0
        self.snapshot_bytes = 0
        self._clips: dict = dict(clip_paths or {})
        self._write_lock = threading.Lock()  # the journal file and the baseline
        self._snapshot_lock = threading.Lock()  # one snapshot at a time
        self._snapshotter: threading.Thread | None = None
        self._journal = None
        self._generation = 0
        self._saved_version = -1
        self._figures: dict = {}
        self._poses: dict = {}
        self._claims: dict = {}
        self.folder.mkdir(parents=True, exist_ok=True)
        if not self._continue_journal():
            self.save_now()
        state.add_listener(self._on_change)
        self._thread = threading.Thread(target=self._run, name="manikin-autosave", daemon=True)
        self._thread.start()

    # ---- files -----------------------------------------------------------------------------
    def _baseline(self) -> None:  # caller holds the state's lock
        self._figures = {f.id: f for f in self.state.figures()}
        self._poses = {n: self.state.named_pose(n) for n in self.state.pose_names()}
        self._claims = self.state.claims()
        self._saved_version = self.state.version

    def _continue_journal(self) -> bool:
        """Go on appending to the folder's journal if it is the one its snapshot names and no
        snapshot was cut short (the state was loaded from both); ``False``: write a snapshot."""
        scene = self.folder / SCENE_FILE
        if not scene.exists() or (self.folder / NEXT_JOURNAL_FILE).exists():
            return False
        try:
            self._generation = int(read_scene(scene).get("generation", 0))
        except (ParseError, ValueError, TypeError):
            return False
        path = self.folder / JOURNAL_FILE
        journal = read_journal(path, self._generation)
        if not journal.current:
            return False
        with self.state.lock:
            self._baseline()
        f = open(path, "r+b")
        f.truncate(journal.good_bytes)  # a torn last line goes before anything is appended
        f.seek(journal.good_bytes)
        self._journal = f
        self.journal_bytes = journal.good_bytes
        self._header_bytes = 0 if journal.records else journal.good_bytes
        self.snapshot_bytes = scene.stat().st_size
        return True

    def _on_change(self, changed: set[str]) -> None:
        self._dirty.set()

    # ---- the journal -----------------------------------------------------------------------
    def _records(self) -> list[dict]:
        """The records since the last write (caller holds the state's lock); moves the
        baseline to the current state."""
        st = self.state
        records = []
        now = {f.id: f for f in st.figures()}
        for fid in self._figures:
            if fid not in now:
                records.append({"op": "remove", "id": fid})
        store_clips(st, self.folder, self._clips)
        for fid, fig in now.items():
            rec = figure_record(self._figures.get(fid), fig,
                                self._clips[fid][1] if fig.clip is not None else None)
            if rec is not None:
                records.append(rec)
        kept = [fid for fid in self._figures if fid in now]
        expected = kept + [fid for fid in now if fid not in self._figures]
        if expected != list(now):
            records.append({"op": "order", "ids": list(now)})
        poses = {n: st.named_pose(n) for n in st.pose_names()}
        if poses.keys() != self._poses.keys() or any(poses[n] is not self._poses[n]
                                                    for n in poses):
            records.append({"op": "poses", "poses": _library(st)})
        claims = st.claims()
        if claims != self._claims:
            records.append({"op": "claims", "claims": claims})
        self._figures, self._poses, self._claims = now, poses, claims
        self._saved_version = st.version
        return records

    def _append(self) -> int:  # caller holds the write lock
        with self.state.lock:
            if self.state.version == self._saved_version:
                return 0
            records = self._records()
        if not records:
            return 0
        data = b"".join(encode_line(r) for r in records)
        self._journal.write(data)
        self._journal.flush()
        os.fsync(self._journal.fileno())
        self.journal_bytes += len(data)
        self.flushes += 1
        return len(data)

    def flush(self) -> int:
        """Journal what changed since the last write; returns the bytes appended. Starts a
        snapshot (on its own thread) once the journal outgrows ``compact_bytes`` and the
        last snapshot."""
        with self._write_lock:
            n = self._append()
            big = self.journal_bytes > max(self.compact_bytes, self.snapshot_bytes)
        if big and self._snapshot_lock.acquire(blocking=False):
            self._snapshotter = threading.Thread(target=self._snapshot, args=(True,),
                                                 name="manikin-snapshot", daemon=True)
            self._snapshotter.start()
        return n

    # ---- snapshots ---------------------------------------------------------------------------
    def _capture(self) -> tuple[dict, int]:
        """The scene at this instant, and a new journal from it on (one generation on)."""
        with self._write_lock:
            if self._journal is not None:
                self._append()  # the old journal is complete up to the capture
            with self.state.lock:
                store_clips(self.state, self.folder, self._clips)
                doc = scene_to_dict(self.state, self._clips)
                self._baseline()
                current = {f.id for f in self.state.figures()}
            self._clips = {fid: v for fid, v in self._clips.items() if fid in current}
            generation = self._generation + 1
            doc["generation"] = generation
            header = encode_line({"journal": generation})
            atomic_write_bytes(self.folder / NEXT_JOURNAL_FILE, header)
            if self._journal is not None:
                self._journal.close()
            self._journal = open(self.folder / NEXT_JOURNAL_FILE, "ab")
            self._generation = generation
            self.journal_bytes = self._header_bytes = len(header)
        return doc, generation

    def _snapshot(self, locked: bool = False) -> Path:
        """Capture, write ``scene.json``, then put the new journal in the old one's place."""
        if not locked:
            self._snapshot_lock.acquire()
        try:
            doc, _generation = self._capture()
            data = (json.dumps(doc, separators=(",", ":")) + "\n").encode()
            scene = self.folder / SCENE_FILE
            atomic_write_bytes(scene, data)
            with self._write_lock:  # appends go on into the same (renamed) file
                os.replace(self.folder / NEXT_JOURNAL_FILE, self.folder / JOURNAL_FILE)
                _fsync_folder(self.folder)
                keep = {rel for _clip, rel in self._clips.values()}
            keep |= {f["clip"] for f in doc["figures"] if f.get("clip")}
            for path in (self.folder / "clips").glob("*.npz"):
                if f"clips/{path.name}" not in keep:
                    try:
                        path.unlink()
                    except OSError:
                        pass
            self.snapshot_bytes = len(data)
            self.saves += 1
            return scene
        except OSError as exc:
            self.last_error = exc
            raise
        finally:
            self._snapshot_lock.release()

    def save_now(self) -> Path:
        """Write a snapshot now (the Save button) and wait for it; returns the scene file."""
        return self._snapshot()

    def _run(self) -> None:
        while not self._stop.is_set():
            self._dirty.wait(timeout=0.5)
            if self._stop.is_set():
                break
            if not self._dirty.is_set():
                continue
            self._stop.wait(self.interval)  # gather a burst of edits into one write
            self._dirty.clear()
            try:
                self.flush()
                self.last_error = None
            except OSError as exc:  # reported in the UI by the app
                self.last_error = exc

    def stop(self) -> None:
        self._stop.set()
        self._dirty.set()
        self._thread.join(timeout=5)
        with self._write_lock:
            self._append()
            changed = self.journal_bytes > self._header_bytes
        if changed:
            self._snapshot()  # waits for a snapshot under way, then writes the final one
        with self._write_lock:
            if self._journal is not None:
                self._journal.close()
                self._journal = None
