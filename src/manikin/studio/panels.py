"""The side panel of one client (built with ``client.gui``, so every user has their own).

Above the tabs: undo / redo (naming the step) and the figure and joint pickers. Then one tab
per task, each built by one method (``tab_builders``): *Pose* (mode, the selected joint's name,
kind and one slider per DOF, reset, IK drag settings: method, precision, sensitivity, base,
pins, the last solve), *Animate* (the timeline: keys, interpolation, play, loop, scrub; a loaded
clip's frame), *Figures* (pose library, avatar claims), *Files* (export / import, retarget onto a
figure, project save), *View* (framing, display, units, limits, the 3D menu) and *Help*
(``help.py``). The 3D menu (``menu.py``) offers the mode, solver and actions again in 3D.

Every widget only sends commands to the ``StudioState``; what it shows comes back from the state
(``refresh``), so the sliders always show the values the server kept after the limits.
"""

from __future__ import annotations

import math
import threading

import numpy as np

from . import posing
from .help import hotkey_text
from .ikdrag import IK_METHODS, PRECISIONS, IKDrag
from .interaction import BallDrag, JointGizmo, JointRings, SelectionMarker
from .menu import Menu3D
from .names import friendly_name, joint_option, option_joint
from .scene import DISPLAYS, ClientDisplay
from .state import StudioError, StudioState

_NONE = "(none)"
_WHOLE_BODY = "(whole body)"
MODES = ("rings", "free rotate", "IK drag")
#: what each mode does, shown under the mode picker
MODE_HELP = {
    "rings": "one ring per DOF, coloured X red, Y green, Z blue; drag a ring to turn that DOF "
             "within its limits",
    "free rotate": "turn the selected joint with the gizmo, or drag any joint: its parent "
                   "turns freely",
    "IK drag": "drag the arrows on the selected joint (the effector): the chain follows, "
               "solved on the server; pinned joints stay put",
}


def _fmt(value: float, degrees: bool) -> float:
    return round(math.degrees(value), 4) if degrees else round(value, 6)


def _readout(value: float, degrees: bool) -> str:
    """An angle for reading: one decimal in degrees, three in radians (always the same)."""
    return f"{math.degrees(value):.1f}" if degrees else f"{value:.3f}"


