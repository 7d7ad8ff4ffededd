"""The *Animate* tab: the timeline (``timeline.TimelinePanel``) and a loaded clip's frame."""

from __future__ import annotations

from .base import Panel


class AnimatePanel(Panel):
    """Timeline and clip frame."""

    def _build_animate_tab(self, gui) -> None:
        """The timeline of keys and a loaded clip's frames (``timeline.TimelinePanel``)."""
        from ..timeline import TimelinePanel

        self.timeline = TimelinePanel(self, gui)
        self.clip_folder = gui.add_folder("Clip")
        with self.clip_folder:
            self.frame_slider = gui.add_slider("Frame", 0, 1, 1, 0)  # played from the timeline
        self.frame_slider.on_update(self._on_frame)
        self.clip_folder.visible = False

    def _on_frame(self, event) -> None:
        if event.client is None:
            return
        sel, fig = self._selected()
        if fig is not None and fig.clip is not None:
            self._do(self.state.set_frame, fig.id, int(self.frame_slider.value))

    def _show_clip(self, fig) -> None:
        """The clip folder for the selected figure (``None``: none): shown with a loaded clip,
        the frame slider spanning its frames."""
        self.clip_folder.visible = fig is not None and fig.clip is not None
        if fig is not None and fig.clip is not None:
            self.frame_slider.max = max(fig.clip.n_frames - 1, 1)

    def _refresh_frame(self, fig) -> None:
        """The frame slider at the clip frame last applied."""
        if fig.clip is not None and int(self.frame_slider.value) != fig.frame:
            self.frame_slider.value = fig.frame

    def set_key(self):
        return self.timeline.set_key()

    def scrub(self, t: float):
        return self.timeline.scrub(t)
