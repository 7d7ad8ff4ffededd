"""``ClientSession``: the side panel, selection and manipulators of one connected browser.

Above the tabs: undo / redo (naming the step) and the figure and joint pickers; then one tab per
panel module (``tab_builders``). The session combines the panels (one class per tab, each in its
own module) and shows the state after every change (``refresh``).
"""

from __future__ import annotations

import threading

from .. import posing
from ..help import hotkey_text
from ..ikdrag import IK_METHODS, IKDrag
from ..interaction import BallDrag, JointGizmo, JointRings, SelectionMarker
from ..menu import Menu3D
from ..names import joint_option, option_joint
from ..scene import ClientDisplay
from ..state import StudioError, StudioState
from .animate import AnimatePanel
from .base import _NONE
from .figures import FiguresPanel
from .files import FilesPanel
from .ik import IKPanel
from .pose import MODES, PosePanel
from .view import ViewPanel


class ClientSession(PosePanel, IKPanel, AnimatePanel, FiguresPanel, FilesPanel, ViewPanel):
    """Panel, selection and gizmo of one connected browser."""

    modes = MODES
    solvers = IK_METHODS

    def __init__(self, client, state: StudioState, *, save=None, project: str | None = None,
                 workdir=None, import_x: float = 2.4, views=list,
                 display: str = "body"):
        self.client = client
        self.state = state
        self.save = save
        self.workdir = workdir
        self.import_x = import_x
        self.last_export: tuple[str, bytes] | None = None
        self.user = f"user {client.client_id}"
        self.lock = threading.RLock()
        gui = client.gui
        self.degrees = True
        self.limits = True
        self.mode = "rings"
        self.gizmo = JointGizmo(client, state, limits=lambda: self.limits)
        self.rings = JointRings(client, state, limits=lambda: self.limits)
        self.ball = BallDrag(state, limits=lambda: self.limits)
        self.marker = SelectionMarker(client, state)
        self.ik = IKDrag(client, state)
        self.menu = Menu3D(client, self)
        self._dof_handles: list = []
        self._root_handle = None
        self.last_notice: tuple | None = None
        self._shown: tuple | None = None  # (figure id, joint, n_dofs) the sliders are built for

        gui.add_markdown("**manikin studio** — click a joint to select it")
        self._build_history(gui)
        self.figure_dd = gui.add_dropdown("Figure", self._figure_options(), initial_value=_NONE)
        self.joint_dd = gui.add_dropdown("Joint", [_NONE], initial_value=_NONE)
        self.figure_dd.on_update(self._on_figure_picked)
        self.joint_dd.on_update(self._on_joint_picked)
        self.project = project
        self.views = views  # () -> the FigureViews drawn now
        self.view = ClientDisplay(client, display)
        self.tabs = gui.add_tab_group()
        self.tab: dict[str, object] = {}
        for label, build in self.tab_builders():
            self.tab[label] = self.tabs.add_tab(label)
            with self.tab[label]:
                build(gui)

    def tab_builders(self):
        """The panel's tabs in order, ``(label, build(gui))``: each tab's widgets are made by
        its one function, the place where a new panel plugs in (one row of tabs holds six)."""
        return (("Pose", self._build_pose_tab),
                ("Animate", self._build_animate_tab),
                ("Figures", self._build_figures_tab),
                ("Files", self._build_files_tab),
                ("View", self._build_view_tab),
                ("Help", self._build_help_tab))

    def _build_history(self, gui) -> None:
        self.undo_btn = gui.add_button("Nothing to undo", disabled=True, icon="arrow-back-up")
        self.redo_btn = gui.add_button("Nothing to redo", disabled=True,
                                       icon="arrow-forward-up")
        self.undo_btn.on_click(lambda e: self.undo())
        self.redo_btn.on_click(lambda e: self.redo())
        self.commands = {}
        self.hotkeys: list[tuple[str, str]] = []  # (keys, what they do), for the help tab
        for label, key, mod, action in (
                ("Undo", "Z", "cmd/ctrl", self.undo),
                ("Redo", "Z", "cmd/ctrl+shift", self.redo),
                ("Redo (Ctrl+Y)", "Y", "cmd/ctrl", self.redo),
                ("Rings mode", "R", None, lambda: self.set_mode("rings")),
                ("Free rotate mode", "T", None, lambda: self.set_mode("free rotate")),
                ("IK drag mode", "G", None, lambda: self.set_mode("IK drag")),
                ("Frame selected", "F", None, self.frame_selected),
                ("Frame all", "home", None, self.frame_all),
                ("3D menu", "M", None, self.toggle_menu),
                ("Set key", "K", None, self.set_key)):
            handle = gui.add_command(label, hotkey=key, modifier=mod)
            handle.on_trigger(lambda e, action=action: action())
            self.commands[label] = handle
            self.hotkeys.append((hotkey_text(key, mod), label))

    def undo(self):
        """Undo this user's last step; returns its label (``None``: nothing undone)."""
        return self._travel(self.state.undo, "Not undone")

    def redo(self):
        return self._travel(self.state.redo, "Not redone")

    def _travel(self, command, title):
        try:
            label = command(self.client.client_id)
        except StudioError as exc:
            self.notify(title, str(exc), error=True)
            self._refresh_history()
            return None
        self.refresh(rebuild=True)
        return label

    def _refresh_history(self) -> None:
        cid = self.client.client_id
        for btn, label, verb in ((self.undo_btn, self.state.undo_label(cid), "undo"),
                                 (self.redo_btn, self.state.redo_label(cid), "redo")):
            text = f"{verb.capitalize()} {label}" if label else f"Nothing to {verb}"
            if btn.label != text:
                btn.label = text
            if btn.disabled != (label is None):
                btn.disabled = label is None

    def _figure_options(self) -> list[str]:
        return [_NONE] + [f"{f.id}: {f.name}" for f in self.state.figures()]

    def select(self, figure_id: str | None, joint: int | None) -> None:
        self.state.select(self.client.client_id, figure_id, joint)
        self.refresh(rebuild=True)

    def _on_figure_picked(self, event) -> None:
        if event.client is None:
            return
        value = self.figure_dd.value
        if value == _NONE:
            self.select(None, None)
            return
        fid = value.split(":", 1)[0]
        sel = self.state.selection(self.client.client_id)
        if sel is None or sel.figure_id != fid:
            self.select(fid, 0)

    def _on_joint_picked(self, event) -> None:
        if event.client is None:
            return
        sel, fig = self._selected()
        name = option_joint(self.joint_dd.value)
        if fig is None or name not in fig.skeleton:
            return
        self.select(fig.id, fig.skeleton.index(name))

    def refresh(self, rebuild: bool = False, changed: set[str] | None = None) -> None:
        """Show the current selection and values (``rebuild``: recreate the sliders).

        ``changed``: the figures that changed since the last refresh (``None``: any); a client
        whose selection is elsewhere then has nothing to update.
        """
        with self.lock:
            self._refresh_history()
            sel, fig = self._selected()
            opts = self._figure_options()
            if tuple(self.figure_dd.options) != tuple(opts):
                self.figure_dd.options = opts
            elif (changed is not None and not rebuild and fig is not None
                  and fig.id not in changed and self._shown is not None
                  and self._shown[:2] == (fig.id, sel.joint)):
                return
            if fig is None:
                if self._shown is not None or rebuild:
                    self._clear_pose()
                    self.figure_dd.value = _NONE
                    self.joint_dd.options = [_NONE]
                    self._show_clip(None)
                    self._shown = None
                self._refresh_extra(None, None)
                self._follow()
                return
            sk = fig.skeleton
            j = sel.joint
            dofs = posing.joint_dofs(sk, j)
            key = (fig.id, j, len(dofs), self.degrees, self.limits)
            if rebuild or key != self._shown:
                self.figure_dd.value = f"{fig.id}: {fig.name}"
                options = tuple(joint_option(n) for n in sk.names)
                if tuple(self.joint_dd.options) != options:
                    self.joint_dd.options = options
                self.joint_dd.value = options[j]
                self._build_dofs(fig, j, dofs)
                self._shown = key
                self._show_clip(fig)
            self._refresh_pose(fig, j, dofs)
            self._refresh_frame(fig)
            self._refresh_extra(fig, sel)
            self._follow()

    def _refresh_extra(self, fig, sel) -> None:
        self._refresh_library()
        if fig is None:
            return
        self._refresh_ik(fig, sel)
        self.timeline.refresh(fig, sel.joint)
        self._refresh_avatar(fig)

    def close(self) -> None:
        self.menu.close()
        self.ik.remove()
        self.gizmo.remove()
        self.rings.hide()
        self.marker.remove()
        self.state.forget_client(self.client.client_id)
