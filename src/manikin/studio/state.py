"""The studio's authoritative scene state: figures, their poses and clips, per-client selection.

One ``StudioState`` owns everything a user can change. Every change goes through one of its
commands, which runs under a single lock, replaces the affected immutable ``Figure`` record and
then (outside the lock) tells the listeners which figures changed, so that the renderer, the
panels and the autosaver can follow. The server is the only owner of a pose: commands enforce
the skeleton's joint limits, and the browser is only ever shown the clamped result.

IK drag (``solve_ik``), keyframes (``set_key``, ``set_time``...), the pose library, mirroring and
avatar claims follow the same pattern: a method that computes a new ``Figure`` under the lock and
returns what it did. A figure claimed as a client's avatar refuses commands run on behalf of any
other client (``with state.acting(client_id): ...``).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ManikinError, ShapeError
from ..motion import Motion
from ..skeleton import Pose, Skeleton
from . import posing
from .drawing import Placement, WorldPose
from .history import History, HistoryConflict, revert_figure, unchanged

#: figure colours, in the order figures are added (adult, child, dog, then files)
PALETTE: tuple[tuple[int, int, int], ...] = (
    (66, 133, 244),  # blue
    (234, 134, 40),  # orange
    (60, 160, 60),  # green
    (170, 90, 200),  # purple
    (220, 70, 90),  # red
    (60, 170, 170),  # teal
    (200, 170, 40),  # mustard
    (120, 120, 120),  # grey
)


class StudioError(ManikinError):
    """A studio command that cannot be carried out (unknown figure, bad value...)."""


@dataclass(frozen=True, eq=False)
class Figure:
    """One figure in the scene (immutable; commands replace it).

    id: stable key (``"adult"``, ``"fig3"``...). name: shown in the UI.
    skeleton: the figure, in its own units (a BVH file's centimetres stay centimetres).
    pose: the current pose (local rotations, root position in the figure's units).
    angles: ``(J, 3)`` DOF angles (radians) matching ``pose.rotations``; see ``posing``.
    color: RGB 0-255. placement: ``(3,)`` world offset (metres) added after ``display_scale``.
    display_scale: figure units -> metres for drawing (1 for metric figures).
    display_rotation: wxyz turn applied for drawing (a +Z-up URDF robot is stood up in +Y).
    Drawn world point = placement + display_rotation * (display_scale * figure point): the
    three together are ``drawing`` (a ``drawing.Placement``, the one conversion to use).
    clip: the figure's animation, if any; frame: the clip frame last applied.
    source: how the figure was made (``{"model": "humanoid", ...}`` or ``{"file": path}``).
    keys: the studio's keyframes (``keyframes.Key``, sorted by time); interpolation: their
    ``manikin.animation`` method; loop: whether playback wraps; time: the timeline's current
    time (seconds); duration: the timeline's length (at least the last key's time).
    """

    id: str
    name: str
    skeleton: Skeleton
    pose: Pose
    angles: np.ndarray
    color: tuple[int, int, int]
    placement: np.ndarray = field(default_factory=lambda: np.zeros(3))
    display_scale: float = 1.0
    display_rotation: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    clip: Motion | None = None
    frame: int = 0
    source: dict = field(default_factory=dict)
    keys: tuple = ()
    interpolation: str = "slerp"
    loop: bool = False
    time: float = 0.0
    duration: float = 2.0

    @functools.cached_property
    def drawing(self) -> Placement:
        """Where the figure is drawn: ``placement``, ``display_scale`` and ``display_rotation``
        as one ``drawing.Placement`` (figure units <-> drawn world)."""
        return Placement(self.display_scale, self.display_rotation, self.placement)

    @functools.cached_property
    def world_pose(self) -> WorldPose:
        """The pose in the world, in the figure's units and as drawn (``drawing.WorldPose``).
        A figure never changes (an edit makes a new one), so its FK runs once, on first use,
        and is shared by the render pass and every client."""
        return WorldPose.of(self.skeleton, self.pose, self.drawing)


@dataclass(frozen=True)
class Selection:
    figure_id: str
    joint: int


def _check_pose(skeleton: Skeleton, pose: Pose) -> Pose:
    J = len(skeleton.names)
    rot = np.array(pose.rotations, dtype=np.float64)
    if rot.shape != (J, 4):
        raise ShapeError(f"pose rotations: expected ({J}, 4), got {rot.shape}")
    root = np.array(pose.root_position, dtype=np.float64)
    if root.shape != (3,):
        raise ShapeError(f"pose root_position: expected (3,), got {root.shape}")
    if not (np.all(np.isfinite(rot)) and np.all(np.isfinite(root))):
        raise ShapeError("pose: values must be finite")
    norm = np.linalg.norm(rot, axis=-1, keepdims=True)
    if np.any(np.abs(norm - 1.0) > 1e-9):  # keep exact unit data bit for bit
        if np.any(norm < 1e-9):
            raise ShapeError("pose rotations: zero quaternion")
        rot /= norm
    tr = None
    if pose.translations is not None:
        tr = np.array(pose.translations, dtype=np.float64)
        if tr.shape != (J, 3):
            raise ShapeError(f"pose translations: expected ({J}, 3), got {tr.shape}")
    return Pose(rot, root, tr)


Listener = Callable[[set[str]], None]

#: the client on whose behalf a command runs (``StudioState.acting``); ``None``: the server
_ACTOR: contextvars.ContextVar[int | None] = contextvars.ContextVar("manikin_studio_actor",
                                                                    default=None)

#: figure ids name files in a project folder (``clips/<id>.npz``): keep them plain
_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]{0,63}")


def _angles_after(fig: Figure, rotations: np.ndarray) -> np.ndarray:
    """The figure's DOF angles for new local ``rotations``: only joints whose rotation changed
    are decomposed again (nearest to their previous angles); the others keep theirs."""
    angles = fig.angles.copy()
    old = fig.pose.rotations
    changed = np.flatnonzero(np.any(rotations != old, axis=1))
    if len(changed):
        angles[changed] = posing.angles_from_rotations(fig.skeleton, changed,
                                                       rotations[changed], fig.angles[changed])
    return angles


class StudioState:
    """Figures keyed by id, per-client selection, and commands that change them under one lock.

    Listeners (``add_listener``) are called after each change, outside the lock, with the set of
    figure ids that changed (an empty set for selection-only changes); ``version`` counts changes.
    """

    def __init__(self):
        self.lock = threading.RLock()
        self._figures: dict[str, Figure] = {}
        self._selection: dict[int, Selection] = {}
        self._listeners: list[Listener] = []
        self._next_id = 0
        self.version = 0
        self._poses: dict[str, dict] = {}
        self._claims: dict[str, tuple[int, str]] = {}
        self._clips: dict[str, tuple] = {}
        self._history: dict[int, History] = {}
        self._playing: set[str] = set()  # figures playing (``set_playing``), shared by all
        self._onion: set[str] = set()  # figures drawn with onion skins (``set_onion``)

    # ---- reading ------------------------------------------------------------------------
    def figures(self) -> list[Figure]:
        with self.lock:
            return list(self._figures.values())

    def figure(self, figure_id: str) -> Figure:
        with self.lock:
            try:
                return self._figures[figure_id]
            except KeyError:
                raise StudioError(f"unknown figure {figure_id!r}; figures: "
                                  f"{', '.join(self._figures) or '(none)'}") from None

    def __len__(self) -> int:
        return len(self._figures)

    def selection(self, client_id: int) -> Selection | None:
        with self.lock:
            sel = self._selection.get(client_id)
            if sel is not None and sel.figure_id not in self._figures:
                return None
            return sel

    # ---- listeners ----------------------------------------------------------------------
    def add_listener(self, listener: Listener) -> None:
        self._listeners.append(listener)

    def _notify(self, changed: set[str]) -> None:
        for listener in list(self._listeners):
            listener(changed)

    def _commit(self, fig: Figure, label: str | None = None) -> None:  # caller holds the lock
        """Store ``fig``; ``label``: the undo step's name (``None``: not an undoable edit, e.g.
        moving the time or a clip frame)."""
        self.check_edit(fig.id)
        before = self._figures.get(fig.id)
        self._figures[fig.id] = fig
        self.version += 1
        self._record(fig.id, before, fig, label)

    # ---- undo / redo (``history``): one stack per client ----------------------------------
    def _record(self, figure_id: str, before, after, label: str | None, pose: bool = False):
        actor = _ACTOR.get()
        if actor is None or label is None:
            return
        h = self._history.setdefault(actor, History())
        step = h.step_for(label, figure_id)
        (step.record_pose if pose else step.record_figure)(figure_id, before, after)

    def begin_step(self, client_id: int, label: str) -> None:
        """Open one undo step for a drag: every edit of this client until ``end_step``."""
        with self.lock:
            self._history.setdefault(client_id, History()).begin(label)

    def end_step(self, client_id: int) -> None:
        with self.lock:
            h = self._history.get(client_id)
            if h is not None:
                h.end()

    def undo_label(self, client_id: int) -> str | None:
        """What ``undo(client_id)`` would undo (``None``: nothing)."""
        with self.lock:
            h = self._history.get(client_id)
            return None if h is None else h.next_undo()

    def redo_label(self, client_id: int) -> str | None:
        with self.lock:
            h = self._history.get(client_id)
            return None if h is None else h.next_redo()

    def undo(self, client_id: int) -> str:
        """Undo this client's last step (only what it changed); returns its label. Raises
        ``StudioError`` when there is nothing to undo or it was changed again since."""
        return self._travel(client_id, redo=False)

    def redo(self, client_id: int) -> str:
        return self._travel(client_id, redo=True)

    def _travel(self, client_id: int, redo: bool) -> str:
        verb = "redo" if redo else "undo"
        with self.lock, self.acting(client_id):
            h = self._history.setdefault(client_id, History())
            h.end()
            src, dst = (h.redo, h.undo) if redo else (h.undo, h.redo)
            while src and not (src[-1].figures or src[-1].poses):
                src.pop()
            if not src:
                raise StudioError(f"nothing to {verb}")
            step = src[-1]
            what = f"{verb} {step.label!r}"
            new: dict[str, Figure | None] = {}
            try:
                for fid, (before, after) in step.figures.items():
                    now, target = (before, after) if redo else (after, before)
                    cur = self._figures.get(fid)
                    if cur is None and now is None:
                        new[fid] = target
                    elif cur is None:
                        raise HistoryConflict(f"cannot {what}: {now.name} was removed since")
                    elif target is None or now is None:
                        if now is None or not unchanged(cur, now):
                            raise HistoryConflict(f"cannot {what}: {cur.name} was changed "
                                                  f"since")
                        new[fid] = target
                    else:
                        new[fid] = revert_figure(cur, now, target, what)
                    self.check_edit(fid)
                for name, (before, after) in step.poses.items():
                    now = before if redo else after
                    cur = self._poses.get(name)
                    if cur is not now:
                        raise HistoryConflict(f"cannot {what}: pose {name!r} changed since")
            except HistoryConflict as exc:
                raise StudioError(str(exc)) from None
            for fid, fig in new.items():
                if fig is None:
                    self._figures.pop(fid, None)
                    self._claims.pop(fid, None)
                    self._selection = {c: s for c, s in self._selection.items()
                                       if s.figure_id != fid}
                else:
                    self._figures[fid] = fig
            for name, (before, after) in step.poses.items():
                target = after if redo else before
                if target is None:
                    self._poses.pop(name, None)
                else:
                    self._poses[name] = target
            dst.append(src.pop())
            self.version += 1
        self._notify(set(new) | ({""} if step.poses else set()))
        return step.label

    # ---- avatars: who may edit a figure -------------------------------------------------
    @contextlib.contextmanager
    def acting(self, client_id: int | None):
        """Run the commands inside on behalf of ``client_id`` (a figure claimed as someone
        else's avatar then refuses them)."""
        token = _ACTOR.set(client_id)
        try:
            yield
        finally:
            _ACTOR.reset(token)

    def check_edit(self, figure_id: str) -> None:
        """Raise ``StudioError`` if the acting client may not edit this figure."""
        actor = _ACTOR.get()
        claim = self._claims.get(figure_id)
        if actor is not None and claim is not None and claim[0] != actor:
            raise StudioError(f"figure {figure_id!r} is {claim[1]}'s avatar: only they can "
                              f"move it")

    def claim(self, figure_id: str, client_id: int, user: str) -> None:
        """Make a figure ``client_id``'s avatar (refused if someone else holds it)."""
        with self.lock:
            self.figure(figure_id)
            claim = self._claims.get(figure_id)
            if claim is not None and claim[0] != client_id and claim != (-1, str(user)):
                raise StudioError(f"figure {figure_id!r} is already {claim[1]}'s avatar")
            self._claims[figure_id] = (int(client_id), str(user))
            self.version += 1
        self._notify({figure_id})

    def release(self, figure_id: str, client_id: int | None = None) -> None:
        """Give up an avatar (``client_id=None``: the server releases any claim)."""
        with self.lock:
            claim = self._claims.get(figure_id)
            if claim is None:
                return
            if client_id is not None and claim[0] != client_id:
                raise StudioError(f"figure {figure_id!r} is {claim[1]}'s avatar, not yours")
            del self._claims[figure_id]
            self.version += 1
        self._notify({figure_id})

    def claims(self) -> dict[str, str]:
        """``{figure id: user name}`` of every avatar claim (what a project saves)."""
        with self.lock:
            return {fid: c[1] for fid, c in self._claims.items()}

    def restore_claim(self, figure_id: str, user: str) -> None:
        """A saved claim (a project being loaded): held by no client until one that uses the
        same name claims the figure again; meanwhile nobody else can move it."""
        with self.lock:
            self.figure(figure_id)
            self._claims[figure_id] = (-1, str(user))

    def owner(self, figure_id: str) -> tuple[int, str] | None:
        """``(client id, user name)`` of the figure's avatar claim, or ``None``."""
        with self.lock:
            return self._claims.get(figure_id)

    # ---- figures ------------------------------------------------------------------------
    def add_figure(self, skeleton: Skeleton, *, name: str = "", pose: Pose | None = None,
                   clip: Motion | None = None, figure_id: str | None = None,
                   color: tuple[int, int, int] | None = None, placement=(0.0, 0.0, 0.0),
                   display_scale: float = 1.0, display_rotation=(1.0, 0.0, 0.0, 0.0),
                   source: dict | None = None,
                   angles=None, frame: int = 0, keys=(), interpolation: str = "slerp",
                   loop: bool = False, time: float = 0.0, duration: float = 2.0) -> Figure:
        """Add a figure (its clip's frame 0, else its rest pose, unless ``pose`` is given)."""
        if clip is not None and clip.skeleton is not skeleton:
            skeleton = clip.skeleton
        if pose is None:
            pose = clip.pose(frame) if clip is not None else skeleton.rest_pose()
        pose = _check_pose(skeleton, pose)
        if angles is None:
            angles = posing.all_angles(skeleton, pose.rotations)
        angles = np.array(angles, dtype=np.float64).reshape(len(skeleton.names), 3)
        with self.lock:
            if figure_id is None:
                while f"fig{self._next_id}" in self._figures:
                    self._next_id += 1
                figure_id = f"fig{self._next_id}"
                self._next_id += 1
            if not isinstance(figure_id, str) or not _ID.fullmatch(figure_id):
                raise StudioError(f"figure id {figure_id!r}: use 1-64 letters, digits, '_' or "
                                  f"'-' (not starting with '-')")
            if figure_id in self._figures:
                raise StudioError(f"a figure with id {figure_id!r} already exists")
            if color is None:
                color = PALETTE[len(self._figures) % len(PALETTE)]
            fig = Figure(figure_id, name or skeleton.name or figure_id, skeleton, pose, angles,
                         tuple(int(c) for c in color), np.array(placement, dtype=np.float64),
                         float(display_scale), np.array(display_rotation, dtype=np.float64),
                         clip, int(frame), dict(source or {}), tuple(keys), str(interpolation),
                         bool(loop), float(time),
                         max([float(duration)] + [float(k.time) for k in keys]))
            self._commit(fig, f"add {fig.name}")
        self._notify({figure_id})
        return fig

    def remove_figure(self, figure_id: str) -> None:
        with self.lock:
            fig = self.figure(figure_id)
            self.check_edit(figure_id)
            del self._figures[figure_id]
            self._record(figure_id, fig, None, f"remove {fig.name}")
            self._claims.pop(figure_id, None)
            self._selection = {c: s for c, s in self._selection.items()
                               if s.figure_id != figure_id}
            self.version += 1
        self._notify({figure_id})

    def clear(self) -> None:
        with self.lock:
            ids = set(self._figures)
            self._figures.clear()
            self._selection.clear()
            self._claims.clear()
            self._clips.clear()
            self._poses.clear()
            self.version += 1
        self._notify(ids)

    # ---- selection ----------------------------------------------------------------------
    def select(self, client_id: int, figure_id: str | None, joint: int | str | None = None):
        """Select joint ``joint`` (index or name) of a figure for one client (None: deselect)."""
        with self.lock:
            if figure_id is None:
                self._selection.pop(client_id, None)
                sel = None
            else:
                fig = self.figure(figure_id)
                j = fig.skeleton.index(joint) if isinstance(joint, str) else int(joint or 0)
                if not 0 <= j < len(fig.skeleton.names):
                    raise StudioError(f"figure {figure_id!r} has no joint index {j}")
                sel = Selection(figure_id, j)
                self._selection[client_id] = sel
        self._notify(set())
        return sel

    def forget_client(self, client_id: int) -> None:
        with self.lock:
            self._selection.pop(client_id, None)
            released = {f for f, c in self._claims.items() if c[0] == client_id}
            for f in released:
                del self._claims[f]
        if released:
            self._notify(released)

    # ---- posing commands ----------------------------------------------------------------
    def _joint(self, fig: Figure, joint: int | str) -> int:
        return fig.skeleton.index(joint) if isinstance(joint, str) else int(joint)

    def _with_joint(self, fig: Figure, j: int, angles, limits: bool = True) -> Figure:
        sk = fig.skeleton
        if limits:
            angles = posing.clamp_angles(sk, j, angles)
            angles = self._project(sk, j, fig.pose.rotations, angles)
        rot = fig.pose.rotations.copy()
        rot[j] = posing.rotation_from_angles(sk, j, angles)
        all_angles = fig.angles.copy()
        all_angles[j] = angles
        return replace(fig, pose=Pose(rot, fig.pose.root_position.copy(),
                                      fig.pose.translations), angles=all_angles)

    @staticmethod
    def _project(sk: Skeleton, j: int, rotations: np.ndarray, angles) -> np.ndarray:
        """The angles after ``manikin.constraints.project_rotations`` (cone, twist, box)."""
        from ..constraints import project_rotations

        rot = rotations.copy()
        rot[j] = posing.rotation_from_angles(sk, j, angles)
        projected = np.asarray(project_rotations(sk, rot)[0])[j]
        if abs(float(np.dot(projected, rot[j]))) > 1.0 - 1e-12:
            return angles  # already inside: keep the exact values
        return posing.angles_from_rotations(sk, [j], projected, angles)[0]

    def set_dof(self, figure_id: str, joint: int | str, dof: int, value: float, *,
                limits: bool = True) -> float:
        """Set one DOF angle (radians) of a joint; returns the value after the limits
        (``limits=False`` leaves the value as given)."""
        value = float(value)
        if not np.isfinite(value):
            raise StudioError(f"DOF value must be finite, got {value}")
        with self.lock:
            fig = self.figure(figure_id)
            j = self._joint(fig, joint)
            n = int(fig.skeleton.n_axes[j])
            if not 0 <= dof < n or fig.skeleton.kinds[j] == "prismatic":
                raise StudioError(f"joint {fig.skeleton.names[j]!r} has no rotational DOF {dof}")
            angles = fig.angles[j].copy()
            angles[dof] = value
            fig = self._with_joint(fig, j, angles, limits)
            self._commit(fig, f"turn {fig.skeleton.names[j]} of {fig.name}")
            out = float(fig.angles[j, dof])
        self._notify({figure_id})
        return out

    def set_joint_angles(self, figure_id: str, joint: int | str, angles, *,
                         limits: bool = True) -> np.ndarray:
        """Set all DOF angles ``(n,)`` of a joint; returns them after the limits."""
        with self.lock:
            fig = self.figure(figure_id)
            j = self._joint(fig, joint)
            a = np.zeros(3)
            v = np.asarray(angles, dtype=np.float64).reshape(-1)
            a[:v.size] = v[:3]
            fig = self._with_joint(fig, j, a, limits)
            self._commit(fig, f"turn {fig.skeleton.names[j]} of {fig.name}")
            out = fig.angles[j].copy()
        self._notify({figure_id})
        return out

    def set_joint_rotation(self, figure_id: str, joint: int | str, rotation, *,
                           limits: bool = True) -> np.ndarray:
        """Set a joint's local wxyz rotation (e.g. from the gizmo), projected onto its DOF and
        limits; returns the local rotation actually applied."""
        q = np.asarray(rotation, dtype=np.float64)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-9:
            raise StudioError(f"rotation: expected a finite non-zero wxyz quaternion, got {q}")
        with self.lock:
            fig = self.figure(figure_id)
            j = self._joint(fig, joint)
            angles = posing.angles_toward(fig.skeleton, j, q / np.linalg.norm(q),
                                          fig.angles[j], limits)
            fig = self._with_joint(fig, j, angles, limits)
            self._commit(fig, f"turn {fig.skeleton.names[j]} of {fig.name}")
            out = fig.pose.rotations[j].copy()
        self._notify({figure_id})
        return out

    def set_root_position(self, figure_id: str, position) -> None:
        p = np.asarray(position, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise StudioError(f"root position: expected 3 finite numbers, got {position!r}")
        with self.lock:
            fig = self.figure(figure_id)
            pose = Pose(fig.pose.rotations.copy(), p.copy(), fig.pose.translations)
            self._commit(replace(fig, pose=pose), f"move {fig.name}")
        self._notify({figure_id})

    def set_pose(self, figure_id: str, pose: Pose) -> None:
        """Replace a figure's whole pose (as given: a clip frame or a solver's result)."""
        with self.lock:
            fig = self.figure(figure_id)
            pose = _check_pose(fig.skeleton, pose)
            angles = _angles_after(fig, pose.rotations)
            self._commit(replace(fig, pose=pose, angles=angles), f"pose {fig.name}")
        self._notify({figure_id})

    def set_frame(self, figure_id: str, frame: int) -> int:
        """Show frame ``frame`` of the figure's clip (wrapped into range); returns it."""
        with self.lock:
            fig = self.figure(figure_id)
            if fig.clip is None:
                raise StudioError(f"figure {fig.name!r} has no clip")
            frame = int(frame) % fig.clip.n_frames
            pose = fig.clip.pose(frame)
            angles = _angles_after(fig, pose.rotations)
            self._commit(replace(fig, pose=pose, angles=angles, frame=frame))
        self._notify({figure_id})
        return frame

    def reset_pose(self, figure_id: str) -> None:
        """Back to the rest pose (the root stays where it is)."""
        with self.lock:
            fig = self.figure(figure_id)
            rest = fig.skeleton.rest_pose()
            pose = Pose(rest.rotations, fig.pose.root_position.copy(), None)
            angles = np.zeros((len(fig.skeleton.names), 3))
            self._commit(replace(fig, pose=pose, angles=angles), f"reset {fig.name}")
        self._notify({figure_id})

    # ---- inverse kinematics ---------------------------------------------------------------
    def solve_ik(self, figure_id: str, targets: dict, *, method: str = "dls",
                 tolerance: float = 1e-3, sensitivity: float | None = None,
                 base: str | None = None, max_iterations: int | None = None):
        """Move the figure so that its effectors reach ``targets`` (``{joint or end site:
        position (3,)}`` in the figure's units; more entries pin other effectors where they
        are), by ``manikin.solve_ik`` from the current pose; the solver keeps every joint in
        its limits. Stores the solved pose and returns the ``IKResult``."""
        from ..ik.solve import solve_ik
        from ..ik.targets import Target

        with self.lock:
            fig = self.figure(figure_id)
            self.check_edit(figure_id)
            tg = {name: Target(position=np.asarray(p, dtype=np.float64))
                  for name, p in targets.items()}
            result = solve_ik(fig.skeleton, fig.pose, tg, method=method, tolerance=tolerance,
                              sensitivity=sensitivity, base=base, max_iterations=max_iterations,
                              )
            pose = _check_pose(fig.skeleton, result.pose)
            angles = _angles_after(fig, pose.rotations)
            self._commit(replace(fig, pose=pose, angles=angles),
                         f"IK drag {next(iter(targets), '')} of {fig.name}")
        self._notify({figure_id})
        return result

    # ---- keyframes ------------------------------------------------------------------------
    def keyed_clip(self, figure_id: str):
        """The ``manikin.animation.Clip`` through the figure's keys (cached), or ``None``."""
        from .keyframes import build_clip

        with self.lock:
            fig = self.figure(figure_id)
            if not fig.keys:
                return None
            sig = (fig.keys, fig.interpolation, fig.loop, fig.duration)
            cached = self._clips.get(figure_id)
            if cached is not None and cached[0] is fig.keys and cached[1:4] == sig[1:]:
                return cached[4]
            try:
                clip = build_clip(fig.skeleton, fig.keys, fig.interpolation, fig.loop,
                                  fig.duration, name=fig.name or fig.id)
            except ManikinError as exc:
                raise StudioError(f"figure {fig.name!r}: {exc}") from None
            self._clips[figure_id] = (*sig, clip)
            return clip

    def _keys_changed(self, fig: Figure, keys, **changes) -> Figure:
        keys = tuple(sorted(keys, key=lambda k: k.time))
        duration = max([fig.duration] + [k.time for k in keys])
        return replace(fig, keys=keys, duration=duration, **changes)

    def set_key(self, figure_id: str, time: float | None = None) -> float:
        """Key the figure's current pose at ``time`` (default: the timeline's time), replacing
        a key already there; returns the key's time."""
        from .keyframes import KEY_EPS, Key

        with self.lock:
            fig = self.figure(figure_id)
            t = fig.time if time is None else float(time)
            if not np.isfinite(t) or t < 0:
                raise StudioError(f"key time must be a finite number >= 0, got {time!r}")
            key = Key(t, fig.pose.rotations.copy(), fig.pose.root_position.copy())
            keys = [k for k in fig.keys if abs(k.time - t) > KEY_EPS] + [key]
            self._commit(self._keys_changed(fig, keys, time=t),
                         f"set key at {t:.2f} s on {fig.name}")
        self._notify({figure_id})
        return t

    def delete_key(self, figure_id: str, time: float | None = None,
                   within: float = 0.5 / 30) -> float:
        """Delete the key nearest ``time`` (default: the timeline's time) if it lies within
        ``within`` seconds; returns its time."""
        with self.lock:
            fig = self.figure(figure_id)
            t = fig.time if time is None else float(time)
            if not fig.keys:
                raise StudioError(f"figure {fig.name!r} has no keys")
            nearest = min(fig.keys, key=lambda k: abs(k.time - t))
            if abs(nearest.time - t) > within:
                raise StudioError(f"no key at {t:.3f} s (keys at "
                                  f"{', '.join(f'{k.time:.3f}' for k in fig.keys)} s)")
            keys = [k for k in fig.keys if k is not nearest]
            self._commit(replace(fig, keys=tuple(keys)),
                         f"delete key at {nearest.time:.2f} s on {fig.name}")
        self._notify({figure_id})
        return nearest.time

    def set_interpolation(self, figure_id: str, method: str) -> None:
        from .keyframes import check_method

        try:
            check_method(method)
        except ManikinError as exc:
            raise StudioError(str(exc)) from None
        with self.lock:
            fig = self.figure(figure_id)
            self._commit(replace(fig, interpolation=method),
                         f"interpolation {method} of {fig.name}")
        self._notify({figure_id})

    def set_loop(self, figure_id: str, loop: bool) -> None:
        with self.lock:
            fig = self.figure(figure_id)
            self._commit(replace(fig, loop=bool(loop)), f"loop of {fig.name}")
        self._notify({figure_id})

    def set_duration(self, figure_id: str, duration: float) -> float:
        """The timeline's length (never shorter than the last key); returns it."""
        d = float(duration)
        if not np.isfinite(d) or d <= 0:
            raise StudioError(f"duration must be a finite number > 0, got {duration!r}")
        with self.lock:
            fig = self.figure(figure_id)
            d = max([d] + [k.time for k in fig.keys])
            self._commit(replace(fig, duration=d), f"length {d:.2f} s")
        self._notify({figure_id})
        return d

    def set_time(self, figure_id: str, time: float) -> float:
        """Move the figure's timeline to ``time`` (clamped to [0, duration], wrapped when the
        clip loops); with keys, the figure takes the clip's pose there (``Clip.sample``).
        Returns the time."""
        t = float(time)
        if not np.isfinite(t):
            raise StudioError(f"time must be finite, got {time!r}")
        with self.lock:
            fig = self.figure(figure_id)
            if fig.loop and t > fig.duration:
                t = t % fig.duration
            t = min(max(t, 0.0), fig.duration)
            clip = self.keyed_clip(figure_id)
            if clip is None:
                self._commit(replace(fig, time=t))
            else:
                sampled = clip.sample(t, fig.skeleton)
                pose = Pose(np.array(sampled.rotations, dtype=np.float64),
                            np.array(sampled.root_position, dtype=np.float64),
                            fig.pose.translations)
                pose = _check_pose(fig.skeleton, pose)
                angles = _angles_after(fig, pose.rotations)
                self._commit(replace(fig, pose=pose, angles=angles, time=t))
        self._notify({figure_id})
        return t

    def move_key(self, figure_id: str, time: float, new_time: float,
                 within: float = 0.5 / 30) -> float:
        """Move the key nearest ``time`` (within ``within`` s) to ``new_time`` (one undo step;
        refused onto another key); returns the new time."""
        from .keyframes import KEY_EPS

        t = float(new_time)
        if not np.isfinite(t) or t < 0:
            raise StudioError(f"key time must be a finite number >= 0, got {new_time!r}")
        with self.lock:
            fig = self.figure(figure_id)
            if not fig.keys:
                raise StudioError(f"figure {fig.name!r} has no keys")
            key = min(fig.keys, key=lambda k: abs(k.time - float(time)))
            if abs(key.time - float(time)) > within:
                raise StudioError(f"no key at {float(time):.3f} s (keys at "
                                  f"{', '.join(f'{k.time:.3f}' for k in fig.keys)} s)")
            if any(k is not key and abs(k.time - t) <= KEY_EPS for k in fig.keys):
                raise StudioError(f"a key is already at {t:.3f} s on {fig.name}")
            moved = replace(key, time=t)
            keys = [moved if k is key else k for k in fig.keys]
            self._commit(self._keys_changed(fig, keys),
                         f"move key {key.time:.2f} -> {t:.2f} s on {fig.name}")
        self._notify({figure_id})
        return t

    # ---- playback and onion skins: per figure, shared by every user, not undoable edits ----
    def set_playing(self, figure_id: str, playing: bool) -> None:
        """Start or stop the figure's own playback (its keys, else its loaded clip)."""
        with self.lock:
            fig = self.figure(figure_id)
            self.check_edit(figure_id)
            if playing:
                if not fig.keys and fig.clip is None:
                    raise StudioError(f"figure {fig.name!r} has no keys or clip to play")
                self._playing.add(figure_id)
            else:
                self._playing.discard(figure_id)
            self.version += 1
        self._notify({figure_id})

    def playing(self) -> set[str]:
        """The figures playing now."""
        with self.lock:
            self._playing &= set(self._figures)
            return set(self._playing)

    def set_onion(self, figure_id: str, on: bool) -> None:
        """Draw (or stop drawing) ghosts of the figure at its neighbouring keys."""
        with self.lock:
            self.figure(figure_id)
            (self._onion.add if on else self._onion.discard)(figure_id)
            self.version += 1
        self._notify({figure_id})

    def onion(self, figure_id: str) -> bool:
        with self.lock:
            return figure_id in self._onion and figure_id in self._figures

    def clear_keys(self, figure_id: str) -> None:
        with self.lock:
            fig = self.figure(figure_id)
            self._commit(replace(fig, keys=()), f"clear keys of {fig.name}")
        self._notify({figure_id})

    # ---- pose library, mirror -------------------------------------------------------------
    def mirror(self, figure_id: str) -> None:
        """Mirror the figure's pose left <-> right (``keyframes.mirror_pose``), within limits."""
        from ..constraints import project_rotations
        from .keyframes import mirror_pose

        with self.lock:
            fig = self.figure(figure_id)
            pose = mirror_pose(fig.skeleton, fig.pose)
            rot = np.asarray(project_rotations(fig.skeleton, pose.rotations)[0], dtype=float)
            pose = _check_pose(fig.skeleton, Pose(rot, pose.root_position, pose.translations))
            angles = _angles_after(fig, pose.rotations)
            self._commit(replace(fig, pose=pose, angles=angles), f"mirror {fig.name}")
        self._notify({figure_id})

    def pose_names(self) -> list[str]:
        with self.lock:
            return sorted(self._poses)

    def named_pose(self, name: str) -> dict:
        with self.lock:
            try:
                return self._poses[name]
            except KeyError:
                raise StudioError(f"no pose named {name!r}; poses: "
                                  f"{', '.join(sorted(self._poses)) or '(none)'}") from None

    def save_named_pose(self, name: str, figure_id: str) -> None:
        """Store the figure's current pose in the pose library under ``name``."""
        name = str(name).strip()
        if not name or len(name) > 64:
            raise StudioError("pose name: use 1-64 characters")
        with self.lock:
            fig = self.figure(figure_id)
            before = self._poses.get(name)
            self._poses[name] = {"joints": list(fig.skeleton.names),
                                 "rotations": fig.pose.rotations.copy(),
                                 "root_position": fig.pose.root_position.copy()}
            self._record(name, before, self._poses[name], f"save pose {name}", pose=True)
            self.version += 1
        self._notify({""})

    def delete_named_pose(self, name: str) -> None:
        with self.lock:
            before = self.named_pose(name)
            del self._poses[name]
            self._record(name, before, None, f"delete pose {name}", pose=True)
            self.version += 1
        self._notify({""})

    def add_named_pose(self, name: str, joints, rotations, root_position) -> None:
        """Put a pose into the library as data (a project being loaded)."""
        rot = np.array(rotations, dtype=np.float64)
        joints = [str(j) for j in joints]
        if rot.shape != (len(joints), 4):
            raise ShapeError(f"pose {name!r} rotations: expected ({len(joints)}, 4), "
                             f"got {rot.shape}")
        with self.lock:
            self._poses[str(name)] = {"joints": joints, "rotations": rot,
                                      "root_position": np.array(root_position, dtype=float)}

    def apply_named_pose(self, name: str, figure_id: str) -> int:
        """Give the figure the library pose ``name``: every joint of the same name takes its
        rotation (others keep theirs; the figure stays where it is). Returns how many joints
        matched."""
        with self.lock:
            entry = self.named_pose(name)
            fig = self.figure(figure_id)
            rot = fig.pose.rotations.copy()
            n = 0
            for j, joint in enumerate(entry["joints"]):
                if joint in fig.skeleton:
                    rot[fig.skeleton.index(joint)] = entry["rotations"][j]
                    n += 1
            if n == 0:
                raise StudioError(f"pose {name!r} shares no joint with figure {fig.name!r}")
            pose = _check_pose(fig.skeleton, Pose(rot, fig.pose.root_position.copy(),
                                                  fig.pose.translations))
            angles = _angles_after(fig, pose.rotations)
            self._commit(replace(fig, pose=pose, angles=angles), f"apply pose {name} to {fig.name}")
        self._notify({figure_id})
        return n
