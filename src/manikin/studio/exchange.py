"""Export a figure's animation as a file, and import an uploaded file as a figure.

Export: the figure's keyframes baked by ``Clip.bake`` (else its loaded clip, else its current
pose as one frame) written by ``manikin.io.formats.save`` (BVH, glTF / GLB, X3D, X3DV, WRL by
extension) and returned as bytes for ``client.send_file_download``.

Import: an uploaded file's bytes are parsed as data by the same readers as the command line
(``figures.load_file_figure``); a file that does not parse raises a ``ManikinError`` carrying the
parser's message (with the upload's name instead of the temporary path) and adds nothing.
An uploaded glTF may reference no file (``allow_external=False``: data URIs and the GLB BIN
chunk only), so an upload cannot read the server's disk; it is parsed once.
``retarget_upload`` reads an uploaded capture the same way and adds it retargeted onto the
H-Anim adult or child (``manikin.retarget``).

Uploads within bounds: ``UploadGuard`` sits in front of viser's own upload handlers (viser
buffers the 512 KB parts of a transfer in memory with no limit and no time-out) and drops a
transfer that declares more than ``MAX_UPLOAD`` bytes, sends more than it declared, or stalls;
``import_upload`` measures a gzip'd file by what it expands to, decompressing at most
``MAX_UPLOAD`` bytes.
"""

from __future__ import annotations

import contextlib
import math
import re
import tempfile
import threading
import time
import zlib
from pathlib import Path

import numpy as np

from ..errors import ManikinError, ParseError
from ..io.formats import FORMATS, STUDIO_FORMATS
from ..motion import Motion
from .state import StudioError, StudioState

#: export formats offered in the panel: label -> file extension
EXPORT_FORMATS = {f.studio_export: e for e, f in FORMATS.items() if f.studio_export}
#: extensions an upload may have
IMPORT_EXTENSIONS = STUDIO_FORMATS
#: the largest upload accepted (bytes), counted both as sent and as expanded (gzip)
MAX_UPLOAD = 64 * 1024 * 1024
#: an upload with no new part for this long is dropped (seconds)
UPLOAD_STALL = 15.0
#: ... and one slower than this overall (bytes per second, after a 60 s grace) too
UPLOAD_MIN_RATE = 128 * 1024
#: extensions whose readers accept gzip'd data (``.x3dz``/``.wrz`` content)
GZIP_EXTENSIONS = tuple(e for e in IMPORT_EXTENSIONS if FORMATS[e].gzip)


def figure_motion(state: StudioState, figure_id: str, fps: float = 30.0) -> Motion:
    """The figure's animation as a ``Motion`` (keys baked at ``fps``, else its clip, else its
    pose as one frame)."""
    fig = state.figure(figure_id)
    clip = state.keyed_clip(figure_id)
    if clip is not None:
        if len(fig.keys) == 1:
            p = fig.keys[0]
            return Motion(fig.skeleton, p.rotations[None], p.root_position[None], None,
                          1.0 / fps, name=fig.name)
        return clip.bake(fig.skeleton, fps=fps)
    if fig.clip is not None:
        return fig.clip
    p = fig.pose
    tr = None if p.translations is None else np.asarray(p.translations)[None]
    return Motion(fig.skeleton, p.rotations[None], p.root_position[None], tr, 1.0 / fps,
                  name=fig.name)


def safe_stem(name: str) -> str:
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(str(name)).stem).strip("._") or "figure"
    return stem[:64]


def export_bytes(state: StudioState, figure_id: str, fmt: str, fps: float = 30.0,
                 workdir=None) -> tuple[str, bytes]:
    """``(file name, content)`` of the figure's animation in format ``fmt`` (a key of
    ``EXPORT_FORMATS``). ``workdir``: where the writer's temporary file goes (a project's
    folder; default the system's temporary folder); it is removed afterwards."""
    from ..io.formats import save

    if fmt not in EXPORT_FORMATS:
        raise StudioError(f"unknown export format {fmt!r}; formats: "
                          f"{', '.join(EXPORT_FORMATS)}")
    fig = state.figure(figure_id)
    motion = figure_motion(state, figure_id, fps)
    name = safe_stem(fig.name or fig.id) + EXPORT_FORMATS[fmt]
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=workdir, prefix=".export-") as tmp:
        path = Path(tmp) / name
        save(motion, path)
        return name, path.read_bytes()


def import_upload(state: StudioState, filename: str, content: bytes, x: float = 0.0,
                  workdir=None):
    """Parse an uploaded file (once) and add it as a figure; returns ``(figure, note)``.

    Raises ``ManikinError`` (nothing added) for a file that does not parse, naming the upload.
    """
    from .figures import load_file_figure

    base = Path(str(filename)).name
    with uploaded(filename, content, workdir) as path:
        return load_file_figure(state, path, x, name=Path(base).stem, source={"upload": base},
                                allow_external=False)


