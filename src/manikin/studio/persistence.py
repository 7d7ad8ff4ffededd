"""Project folders: the scene saved as ``scene.json`` (figures, skeletons, poses) and each clip as
``clips/<figure>.npz``, every file written atomically (a temporary file in the same folder, then
``os.replace``), so a killed server leaves the previous save or the new one, never half a file.

The JSON is self-contained (each skeleton is stored joint by joint) and exact: floats are
written with ``repr`` precision, so loading gives back bit-identical poses.

Layout::

    DIR/scene.json          {"format": "manikin-studio", "version": 1, "figures": [...],
                             "poses": [...]}  (each figure with its "timeline" of keys)
    DIR/clips/<id>.npz      rotations, root_positions, [translations], frame_time
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ..errors import ParseError
from ..motion import Motion
from ..skeleton import EndSite, Joint, Pose, Skeleton
from .state import _ID, StudioState

FORMAT = "manikin-studio"
VERSION = 1
SCENE_FILE = "scene.json"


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
def scene_to_dict(state: StudioState) -> tuple[dict, dict[str, Motion]]:
    """The JSON document of a scene, and the clips to store beside it (by figure id)."""
    figures, clips = [], {}
    with state.lock:
        for fig in state.figures():
            p = fig.pose
            d = {
                "id": fig.id, "name": fig.name, "color": list(fig.color),
                "placement": fig.placement.tolist(), "display_scale": fig.display_scale,
                "display_rotation": fig.display_rotation.tolist(),
                "source": fig.source, "skeleton": skeleton_to_dict(fig.skeleton),
                "pose": {"rotations": p.rotations.tolist(),
                         "root_position": p.root_position.tolist(),
                         "translations": None if p.translations is None
                         else p.translations.tolist()},
                "angles": fig.angles.tolist(), "frame": fig.frame,
                "clip": None,
                "timeline": {"interpolation": fig.interpolation, "loop": fig.loop,
                             "time": fig.time, "duration": fig.duration,
                             "keys": [{"time": k.time, "rotations": k.rotations.tolist(),
                                       "root_position": k.root_position.tolist()}
                                      for k in fig.keys]},
            }
            if fig.clip is not None:
                d["clip"] = f"clips/{fig.id}.npz"
                clips[fig.id] = fig.clip
            figures.append(d)
        poses = []
        for name in state.pose_names():
            e = state.named_pose(name)
            poses.append({"name": name, "joints": list(e["joints"]),
                          "rotations": e["rotations"].tolist(),
                          "root_position": e["root_position"].tolist()})
    return {"format": FORMAT, "version": VERSION, "figures": figures, "poses": poses}, clips


def save_project(state: StudioState, folder, written_clips: dict | None = None) -> Path:
    """Save the scene into ``folder`` (created if needed); returns the scene file's path.

    ``written_clips`` (figure id -> clip object) skips clips already written by an earlier save
    into the same folder; it is updated in place.
    """
    folder = Path(folder)
    doc, clips = scene_to_dict(state)
    for fid, clip in clips.items():
        path = folder / "clips" / f"{fid}.npz"
        if written_clips is not None and written_clips.get(fid) is clip and path.exists():
            continue
        arrays = {"rotations": clip.rotations, "root_positions": clip.root_positions,
                  "frame_time": np.array(clip.frame_time)}
        if clip.translations is not None:
            arrays["translations"] = clip.translations
        import io

        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write_bytes(path, buf.getvalue())
        if written_clips is not None:
            written_clips[fid] = clip
    scene = folder / SCENE_FILE
    atomic_write_bytes(scene, (json.dumps(doc, indent=1) + "\n").encode())
    return scene


def load_project(state: StudioState, folder) -> bool:
    """Replace the scene with the one saved in ``folder``; ``False`` if there is none yet.

    A malformed file raises ``ParseError`` naming it, and leaves ``state`` unchanged.
    """
    folder = Path(folder)
    scene = folder / SCENE_FILE
    if not scene.exists():
        return False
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
    specs = []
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
    for target in (StudioState(), state):  # a scratch state first: any bad value raises here
        if target is state:
            state.clear()
        try:
            for spec in specs:
                target.add_figure(**spec)
                if target is not state:  # world positions finite (offsets of 1e308 overflow)
                    _check_finite(spec)
            for name, joints, rot, root in poses:
                target.add_named_pose(name, joints, rot, root)
        except Exception as exc:  # a value the state refuses: name the file
            if target is state:
                raise
            raise ParseError(f"invalid value: {exc}", str(scene)) from None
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


class Autosaver:
    """Saves the project at most every ``interval`` seconds while the scene changes, and once
    more on ``stop()``. Listens to the state; the writes happen on its own thread."""

    def __init__(self, state: StudioState, folder, interval: float = 2.0):
        self.state = state
        self.folder = Path(folder)
        self.interval = float(interval)
        self._dirty = threading.Event()
        self._stop = threading.Event()
        self._saved_version = state.version
        self.last_error: Exception | None = None
        self.saves = 0
        self._clips: dict = {}
        self._write_lock = threading.Lock()
        state.add_listener(self._on_change)
        self._thread = threading.Thread(target=self._run, name="manikin-autosave", daemon=True)
        self._thread.start()

    def _on_change(self, changed: set[str]) -> None:
        if changed:
            self._dirty.set()

    def save_now(self) -> Path:
        with self._write_lock:
            version = self.state.version
            path = save_project(self.state, self.folder, self._clips)
            self._saved_version = version
        self.saves += 1
        return path

    def _run(self) -> None:
        while not self._stop.is_set():
            self._dirty.wait(timeout=0.5)
            if self._stop.is_set():
                break
            if not self._dirty.is_set():
                continue
            time.sleep(self.interval)  # gather a burst of edits into one write
            self._dirty.clear()
            if self.state.version != self._saved_version:
                try:
                    self.save_now()
                    self.last_error = None
                except OSError as exc:  # reported in the UI by the app
                    self.last_error = exc

    def stop(self) -> None:
        self._stop.set()
        self._dirty.set()
        self._thread.join(timeout=5)
        if self.state.version != self._saved_version:
            self.save_now()
