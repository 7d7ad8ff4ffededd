"""The IK drag settings of the *Pose* tab: method, precision, sensitivity, chain base, pins and
the last solve's readout (the gizmo itself is ``ikdrag.IKDrag``)."""

from __future__ import annotations

import numpy as np

from ..ikdrag import IK_METHODS, PRECISIONS
from ..state import StudioError
from .base import Panel

_WHOLE_BODY = "(whole body)"


class IKPanel(Panel):
    """The *IK drag* folder."""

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