#: the figures a capture can be retargeted onto from the studio (``manikin.retarget`` names)
RETARGET_TARGETS = ("adult", "child")


def retarget_upload(state: StudioState, filename: str, content: bytes, target: str = "adult",
                    stature: float | None = None, x: float = 0.0, workdir=None):
    """Retarget an uploaded capture (BVH, glTF, X3D with an animation) onto the H-Anim
    ``target`` (``"adult"`` or ``"child"``, ``stature`` metres; ``None``: ``retarget``'s
    default) with ``manikin.retarget.retarget`` and add the result as a figure; returns
    ``(figure, note)``. Nothing is added when the file does not parse or does not map."""
    from ..retarget import retarget
    from .figures import add_scaled, read_figure_file

    if target not in RETARGET_TARGETS:
        raise StudioError(f"retarget onto {target!r}: choose one of "
                          f"{', '.join(RETARGET_TARGETS)}")
    if stature is not None and not (math.isfinite(stature) and 0.3 <= stature <= 2.5):
        raise StudioError(f"stature must be between 0.3 and 2.5 m, got {stature}")
    base = Path(str(filename)).name
    with uploaded(filename, content, workdir) as path:
        _, clip, _, _ = read_figure_file(path, allow_external=False)
        if clip is None:
            raise StudioError(f"{base}: no animation to retarget (a capture has frames)")
        result = retarget(clip, target, stature=stature)
    motion = result.motion
    fig, _ = add_scaled(state, motion.skeleton, x, name=f"{Path(base).stem} on {target}",
                        label=base, clip=motion,
                        source={"upload": base, "retarget": target, "stature": stature})
    m = [row for row in result.map_table() if row[2]]
    note = (f"{len(m)} segments mapped; {motion.n_frames} frames on the {target} "
            f"({motion.skeleton.height():.2f} m).")
    return fig, note


@contextlib.contextmanager
def uploaded(filename: str, content: bytes, workdir=None):
    """The upload's bytes as a temporary file (``Path``) with its own extension, for a reader;
    any reader's error inside the ``with`` becomes a ``StudioError`` naming the upload (and
    the line), never a traceback or the temporary path."""
    base = Path(str(filename)).name
    ext = Path(base).suffix.lower()
    if ext not in IMPORT_EXTENSIONS:
        raise StudioError(f"{base}: cannot import {ext or 'files without an extension'} files "
                          f"(the studio reads {', '.join(IMPORT_EXTENSIONS)})")
    if len(content) > MAX_UPLOAD:
        raise StudioError(f"{base}: {len(content)} bytes is more than the "
                          f"{MAX_UPLOAD // 2**20} MB an upload may have")
    if ext in GZIP_EXTENSIONS and bytes(content[:2]) == b"\x1f\x8b":
        content = gunzip_bounded(base, content, MAX_UPLOAD)
    stem = safe_stem(base)
    if workdir is not None:
        Path(workdir).mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=workdir, prefix=".upload-") as tmp:
        path = Path(tmp) / (stem + ext)
        path.write_bytes(bytes(content))
        try:
            yield path
        except StudioError:
            raise
        except ParseError as exc:
            line = f":{exc.line}" if exc.line else ""
            raise StudioError(f"{base}{line}: {exc.message}") from None
        except ManikinError as exc:
            raise StudioError(f"{base}: {str(exc).replace(str(path), base)}") from None
        except (ValueError, KeyError, IndexError, TypeError, UnicodeDecodeError,
                OverflowError) as exc:  # a reader's own failure on data it did not expect
            raise StudioError(f"{base}: cannot read this file ({exc})") from None


def gunzip_bounded(name: str, data: bytes, limit: int) -> bytes:
    """The gzip stream(s) in ``data`` decompressed, refusing (``StudioError``) as soon as the
    output passes ``limit`` bytes: never more than ``limit`` bytes are produced."""
    out, total = [], 0
    rest = bytes(data)
    while rest:
        d = zlib.decompressobj(wbits=31)
        chunk = rest
        while chunk:
            try:
                piece = d.decompress(chunk, limit + 1 - total)
            except zlib.error as exc:
                raise StudioError(f"{name}: corrupt gzip data ({exc})") from None
            total += len(piece)
            if total > limit:
                raise StudioError(f"{name}: expands to more than the {limit // 2**20} MB an "
                                  f"upload may have (gzip)")
            out.append(piece)
            chunk = d.unconsumed_tail
        if not d.eof:
            raise StudioError(f"{name}: truncated gzip data")
        rest = d.unused_data.lstrip(b"\0")
    return b"".join(out)


