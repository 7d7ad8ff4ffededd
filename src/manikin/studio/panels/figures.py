"""The *Figures* tab: the pose library (save, apply, delete, mirror, rest) and avatar claims."""

from __future__ import annotations

from ..state import StudioError
from .base import _NONE, Panel


class FiguresPanel(Panel):
    """Pose library and avatar."""

    def _build_figures_tab(self, gui) -> None:
        """The pose library and avatar claims."""
        self._build_library(gui)
        self._build_avatar(gui)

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
