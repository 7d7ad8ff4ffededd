"""Undo and redo, per user: each client has its own stack of steps.

A step records, for every figure (and pose-library entry) that one gesture changed, the record
before and after it. A drag is one step from its start to its end (``begin``/``end``); edits
outside a drag merge with the previous step when they have the same label, figure and come
within ``MERGE_SECONDS`` (a slider dragged by its thumb sends many updates). Undo gives back
only what the step changed, field by field and joint by joint, on top of the current figure:
another user's later edits of other joints stay. When something the step changed has been
changed again since (by someone else, or by playback), the undo is refused instead of
overwriting it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..skeleton import Pose

#: edits with the same label and figure within this many seconds are one step
MERGE_SECONDS = 0.6
#: steps kept per user
DEPTH = 100
#: scalar Figure fields an edit may change (``time`` and ``frame`` are where you look, not edits)
_FIELDS = ("keys", "interpolation", "loop", "duration", "placement", "name")


class HistoryConflict(Exception):
    """What a step changed has been changed again since; the message says what."""


@dataclass
class Step:
    label: str
    figures: dict = field(default_factory=dict)  # id -> (before Figure | None, after | None)
    poses: dict = field(default_factory=dict)  # name -> (before entry | None, after | None)
    open: bool = False
    last: float = 0.0

    def record_figure(self, figure_id, before, after) -> None:
        first = self.figures.get(figure_id, (before, None))[0]
        self.figures[figure_id] = (first, after)

    def record_pose(self, name, before, after) -> None:
        first = self.poses.get(name, (before, None))[0]
        self.poses[name] = (first, after)


class History:
    """The undo and redo stacks of one client."""

    def __init__(self):
        self.undo: list[Step] = []
        self.redo: list[Step] = []

    def step_for(self, label: str, key) -> Step:
        """The step a new edit belongs to (an open drag, a quick repeat, or a new one)."""
        now = time.monotonic()
        top = self.undo[-1] if self.undo else None
        if top is not None and (top.open or (
                top.label == label and now - top.last < MERGE_SECONDS
                and key in top.figures | top.poses)):
            top.last = now
            return top
        step = Step(label, last=now)
        self.undo.append(step)
        del self.undo[:-DEPTH]
        self.redo.clear()
        return step

    def begin(self, label: str) -> None:
        self.end()
        self.undo.append(Step(label, open=True, last=time.monotonic()))
        del self.undo[:-DEPTH]
        self.redo.clear()

    def end(self) -> None:
        if self.undo and self.undo[-1].open:
            step = self.undo[-1]
            step.open = False
            if not step.figures and not step.poses:
                self.undo.pop()

    def next_undo(self) -> str | None:
        for step in reversed(self.undo):
            if step.figures or step.poses:
                return step.label
        return None

    def next_redo(self) -> str | None:
        return self.redo[-1].label if self.redo else None


def _same(a, b) -> bool:
    if a is b:
        return True
    if isinstance(a, tuple) or isinstance(b, tuple):  # keys: replaced, never edited in place
        return False
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return a is not None and b is not None and np.array_equal(a, b)
    return a == b


def _joint_rows(fig) -> np.ndarray:
    return np.concatenate([fig.pose.rotations, fig.angles], axis=1)


def unchanged(current, then) -> bool:
    """Whether ``current`` still has every joint and field it had in ``then``."""
    if current is then:
        return True
    if current.skeleton is not then.skeleton:
        return False
    return (np.array_equal(_joint_rows(current), _joint_rows(then))
            and _same(current.pose.root_position, then.pose.root_position)
            and _same(current.pose.translations, then.pose.translations)
            and all(_same(getattr(current, a), getattr(then, a)) for a in _FIELDS))


def revert_figure(current, now, target, what: str):
    """``current`` with every field and joint that differs between ``now`` (what the step left)
    and ``target`` (what it should go back to) set to ``target``'s value. Raises
    ``HistoryConflict`` naming the first one that is no longer ``now``'s."""
    name = current.name
    if current.skeleton is not now.skeleton:
        raise HistoryConflict(f"cannot {what}: {name} was replaced since")
    rows_now, rows_target, rows_cur = _joint_rows(now), _joint_rows(target), _joint_rows(current)
    changed = np.flatnonzero(np.any(rows_now != rows_target, axis=1))
    moved = changed[np.any(rows_cur[changed] != rows_now[changed], axis=1)]
    if len(moved):
        joint = current.skeleton.names[int(moved[0])]
        raise HistoryConflict(f"cannot {what}: {joint} of {name} has been moved since")
    rot = current.pose.rotations.copy()
    angles = current.angles.copy()
    rot[changed] = target.pose.rotations[changed]
    angles[changed] = target.angles[changed]
    root, tr = current.pose.root_position, current.pose.translations
    for attr in ("root_position", "translations"):
        a, b, c = getattr(now.pose, attr), getattr(target.pose, attr), getattr(current.pose, attr)
        if not _same(a, b):
            if not _same(c, a):
                raise HistoryConflict(f"cannot {what}: the position of {name} changed since")
            if attr == "root_position":
                root = b.copy()
            else:
                tr = None if b is None else b.copy()
    changes = {}
    for attr in _FIELDS:
        a, b, c = getattr(now, attr), getattr(target, attr), getattr(current, attr)
        if not _same(a, b):
            if not _same(c, a):
                raise HistoryConflict(f"cannot {what}: the {attr} of {name} changed since")
            changes[attr] = b
    return replace(current, pose=Pose(rot, np.array(root, dtype=float), tr), angles=angles,
                   **changes)
