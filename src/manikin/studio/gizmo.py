"""The base of one client's manipulators (the rotation gizmo, the IK target, the rings, the
selection marker): client-scoped scene handles placed on the client's selection.

``ClientGizmo`` owns what they share: the client and state, one lock, a viser transform control
made once and then only moved (made again when what it is for changes), the undo step a drag
opens and closes, and removing handles of a client that may already be gone.
"""

from __future__ import annotations

import threading

from .state import StudioState


def remove_quietly(*handles) -> None:
    """Remove scene handles (``None`` skipped) of a client that may already be gone."""
    for h in handles:
        if h is not None:
            try:
                h.remove()
            except Exception:  # the client may already be gone
                pass


class ClientGizmo:
    """One client's manipulator. Subclasses define ``follow()`` (show it on the selection) and,
    for a transform control, ``_on_update(event)``."""

    def __init__(self, client, state: StudioState):
        self.client = client
        self.state = state
        self._handle = None  # the transform control (or main handle), made on first use
        self._key = None  # what the handle was made for
        self._target: tuple[str, int] | None = None  # (figure id, joint) it sits on
        self._dragging = False
        self._lock = threading.Lock()

    def _show_controls(self, key, position, wxyz=None, renew: bool = False, **options):
        """Show the client's transform control at ``position`` (and ``wxyz``): made anew (with
        ``options``) when ``key`` changed or ``renew``, else moved. Caller holds the lock."""
        if self._handle is None or renew or key != self._key:
            remove_quietly(self._handle)
            if wxyz is not None:
                options["wxyz"] = wxyz
            self._handle = self.client.scene.add_transform_controls(
                fixed=True, depth_test=False, line_width=3.0, position=position, **options)
            self._handle.on_update(self._on_update)
            self._key = key
        else:
            if wxyz is not None:
                self._handle.wxyz = wxyz
            self._handle.position = position
            if not self._handle.visible:
                self._handle.visible = True

    def _hide_handle(self) -> None:  # caller holds the lock
        if self._handle is not None and self._handle.visible:
            self._handle.visible = False
        self._target = None

    def hide(self) -> None:
        with self._lock:
            self._hide_handle()

    def _drag_started(self, label: str) -> None:
        """A drag began: one undo step for all its edits."""
        self._dragging = True
        self.state.begin_step(self.client.client_id, label)

    def _drag_ended(self) -> None:
        """The drag ended: close its undo step and snap to the pose the server kept."""
        self._dragging = False
        self.state.end_step(self.client.client_id)
        self.follow(force=True)

    def follow(self, force: bool = False) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    async def _on_update(self, event) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def remove(self) -> None:
        with self._lock:
            remove_quietly(self._handle)
            self._handle = None
