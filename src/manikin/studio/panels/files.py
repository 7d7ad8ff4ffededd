"""The *Files* tab: export a clip, import a file, retarget a capture onto a figure, save the
project (the work is done by ``exchange.py``)."""

from __future__ import annotations

from .base import Panel


class FilesPanel(Panel):
    """Export, import, retarget and the project."""

    def _build_files_tab(self, gui) -> None:
        """Export, import, and the project."""
        self._build_exchange(gui)
        self.status = gui.add_markdown(f"Project: `{self.project}`" if self.project else
                                       "No project folder (start with --project DIR to save).")
        self.save_btn = None
        if self.save is not None:
            self.save_btn = gui.add_button("Save project")
            self.save_btn.on_click(self._on_save)

    def _on_save(self, event) -> None:
        try:
            path = self.save()
            self.status.content = f"Saved to `{path}`."
        except Exception as exc:  # shown to the user, not a traceback
            self.status.content = f"**Save failed:** {exc}"

    def _build_exchange(self, gui) -> None:
        from ..exchange import EXPORT_FORMATS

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
        from ..exchange import RETARGET_TARGETS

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
        from ..exchange import retarget_upload

        return self._add_upload(retarget_upload, name, content, self.retarget_md,
                                "Retarget failed", "Retargeted", target=target,
                                stature=stature)

    def export(self, fmt: str):
        """Send the selected figure's clip as a download; returns ``(name, bytes)``."""
        from ..exchange import export_bytes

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
        from ..exchange import import_upload

        return self._add_upload(import_upload, name, content, self.exchange_md,
                                "Import failed", "Imported")

    def _add_upload(self, add, name: str, content: bytes, md, failed: str, done: str,
                    **kwargs):
        from ...errors import ManikinError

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