class ClientSession:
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

    # ---- the tabs -------
    def _build_pose_tab(self, gui) -> None:
        """Mode, the selected joint, its DOF sliders, reset, and the IK drag settings."""
        self.mode_dd = gui.add_dropdown("Mode", MODES, initial_value=self.mode)
        self.mode_dd.on_update(self._on_mode)
        self.mode_help = gui.add_markdown(f"*{MODE_HELP[self.mode]}*")
        self.info = gui.add_markdown("No joint selected.")
        self.dof_folder = gui.add_folder("Degrees of freedom")
        self.reset_btn = gui.add_button("Reset figure to rest pose")
        self.reset_btn.on_click(self._on_reset)
        self._build_ik_panel(gui)

    def _build_animate_tab(self, gui) -> None:
        """The timeline of keys and a loaded clip's frames (``timeline.TimelinePanel``)."""
        from .timeline import TimelinePanel

        self.timeline = TimelinePanel(self, gui)
        self.clip_folder = gui.add_folder("Clip")
        with self.clip_folder:
            self.frame_slider = gui.add_slider("Frame", 0, 1, 1, 0)  # played from the timeline
        self.frame_slider.on_update(self._on_frame)
        self.clip_folder.visible = False

    def _build_figures_tab(self, gui) -> None:
        """The pose library and avatar claims."""
        self._build_library(gui)
        self._build_avatar(gui)

    def _build_files_tab(self, gui) -> None:
        """Export, import, and the project."""
        self._build_exchange(gui)
        self.status = gui.add_markdown(f"Project: `{self.project}`" if self.project else
                                       "No project folder (start with --project DIR to save).")
        self.save_btn = None
        if self.save is not None:
            self.save_btn = gui.add_button("Save project")
            self.save_btn.on_click(self._on_save)

    def _build_view_tab(self, gui) -> None:
        """Framing, how figures are drawn, units, limits and the 3D menu."""
        self.frame_sel_btn = gui.add_button("Frame selected (F)", icon="focus-centered")
        self.frame_all_btn = gui.add_button("Frame all (Home)", icon="maximize")
        self.frame_sel_btn.on_click(lambda e: self.frame_selected())
        self.frame_all_btn.on_click(lambda e: self.frame_all())
        self.display_dd = gui.add_dropdown("Display", DISPLAYS,
                                           initial_value=self.view.display)
        self.display_dd.on_update(lambda e: self.set_display(self.display_dd.value))
        self.units_dd = gui.add_dropdown("Units", ("degrees", "radians"),
                                         initial_value="degrees")
        self.limits_cb = gui.add_checkbox("Joint limits", initial_value=True)
        self.units_dd.on_update(self._on_units)
        self.limits_cb.on_update(self._on_limits)
        self._build_menu_controls(gui)

    def _build_help_tab(self, gui) -> None:
        from .help import help_markdown

        self.help_md = gui.add_markdown(help_markdown(MODE_HELP, self.hotkeys))

    # ---- undo / redo, framing, hotkeys -------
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

    def frame_all(self) -> None:
        from .camera import frame_client, scene_points

        frame_client(self.client, scene_points(self.state.figures()))

    def frame_selected(self) -> None:
        """Frame the selected figure (everything when nothing is selected)."""
        from .camera import frame_client, scene_points

        sel, fig = self._selected()
        if fig is None:
            self.frame_all()
        else:
            frame_client(self.client, scene_points([fig]))

    def camera_moved(self) -> None:
        """Keep the rings one size on screen as the camera moves (the gizmos are fixed-size
        by themselves)."""
        if self.mode == "rings" and self.rings.handles:
            self.rings.follow()

    def set_display(self, display: str) -> None:
        """Draw the figures as ``"body"``, ``"skeleton"`` or ``"both"``, in this browser only."""
        self.view.apply(self.views(), display)
        if self.display_dd.value != display:
            self.display_dd.value = display

    # ---- helpers -------
    def _figure_options(self) -> list[str]:
        return [_NONE] + [f"{f.id}: {f.name}" for f in self.state.figures()]

    def _selected(self):
        sel = self.state.selection(self.client.client_id)
        if sel is None:
            return None, None
        try:
            return sel, self.state.figure(sel.figure_id)
        except StudioError:
            return None, None

    # ---- commands from the widgets -------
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

    def _on_mode(self, event) -> None:
        self.set_mode(self.mode_dd.value)

    def set_mode(self, mode: str) -> None:
        if mode not in MODES:
            raise StudioError(f"unknown mode {mode!r}; modes: {', '.join(MODES)}")
        self.mode = mode
        if self.mode_dd.value != mode:
            self.mode_dd.value = mode
        self.mode_help.content = f"*{MODE_HELP[mode]}*"
        self.ik_folder.visible = mode == "IK drag"
        self.menu.update()
        self.refresh()

    def _follow(self) -> None:
        """Show this client's manipulators for the current mode and selection."""
        self.marker.follow()
        if self.mode == "rings":
            self.gizmo.hide()
            self.ik.hide()
            self.rings.follow()
        elif self.mode == "free rotate":
            self.rings.hide()
            self.ik.hide()
            self.gizmo.follow()
        else:
            self.rings.hide()
            self.gizmo.hide()
            self.ik.follow()

    def joint_drag(self, figure_id: str, joint: int | None, event) -> None:
        """A drag on a figure (free rotate mode): ``joint`` (the one the dragged part hangs
        on: a sphere's parent, a bone's or body part's own joint) turns freely."""
        if self.mode != "free rotate" or joint is None:
            return
        cid = self.client.client_id
        if event.phase == "start":
            fig = self.state.figure(figure_id)
            self.state.begin_step(cid, f"turn {fig.skeleton.names[int(joint)]} of {fig.name}")
        try:
            with self.state.acting(cid):
                self.ball.turn(figure_id, int(joint), event.phase,
                               np.asarray(event.start_position), np.asarray(event.end_position))
        finally:
            if event.phase == "end":
                self.state.end_step(cid)

    def _on_units(self, event) -> None:
        self.degrees = self.units_dd.value == "degrees"
        self.refresh(rebuild=True)

    def _on_limits(self, event) -> None:
        self.limits = bool(self.limits_cb.value)
        self.refresh(rebuild=True)

    def _on_reset(self, event) -> None:
        sel, fig = self._selected()
        if fig is not None:
            self._do(self.state.reset_pose, fig.id)

    def _on_frame(self, event) -> None:
        if event.client is None:
            return
        sel, fig = self._selected()
        if fig is not None and fig.clip is not None:
            self._do(self.state.set_frame, fig.id, int(self.frame_slider.value))

    def _on_save(self, event) -> None:
        try:
            path = self.save()
            self.status.content = f"Saved to `{path}`."
        except Exception as exc:  # shown to the user, not a traceback
            self.status.content = f"**Save failed:** {exc}"

    def _make_dof_callback(self, figure_id: str, joint: int, dof: int, handle):
        async def on_update(event) -> None:
            if event.client is None:  # our own write-back
                return
            value = float(handle.value)
            rad = math.radians(value) if self.degrees else value
            try:
                with self.state.acting(self.client.client_id):
                    kept = self.state.set_dof(figure_id, joint, dof, rad, limits=self.limits)
            except StudioError as exc:
                self.notify("Not changed", str(exc), error=True)
                kept = float(self.state.figure(figure_id).angles[joint, dof])
            shown = _fmt(kept, self.degrees)
            if abs(shown - value) > 1e-9:
                handle.value = shown
        return on_update

    # ---- showing the state -------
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
                    self._clear_dofs()
                    self.info.content = "No joint selected."
                    self.figure_dd.value = _NONE
                    self.joint_dd.options = [_NONE]
                    self.clip_folder.visible = False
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
                self.clip_folder.visible = fig.clip is not None
                if fig.clip is not None:
                    self.frame_slider.max = max(fig.clip.n_frames - 1, 1)
            for dof, handle in zip(dofs, self._dof_handles, strict=False):
                handle.value = _fmt(float(fig.angles[j, dof.index]), self.degrees)
            if self._root_handle is not None:
                self._root_handle.value = tuple(float(x) for x in fig.pose.root_position)
            unit = "°" if self.degrees else " rad"
            values = ", ".join(f"{d.label} {_readout(float(fig.angles[j, d.index]), self.degrees)}"
                               f"{unit}" for d in dofs) or "none"
            info = (f"**{friendly_name(sk.names[j])}** (`{sk.names[j]}`) of *{fig.name}* — "
                    f"{sk.kinds[j]} joint, "
                    f"{len(dofs)} DOF: {values}")
            if self.info.content != info:
                self.info.content = info
            if fig.clip is not None and int(self.frame_slider.value) != fig.frame:
                self.frame_slider.value = fig.frame
            self._refresh_extra(fig, sel)
            self._follow()

    def _clear_dofs(self) -> None:
        for h in self._dof_handles:
            h.remove()
        self._dof_handles = []
        if getattr(self, "_root_handle", None) is not None:
            self._root_handle.remove()
            self._root_handle = None

    def _build_dofs(self, fig, j: int, dofs) -> None:
        self._clear_dofs()
        gui = self.client.gui
        with self.dof_folder:
            for dof in dofs:
                lo, hi = dof.lower, dof.upper
                if not self.limits or not np.isfinite(lo):
                    lo = -math.pi
                if not self.limits or not np.isfinite(hi):
                    hi = math.pi
                value = float(fig.angles[j, dof.index])
                lo, hi = min(lo, value), max(hi, value)
                if self.degrees:
                    lo, hi, step = math.degrees(lo), math.degrees(hi), 0.1
                else:
                    step = 0.001
                h = gui.add_slider(f"{fig.skeleton.names[j]}.{dof.label}", round(lo, 4),
                                   round(hi, 4), step, _fmt(value, self.degrees))
                h.on_update(self._make_dof_callback(fig.id, j, dof.index, h))
                self._dof_handles.append(h)
            self._root_handle = None
            if j == 0:  # the root also carries the figure's position (figure units)
                h = gui.add_vector3("root position", tuple(fig.pose.root_position), step=0.001)
                fid = fig.id

                async def on_root(event, h=h, fid=fid) -> None:
                    if event.client is not None:
                        self._do(self.state.set_root_position, fid,
                                 np.asarray(h.value, dtype=float))

                h.on_update(on_root)
                self._root_handle = h

    # ---- small helpers shared by the new panels -------
    def notify(self, title: str, body: str, error: bool = False) -> None:
        """A notification in this browser (errors in red), and the last one kept for tests."""
        self.last_notice = (title, body, error)
        try:
            self.client.add_notification(title, body, auto_close_seconds=6.0,
                                         color="red" if error else "blue")
        except Exception:  # the client may be gone
            pass

    def _do(self, command, *args, **kwargs):
        """Run a state command on behalf of this client; a refusal becomes a notification."""
        try:
            with self.state.acting(self.client.client_id):
                return command(*args, **kwargs)
        except StudioError as exc:
            self.notify("Not changed", str(exc), error=True)
            return None

    def _selected_figure_id(self) -> str | None:
        sel, fig = self._selected()
        return None if fig is None else fig.id

    # ---- IK drag -------
    def _build_ik_panel(self, gui) -> None:
        st = self.ik.settings
        self.ik_folder = gui.add_folder("IK drag", expand_by_default=True, visible=False)
        with self.ik_folder:
            self.ik_method_dd = gui.add_dropdown("IK method", IK_METHODS, initial_value=st.method)
            self.ik_precision_dd = gui.add_dropdown("Precision (m)", PRECISIONS,
                                                    initial_value="0.001")
            self.ik_sensitivity = gui.add_slider("Sensitivity", 0.05, 1.0, 0.05, st.sensitivity)
            self.ik_base_dd = gui.add_dropdown("Chain base", [_WHOLE_BODY],
                                               initial_value=_WHOLE_BODY)
            self.ik_pin_btn = gui.add_button("Pin / unpin selected joint")
            self.ik_clear_btn = gui.add_button("Clear pins")
            self.ik_pins_md = gui.add_markdown("Pinned: none")
            self.ik_readout = gui.add_markdown("No IK solve yet.")
        self.ik_method_dd.on_update(lambda e: self.set_solver(self.ik_method_dd.value))
        self.ik_precision_dd.on_update(self._on_ik_settings)
        self.ik_sensitivity.on_update(self._on_ik_settings)
        self.ik_base_dd.on_update(self._on_ik_settings)
        self.ik_pin_btn.on_click(lambda e: self.toggle_pin())
        self.ik_clear_btn.on_click(lambda e: self.clear_pins())

    def set_solver(self, method: str) -> None:
        if method not in IK_METHODS:
            raise StudioError(f"unknown IK method {method!r}; methods: {', '.join(IK_METHODS)}")
        self.ik.settings.method = method
        if self.ik_method_dd.value != method:
            self.ik_method_dd.value = method
        self.menu.update()

    def _on_ik_settings(self, event) -> None:
        s = self.ik.settings
        s.precision = float(self.ik_precision_dd.value)
        s.sensitivity = float(self.ik_sensitivity.value)
        base = self.ik_base_dd.value
        s.base = None if base == _WHOLE_BODY else base

    def toggle_pin(self, joint: str | None = None) -> None:
        sel, fig = self._selected()
        if fig is None:
            return
        name = joint or fig.skeleton.names[sel.joint]
        pins = self.ik.pins.setdefault(fig.id, set())
        pins.symmetric_difference_update({name})
        self.refresh()

    def clear_pins(self) -> None:
        fid = self._selected_figure_id()
        if fid is not None:
            self.ik.pins.pop(fid, None)
        self.refresh()

    def ik_drag(self, target_world, phase: str = "update"):
        """Drag the selected joint's IK target to ``target_world`` (drawn world, metres): the
        same server-side handler the gizmo calls. Returns the ``IKResult``."""
        sel, fig = self._selected()
        if fig is None:
            raise StudioError("IK drag: select a joint first")
        with self.state.acting(self.client.client_id):
            return self.ik.drag(fig.id, sel.joint, phase, target_world)

    def _refresh_ik(self, fig, sel) -> None:
        sk = fig.skeleton
        chain, p = [], int(sk.parents[sel.joint])
        while p >= 0:
            chain.append(sk.names[p])
            p = int(sk.parents[p])
        opts = [_WHOLE_BODY] + chain
        if tuple(self.ik_base_dd.options) != tuple(opts):
            self.ik_base_dd.options = opts
            if self.ik.settings.base not in opts:
                self.ik.settings.base = None
                self.ik_base_dd.value = _WHOLE_BODY
        pins = sorted(n for n in self.ik.pins.get(fig.id, ()) if n in sk)
        text = "Pinned: " + (", ".join(f"`{n}`" for n in pins) if pins else "none")
        if self.ik_pins_md.content != text:
            self.ik_pins_md.content = text
        r = self.ik.last
        if self.ik.last_error:
            text = f"**IK error:** {self.ik.last_error}"
        elif r is None:
            text = "No IK solve yet: choose *IK drag* and drag the arrows."
        else:
            t, q = np.round(r.target, 4), np.round(r.reached, 4)
            text = (f"**{r.effector}** ({r.method}): target {t.tolist()}, reached "
                    f"{q.tolist()}, error {r.error * 1e3:.2f} mm, "
                    f"{'converged' if r.converged else 'closest reachable'}, "
                    f"{r.iterations} iterations, {r.milliseconds:.1f} ms")
        if self.ik_readout.content != text:
            self.ik_readout.content = text

    # ---- timeline (``timeline.py``) -------
    def set_key(self):
        return self.timeline.set_key()

    def scrub(self, t: float):
        return self.timeline.scrub(t)

    # ---- pose library -------
    def _build_library(self, gui) -> None:
        with gui.add_folder("Pose library"):
            self.pose_name = gui.add_text("Pose name", "pose 1")
            self.save_pose_btn = gui.add_button("Save pose")
            self.library_dd = gui.add_dropdown("Library", [_NONE], initial_value=_NONE)
            self.apply_pose_btn = gui.add_button("Apply pose")
            self.delete_pose_btn = gui.add_button("Delete pose")
            self.mirror_btn = gui.add_button("Mirror left / right")
            self.rest_btn = gui.add_button("Reset to rest")
        self.save_pose_btn.on_click(lambda e: self.save_pose(self.pose_name.value))
        self.apply_pose_btn.on_click(lambda e: self.apply_pose(self.library_dd.value))
        self.delete_pose_btn.on_click(lambda e: self._delete_pose(self.library_dd.value))
        self.mirror_btn.on_click(lambda e: self.mirror())
        self.rest_btn.on_click(self._on_reset)

    def save_pose(self, name: str):
        fid = self._selected_figure_id()
        if fid is None:
            return None
        self._do(self.state.save_named_pose, name, fid)
        if str(name).strip() in self.state.pose_names():
            self.library_dd.options = [_NONE] + self.state.pose_names()
            self.library_dd.value = str(name).strip()
        return name

    def apply_pose(self, name: str):
        fid = self._selected_figure_id()
        if fid is None or name == _NONE:
            return None
        return self._do(self.state.apply_named_pose, name, fid)

    def _delete_pose(self, name: str) -> None:
        if name != _NONE:
            self._do(self.state.delete_named_pose, name)

    def mirror(self):
        fid = self._selected_figure_id()
        return None if fid is None else self._do(self.state.mirror, fid)

    def _refresh_library(self) -> None:
        opts = [_NONE] + self.state.pose_names()
        if tuple(self.library_dd.options) != tuple(opts):
            keep = self.library_dd.value
            self.library_dd.options = opts
            self.library_dd.value = keep if keep in opts else _NONE

    # ---- avatar -------
    def _build_avatar(self, gui) -> None:
        with gui.add_folder("Avatar"):
            self.user_text = gui.add_text("Your name", self.user)
            self.claim_btn = gui.add_button("Claim figure as my avatar")
            self.release_btn = gui.add_button("Release my avatar")
            self.owner_md = gui.add_markdown("")
        self.user_text.on_update(self._on_user)
        self.claim_btn.on_click(lambda e: self.claim())
        self.release_btn.on_click(lambda e: self.release())

    def _on_user(self, event) -> None:
        name = str(self.user_text.value).strip()[:40]
        if name:
            self.user = name

    def claim(self):
        fid = self._selected_figure_id()
        if fid is None:
            return None
        try:
            self.state.claim(fid, self.client.client_id, self.user)
        except StudioError as exc:
            self.notify("Not claimed", str(exc), error=True)
            return None
        return fid

    def release(self) -> None:
        fid = self._selected_figure_id()
        if fid is not None:
            try:
                self.state.release(fid, self.client.client_id)
            except StudioError as exc:
                self.notify("Not released", str(exc), error=True)

    def _refresh_avatar(self, fig) -> None:
        owner = self.state.owner(fig.id)
        if owner is None:
            text = f"*{fig.name}* is nobody's avatar: anyone can move it."
        elif owner[0] == self.client.client_id:
            text = f"*{fig.name}* is **your avatar**: only you can move it."
        else:
            text = f"*{fig.name}* is **{owner[1]}'s avatar**: only they can move it."
        if self.owner_md.content != text:
            self.owner_md.content = text

    # ---- export / import -------
    def _build_exchange(self, gui) -> None:
        from .exchange import EXPORT_FORMATS

        with gui.add_folder("Export / import"):
            self.export_dd = gui.add_dropdown("Format", tuple(EXPORT_FORMATS),
                                              initial_value="BVH")
            self.export_btn = gui.add_button("Export clip")
            self.upload_btn = gui.add_upload_button("Import file")
            self.exchange_md = gui.add_markdown("Export the selected figure's keys (or clip, or "
                                                "pose); import BVH, X3D, WRL, glTF or URDF.")
        self.export_btn.on_click(lambda e: self.export(self.export_dd.value))
        self.upload_btn.on_upload(self._on_upload)
        self._build_retarget(gui)

    def _build_retarget(self, gui) -> None:
        from .exchange import RETARGET_TARGETS

        with gui.add_folder("Retarget onto…"):
            self.retarget_dd = gui.add_dropdown("Onto figure", RETARGET_TARGETS,
                                                initial_value="adult")
            self.stature_num = gui.add_number("Stature (m)", 0.0, min=0.0, max=2.5, step=0.01)
            self.retarget_btn = gui.add_upload_button("Retarget onto…", icon="run")
            self.retarget_md = gui.add_markdown(
                "Upload a capture (BVH, glTF, X3D): it is added on the chosen figure. Stature "
                "0: the capture's own (adult) or 1.15 m (child).")
        self.retarget_btn.on_upload(self._on_retarget_upload)

    def _on_retarget_upload(self, event) -> None:
        f = self.retarget_btn.value
        if f is not None:
            stature = float(self.stature_num.value or 0.0)
            self.retarget_file(f.name, f.content, self.retarget_dd.value,
                               stature if stature > 0 else None)

    def retarget_file(self, name: str, content: bytes, target: str = "adult",
                      stature: float | None = None):
        """Retarget an uploaded capture onto ``target`` and add it as a new figure (one undo
        step); a file that does not parse or map shows why and changes nothing. Returns the
        figure or ``None``."""
        from .exchange import retarget_upload

        return self._add_upload(retarget_upload, name, content, self.retarget_md,
                                "Retarget failed", "Retargeted", target=target,
                                stature=stature)

    def export(self, fmt: str):
        """Send the selected figure's clip as a download; returns ``(name, bytes)``."""
        from .exchange import export_bytes

        fid = self._selected_figure_id()
        if fid is None:
            self.exchange_md.content = "**Export:** select a figure first."
            return None
        try:
            name, data = export_bytes(self.state, fid, fmt, workdir=self.workdir)
        except Exception as exc:  # shown, never a traceback
            self.exchange_md.content = f"**Export failed:** {exc}"
            self.notify("Export failed", str(exc), error=True)
            return None
        self.last_export = (name, data)
        self.client.send_file_download(name, data, save_immediately=True)
        self.exchange_md.content = f"Exported `{name}` ({len(data)} bytes)."
        return name, data

    def _on_upload(self, event) -> None:
        f = self.upload_btn.value
        if f is not None:
            self.import_file(f.name, f.content)

    def import_file(self, name: str, content: bytes):
        """Parse an uploaded file as a new figure (one undo step); a file that does not parse
        shows the parser's message and changes nothing. Returns the figure or ``None``."""
        from .exchange import import_upload

        return self._add_upload(import_upload, name, content, self.exchange_md,
                                "Import failed", "Imported")

    def _add_upload(self, add, name: str, content: bytes, md, failed: str, done: str,
                    **kwargs):
        from ..errors import ManikinError

        x = self.import_x + 1.2 * max(len(self.state) - 3, 0)
        try:
            with self.state.acting(self.client.client_id):
                fig, note = add(self.state, name, content, x=x, workdir=self.workdir,
                                **kwargs)
        except ManikinError as exc:
            md.content = f"**{failed}:** {exc}"
            self.notify(failed, str(exc), error=True)
            return None
        md.content = f"{done} `{name}` as *{fig.name}*. {note}"
        self.select(fig.id, 0)
        self.frame_all()
        return fig

    # ---- 3D menu -------
    def _build_menu_controls(self, gui) -> None:
        self.menu_btn = gui.add_button("Open 3D menu")
        self.menu_on_click = gui.add_checkbox("3D menu on figure click", initial_value=False)
        self.menu_btn.on_click(lambda e: self.toggle_menu())

    def toggle_menu(self, figure_id: str | None = None) -> None:
        if self.menu.is_open and figure_id is None:
            self.menu.close()
            return
        fid = figure_id or self._selected_figure_id()
        if fid is None:
            self.notify("3D menu", "select a figure first")
            return
        self.menu.open(fid)
        self.menu_btn.label = "Close 3D menu"

    def menu_closed(self) -> None:
        if getattr(self, "menu_btn", None) is not None:
            self.menu_btn.label = "Open 3D menu"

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
