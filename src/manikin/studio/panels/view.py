"""The *View* tab (framing, display, units, limits, the 3D menu) and the *Help* tab."""

from __future__ import annotations

from ..scene import DISPLAYS
from .base import Panel
from .pose import MODE_HELP


class ViewPanel(Panel):
    """Framing, display, units, limits, 3D menu; the help text."""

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
        from ..help import help_markdown

        self.help_md = gui.add_markdown(help_markdown(MODE_HELP, self.hotkeys))

    def frame_all(self) -> None:
        from ..camera import frame_client, scene_points

        frame_client(self.client, scene_points(self.state.figures()))

    def frame_selected(self) -> None:
        """Frame the selected figure (everything when nothing is selected)."""
        from ..camera import frame_client, scene_points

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

    def _on_units(self, event) -> None:
        self.degrees = self.units_dd.value == "degrees"
        self.refresh(rebuild=True)

    def _on_limits(self, event) -> None:
        self.limits = bool(self.limits_cb.value)
        self.refresh(rebuild=True)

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
