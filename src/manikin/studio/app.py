"""The studio server: a viser server around one ``StudioState``, its lifecycle, and the scene.

``Studio(...).start()`` binds one port (``127.0.0.1`` unless told otherwise) whose every request
passes ``gate.RequestGuard`` (token, ``Origin``, ``Host``; a token is generated unless
``open_access`` on a loopback bind), draws every figure, gives each browser its own panel and
gizmo, pushes pose changes to every browser from one render thread (coalesced, at most
``max_rate`` updates per second), and, with a project folder, loads it and journals every edit
(``persistence``). viser's share tunnel is switched off and uploads are bounded
(``exchange.UploadGuard``).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from ..errors import ManikinError
from .camera import FOV, frame_points, keep_above_ground, scene_points
from .figures import (  # noqa: F401  (the scene builders, importable from here as before)
    StudioConfigError,
    add_on_ground,
    add_scaled,
    default_family,
    load_file_figure,
    read_figure_file,
)
from .gate import (
    RequestGuard,
    guarded_viser_server,
    interface_addresses,
    is_local_host,
    is_wildcard_host,
    new_token,
)
from .state import StudioState


def disable_share_tunnel(server) -> None:
    """Remove viser's handlers by which any connected client can make the server open a public
    share URL (a tunnel through an outside service) and broadcast it to every client."""
    from viser import _messages

    ws = server._websock_server
    for cls in (_messages.ShareUrlRequest, _messages.ShareUrlDisconnect):
        if cls in ws._incoming_handlers:
            ws.unregister_handler(cls)


# ---- the server ---------------------------------------------------------------------------
class Studio:
    """The ``manikin studio`` server. Use ``start()`` / ``stop()`` or ``with Studio(...)``.

    host/port: where browsers connect (``port=0``: any free port; read ``.port``).
    token: the access token every request must carry (generated when ``None``, for any host);
        ``open_access=True`` serves without one, allowed on a loopback host only.
    allow_origins: page origins besides the studio's own allowed to open its websocket.
    project: folder to load from (if it holds a scene) and to journal every edit into.
    """

    def __init__(self, state: StudioState | None = None, *, host: str = "127.0.0.1",
                 port: int = 8080, token: str | None = None, open_access: bool = False,
                 allow_origins=(), project=None, autosave_interval: float = 0.3,
                 max_rate: float = 60.0, upload_stall: float | None = None,
                 verbose: bool = False):
        if token is not None and not str(token).strip():
            raise StudioConfigError("--token: the token must not be empty")
        if open_access:
            if token is not None:
                raise StudioConfigError("--no-token and --token exclude each other")
            if not is_local_host(host):
                raise StudioConfigError(f"--no-token: only for a loopback --host (127.0.0.1), "
                                        f"not {host!r}")
        elif token is None:
            token = new_token()
        if token is not None and len(token) < 8:
            raise StudioConfigError("--token: use at least 8 characters")
        try:
            self.guard = RequestGuard(token, allow_origins=allow_origins)
        except ValueError as exc:
            raise StudioConfigError(str(exc)) from None
        self.state = state if state is not None else StudioState()
        self.host = host
        self.requested_port = int(port)
        self.token = token
        self.project = Path(project) if project is not None else None
        self.autosave_interval = autosave_interval
        self.max_rate = float(max_rate)
        self.upload_stall = upload_stall
        self.verbose = verbose
        self.server = None
        self.gate = self.guard  # requests refused: ``studio.gate.refused``
        self.autosaver = None
        self.sessions: dict[int, object] = {}
        self.uploads: dict[int, object] = {}
        self.views: dict[str, object] = {}
        from .live import LiveDriver

        self.live = LiveDriver(self.state)  # tracker messages -> poses (``live.py``)
        self.replayers: list = []
        self.push_count = 0  # render passes pushed to the browsers (for tests/benchmarks)
        self._dirty: set[str] = set()
        self._dirty_lock = threading.Lock()
        self._wake = threading.Event()
        self._stopping = threading.Event()
        self._render_thread: threading.Thread | None = None
        self._play_thread: threading.Thread | None = None
        self._owner_labels: dict[str, object] = {}
        self.display = "body"  # how a new browser draws the figures (each then picks its own)
        self.onion = None  # timeline.OnionSkins, made in start()

    # ---- lifecycle ----------------------------------------------------------------------
    @property
    def port(self) -> int:
        return self.server.get_port()

    def public_urls(self, port: int) -> list[str]:
        """Every URL that reaches the studio on ``port``, with the token: the one for this
        machine first, then (on a ``0.0.0.0`` bind) one per interface address, for others."""
        def url(host: str) -> str:
            if ":" in host:
                host = f"[{host}]"
            return f"http://{host}:{port}/" + (f"?token={self.token}" if self.token else "")

        if not is_wildcard_host(self.host):
            return [url(self.host)]
        return [url("127.0.0.1")] + [url(a) for a in interface_addresses()]

    @property
    def url(self) -> str:
        """The URL to open on this machine (with the token)."""
        return self.public_urls(self.port)[0]

    @property
    def urls(self) -> list[str]:
        return self.public_urls(self.port)

    def auth_headers(self) -> dict[str, str]:
        """Headers a script's HTTP or websocket client sends to pass the gate."""
        return {"Authorization": f"token {self.token}"} if self.token else {}

    def start(self, *, on_listening=None, populate=None) -> Studio:
        """Serve the studio. The server listens first, then builds the scene, so that a browser
        loads viser's page while the project loads and the figures are posed (the first
        kernels' load, ~1.5 s): ``on_listening(studio)`` is called as soon as browsers can
        connect (e.g. to print the URL), ``populate(state)`` after the project folder is read,
        if it held no scene (e.g. ``default_family``). A browser that connects meanwhile gets
        each figure as it is added. A failure after the server is up stops it and raises."""
        self.server = guarded_viser_server(self.host, self.requested_port, self.guard,
                                           verbose=self.verbose)
        try:
            self._configure_scene()
            if on_listening is not None:
                on_listening(self)
            self._build_scene(populate)
        except BaseException:
            self.stop()
            raise
        return self

    def _configure_scene(self) -> None:
        server = self.server
        disable_share_tunnel(server)
        server.gui.configure_theme(control_width="large", show_logo=False,
                                   show_share_button=False)
        server.scene.set_up_direction("+y")
        # a key light from the upper left front and a soft sky, so that bodies keep their
        # shading from every side (viser's defaults wash out a figure seen from the front)
        server.scene.configure_environment_map(hdri=None)
        server.scene.configure_default_lights(enabled=False, cast_shadow=False)
        server.scene.add_light_hemisphere("/lights/sky", sky_color=(255, 255, 255),
                                          ground_color=(120, 110, 100), intensity=1.6)
        server.scene.add_light_directional("/lights/key", intensity=1.6,
                                           position=(3.0, 6.0, 4.0))
        server.scene.add_light_directional("/lights/rim", intensity=0.6,
                                           position=(-4.0, 3.0, -4.0))
        server.scene.add_grid("/ground", width=12.0, height=12.0, plane="xz", cell_size=0.25,
                              section_size=1.0, plane_color=(235, 235, 228), plane_opacity=0.6)

    def _build_scene(self, populate) -> None:
        server = self.server
        clip_paths: dict = {}
        loaded = False
        if self.project is not None:
            from .persistence import load_project

            self.project.mkdir(parents=True, exist_ok=True)
            loaded = load_project(self.state, self.project, clip_paths)
        if populate is not None and not loaded:
            populate(self.state)
        self._frame_initial_camera()
        self.state.add_listener(self._on_state_change)
        for fig in self.state.figures():
            self._create_view(fig)
        from .timeline import OnionSkins

        self.onion = OnionSkins(server.scene)
        server.on_client_connect(self._on_connect)  # also runs for browsers already connected
        server.on_client_disconnect(self._on_disconnect)
        self._render_thread = threading.Thread(target=self._render_loop, name="manikin-render",
                                               daemon=True)
        self._render_thread.start()
        self._play_thread = threading.Thread(target=self._play_loop, name="manikin-play",
                                             daemon=True)
        self._play_thread.start()
        from .live import DRIVE_PATH, drive_socket

        self.guard.routes[DRIVE_PATH] = drive_socket(self.live.start())
        if self.project is not None:
            from .persistence import Autosaver

            self.autosaver = Autosaver(self.state, self.project, self.autosave_interval,
                                       clip_paths=clip_paths)  # a new folder: snapshot now

    def stop(self) -> None:
        if self._stopping.is_set():  # stopped already (a failed start stops itself)
            return
        self._stopping.set()
        self._wake.set()
        for replayer in self.replayers:
            replayer.stop()
        self.live.stop()
        if self.autosaver is not None:
            self.autosaver.stop()
        for t in (self._render_thread, self._play_thread):
            if t is not None:
                t.join(timeout=5)
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> Studio:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def save(self) -> Path:
        """Save the project now (atomic); needs a project folder."""
        if self.project is None:
            raise StudioConfigError("no project folder: start the studio with --project DIR")
        if self.autosaver is not None:
            return self.autosaver.save_now()
        from .persistence import save_project

        return save_project(self.state, self.project)

    # ---- live avatars (``live.py``) -------------------------------------------------------
    def drive(self, figure: str, trackers: dict, time: float | None = None):
        """Drive ``figure`` by tracker points ``{"head": {"p": [x, y, z], "q": [w, x, y, z]},
        "lhand": ..., "rhand": ...}`` (metres from the figure's spot, +Y up; ``q`` optional;
        optionally ``pelvis``, ``lfoot``, ``rfoot``); ``time``: the sender's seconds. Checked
        now (``live.DriveError``), solved by the natural IK on the live thread, newest first:
        returns at once. Thread-safe."""
        return self.live.post(figure, trackers, time)

    def replay(self, recording, figure: str):
        """Replay a ``live.TrackerRecording`` (or a CSV file's path) into ``figure``, looping
        at its recorded rate; returns the ``live.Replayer`` (``stop()`` ends it)."""
        from .live import Replayer, TrackerRecording, load_tracker_csv

        if not isinstance(recording, TrackerRecording):
            recording = load_tracker_csv(recording)
        replayer = Replayer(self.live, figure, recording).start()
        self.replayers.append(replayer)
        return replayer

    # ---- clients ------------------------------------------------------------------------
    def _on_connect(self, client) -> None:
        from .panels import ClientSession

        session = ClientSession(client, self.state,
                                save=self.save if self.project is not None else None,
                                project=str(self.project) if self.project else None,
                                workdir=self.project, views=self.all_views,
                                display=self.display)
        self.sessions[client.client_id] = session
        session.view.apply(self.all_views())
        self._guard_uploads(client, session)
        framed = []

        def on_camera(camera) -> None:
            if not framed and camera.image_width:  # the first report with the view's size
                framed.append(True)
                session.frame_all()
            keep_above_ground(camera)
            session.camera_moved()

        client.camera.on_update(on_camera)

    def _guard_uploads(self, client, session) -> None:
        from .exchange import UploadGuard

        def refused(why: str) -> None:
            md = getattr(session, "exchange_md", None)
            if md is not None:
                md.content = f"**Import refused:** {why}"
            session.notify("Import refused", why, error=True)

        kw = {} if self.upload_stall is None else {"stall": self.upload_stall}
        self.uploads[client.client_id] = UploadGuard(client.gui, on_refused=refused, **kw)

    def _frame_initial_camera(self) -> None:
        """The camera a new browser starts with: every figure in view, left of the panel."""
        position, look = frame_points(scene_points(self.state.figures()))
        self.server.initial_camera.look_at = tuple(look)
        self.server.initial_camera.position = tuple(position)
        self.server.initial_camera.up = (0.0, 1.0, 0.0)
        self.server.initial_camera.fov = FOV

    def _on_disconnect(self, client) -> None:
        self.uploads.pop(client.client_id, None)
        session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def _on_click(self, figure_id: str, joint, event) -> None:
        if joint is None or event.client is None:
            return
        session = self.sessions.get(event.client.client_id)
        if session is not None:
            session.select(figure_id, int(joint))
            if session.menu_on_click.value:
                session.toggle_menu(figure_id)

    def _on_joint_drag(self, figure_id: str, joint, event) -> None:
        if event.client is None:
            return
        session = self.sessions.get(event.client.client_id)
        if session is not None:
            try:
                session.joint_drag(figure_id, joint, event)
            except ManikinError:
                pass

    # ---- rendering ----------------------------------------------------------------------
    def _create_view(self, fig) -> None:
        from .scene import FigureView

        self.views[fig.id] = FigureView(self.server.scene, fig, on_click=self._on_click,
                                        on_drag=self._on_joint_drag)

    def all_views(self) -> list:
        """The ``FigureView`` of every figure drawn now."""
        return list(self.views.values())

    def _on_state_change(self, changed: set[str]) -> None:
        with self._dirty_lock:
            self._dirty |= changed
            self._dirty.add("")  # "" = panels only
        self._wake.set()

    def _render_loop(self) -> None:
        min_dt = 1.0 / self.max_rate
        last = 0.0
        while not self._stopping.is_set():
            self._wake.wait(timeout=0.5)
            if self._stopping.is_set():
                break
            for guard in list(self.uploads.values()):
                guard.sweep()
            wait = min_dt - (time.perf_counter() - last)
            if wait > 0:
                time.sleep(wait)  # coalesce a burst of edits into one push
            self._wake.clear()
            with self._dirty_lock:
                dirty, self._dirty = self._dirty, set()
            if not dirty:
                continue
            try:
                self.render(dirty)
            except Exception as exc:  # keep serving; report once per failure
                print(f"manikin studio: render error: {exc!r}")
            last = time.perf_counter()

    def render(self, dirty: set[str]) -> None:
        """Push the figures in ``dirty`` (and every panel) to the browsers."""
        figures = {f.id: f for f in self.state.figures()}
        created = False
        with self.server.atomic():
            for fid in dirty - {""}:
                fig = figures.get(fid)
                view = self.views.get(fid)
                if fig is None and view is not None:
                    view.remove()
                    del self.views[fid]
                elif fig is not None and (view is None or view.skeleton is not fig.skeleton):
                    if view is not None:
                        view.remove()
                    self._create_view(fig)
                    created = True
                elif fig is not None:
                    view.update(fig)
            self._update_owner_labels(figures)
            self.onion.update(self.state, figures)
        if created:  # each browser hides the new figure's parts its display does not show
            for session in list(self.sessions.values()):
                session.view.apply(self.all_views())
        self.push_count += 1
        changed = dirty - {""}
        for session in list(self.sessions.values()):
            try:
                session.refresh(changed=changed if changed else None)
            except Exception as exc:  # a client that left mid-refresh
                if self.verbose:
                    print(f"manikin studio: panel refresh failed: {exc!r}")

    def _update_owner_labels(self, figures: dict) -> None:
        """A label over each claimed figure naming its owner (shared: everyone sees it)."""
        from .scene import display_points

        for fid in list(self._owner_labels):
            if fid not in figures or self.state.owner(fid) is None:
                self._owner_labels.pop(fid).remove()
        for fid, fig in figures.items():
            owner = self.state.owner(fid)
            if owner is None:
                continue
            jp, ep, _ = display_points(fig)
            pts = np.concatenate([jp, ep]) if len(ep) else jp
            top = np.array([pts[:, 0].mean(), pts[:, 1].max() + 0.12, pts[:, 2].mean()])
            text = f"{owner[1]}'s avatar"
            label = self._owner_labels.get(fid)
            if label is None or label.text != text:
                if label is not None:
                    label.remove()
                self._owner_labels[fid] = self.server.scene.add_label(
                    f"/owners/{fid}", text, position=top, anchor="bottom-center")
            elif not np.allclose(label.position, top):
                label.position = top

    def _play_loop(self) -> None:
        """Advance every playing figure by the elapsed time, 30 times a second
        (``timeline.Player``: each figure on its own clock, keys or loaded clip)."""
        from .timeline import Player

        player = Player(self.state)
        last = time.perf_counter()
        while not self._stopping.wait(1.0 / 30.0):
            now = time.perf_counter()
            player.advance(now - last)
            last = now
