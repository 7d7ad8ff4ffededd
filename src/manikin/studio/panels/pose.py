"""The *Pose* tab: mode (rings, free rotate, IK drag), the selected joint's DOF sliders, reset."""

from __future__ import annotations

import math

import numpy as np

from ..names import friendly_name
from ..state import StudioError
from .base import Panel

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


class PosePanel(Panel):
    """Mode, DOF sliders and reset (the IK drag settings below them: ``IKPanel``)."""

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

    def _on_reset(self, event) -> None:
        sel, fig = self._selected()
        if fig is not None:
            self._do(self.state.reset_pose, fig.id)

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

    def _clear_pose(self) -> None:
        """Nothing selected: no sliders."""
        self._clear_dofs()
        self.info.content = "No joint selected."

    def _refresh_pose(self, fig, j: int, dofs) -> None:
        """Show joint ``j`` of ``fig``: its DOF sliders (built by ``_build_dofs``) and the root
        position at the kept values, and the line naming the joint and its angles."""
        for dof, handle in zip(dofs, self._dof_handles, strict=False):
            handle.value = _fmt(float(fig.angles[j, dof.index]), self.degrees)
        if self._root_handle is not None:
            self._root_handle.value = tuple(float(x) for x in fig.pose.root_position)
        sk = fig.skeleton
        unit = "°" if self.degrees else " rad"
        values = ", ".join(f"{d.label} {_readout(float(fig.angles[j, d.index]), self.degrees)}"
                           f"{unit}" for d in dofs) or "none"
        info = (f"**{friendly_name(sk.names[j])}** (`{sk.names[j]}`) of *{fig.name}* — "
                f"{sk.kinds[j]} joint, "
                f"{len(dofs)} DOF: {values}")
        if self.info.content != info:
            self.info.content = info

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
