"""What every panel of a client's side panel shares: the ``(none)`` choice, notifications,
running a state command on the client's behalf, and the client's selection."""

from __future__ import annotations

from ..state import StudioError

_NONE = "(none)"


class Panel:
    """Base of the per-tab panels (``panels.session.ClientSession`` combines them): the
    client, its ``StudioState`` and the helpers every tab uses."""

    client: object
    state: object
    last_notice: tuple | None = None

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

    def _selected(self):
        sel = self.state.selection(self.client.client_id)
        if sel is None:
            return None, None
        try:
            return sel, self.state.figure(sel.figure_id)
        except StudioError:
            return None, None

    def _selected_figure_id(self) -> str | None:
        sel, fig = self._selected()
        return None if fig is None else fig.id