class UploadGuard:
    """Bounds on the uploads one client's panel receives, in front of viser's handlers.

    viser's ``GuiApi`` gathers the parts of each transfer in memory until every declared part
    has come. This guard takes its place as the receiver of ``FileTransferStartUpload`` and
    ``FileTransferPart`` for one ``client.gui`` and passes a transfer on only while it stays
    within bounds: declared size at most ``limit``, no more bytes than declared, one transfer at
    a time, a new part at least every ``stall`` seconds and ``min_rate`` bytes per second
    overall. A transfer out of bounds is dropped at once (its parts freed) and ``on_refused(
    message)`` tells the user. After an upload has been handed to the panel the button's value
    is cleared, so its bytes do not stay in memory.
    """

    def __init__(self, gui, *, limit: int = MAX_UPLOAD, stall: float = UPLOAD_STALL,
                 min_rate: float = UPLOAD_MIN_RATE, on_refused=None):
        from viser import _messages

        self.gui = gui
        self.limit = int(limit)
        self.stall = float(stall)
        self.min_rate = float(min_rate)
        self.on_refused = on_refused
        self.refusals: list[str] = []
        self._live: dict[str, dict] = {}
        self._lock = threading.Lock()
        self._wrapped: set[str] = set()
        iface = gui._websock_interface
        self._viser_start = gui._handle_file_transfer_start
        self._viser_part = gui._handle_file_transfer_part
        iface.unregister_handler(_messages.FileTransferStartUpload, self._viser_start)
        iface.unregister_handler(_messages.FileTransferPart, self._viser_part)
        iface.register_handler(_messages.FileTransferStartUpload, self._on_start)
        iface.register_handler(_messages.FileTransferPart, self._on_part)

    @property
    def in_flight(self) -> int:
        """Transfers being received (for tests)."""
        return len(self._live)

    def _refuse(self, why: str, transfer_uuid: str | None = None) -> None:
        if transfer_uuid is not None:
            with self._lock:
                self._live.pop(transfer_uuid, None)
            self.gui._current_file_upload_states.pop(transfer_uuid, None)
        self.refusals.append(why)
        if self.on_refused is not None:
            try:
                self.on_refused(why)
            except Exception:  # a client that left meanwhile
                pass

    def _on_start(self, client_id, message) -> None:
        name = Path(str(message.filename)).name or "upload"
        size, parts = int(message.size_bytes), int(message.part_count)
        if size > self.limit:
            return self._refuse(f"{name}: {size} bytes is more than the "
                                f"{self.limit // 2**20} MB an upload may have")
        if size < 0 or parts < 0 or parts > size or (size > 0 and parts == 0):
            return self._refuse(f"{name}: the browser sent a malformed upload "
                                f"({parts} parts for {size} bytes)")
        with self._lock:
            if self._live:
                busy = True
            else:
                busy = False
                now = time.monotonic()
                self._live[message.transfer_uuid] = {"name": name, "size": size, "got": 0,
                                                     "start": now, "last": now}
        if busy:
            return self._refuse(f"{name}: another upload is still being received; try again "
                                f"when it has finished")
        self._clear_value_after_use(message.source_component_uuid)
        self._viser_start(client_id, message)
        self._forget_if_done(message.transfer_uuid)

    def _on_part(self, client_id, message) -> None:
        with self._lock:
            live = self._live.get(message.transfer_uuid)
            if live is None:
                return  # unknown or already dropped: its bytes are discarded here
            live["got"] += len(message.content)
            live["last"] = time.monotonic()
            over = live["got"] > live["size"]
        if over:
            return self._refuse(f"{live['name']}: the browser sent more than the {live['size']} "
                                f"bytes it announced; upload dropped", message.transfer_uuid)
        self._viser_part(client_id, message)
        self._forget_if_done(message.transfer_uuid)

    def _forget_if_done(self, transfer_uuid: str) -> None:
        if transfer_uuid not in self.gui._current_file_upload_states:
            with self._lock:
                self._live.pop(transfer_uuid, None)

    def sweep(self, now: float | None = None) -> None:
        """Drop transfers that stalled or crawl (call every second or so)."""
        now = time.monotonic() if now is None else now
        with self._lock:
            late = []
            for tid, live in self._live.items():
                deadline = live["start"] + 60.0 + live["size"] / self.min_rate
                if now - live["last"] > self.stall or now > deadline:
                    late.append((tid, live))
        for tid, live in late:
            self._refuse(f"{live['name']}: the upload stopped before it was complete "
                         f"({live['got']} of {live['size']} bytes); dropped", tid)

    def _clear_value_after_use(self, button_uuid: str) -> None:
        """Wrap the upload button's callbacks so that its value (the file's bytes) is let go
        once they have run."""
        handle = self.gui._gui_input_handle_from_uuid.get(button_uuid)
        if handle is None or button_uuid in self._wrapped:
            return
        impl = handle._impl

        def releasing(cb):
            def run(event):
                try:
                    return cb(event)
                finally:
                    impl.value = None
            return run

        import inspect

        impl.update_cb = [cb if inspect.iscoroutinefunction(cb) else releasing(cb)
                          for cb in impl.update_cb]
        self._wrapped.add(button_uuid)
