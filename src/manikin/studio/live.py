"""Live avatars: figures driven from outside by tracker points, solved by the natural IK.

A tracker message names a figure and gives some of its tracker points (``TRACKERS``: the head
and both hands, optionally the pelvis and the feet), each a position ``p`` (metres, +Y up,
relative to the figure's spot in the scene) and optionally an orientation ``q`` (wxyz, the
joint's world rotation; identity is the rest pose's, facing +Z). ``parse_message`` checks every
field; ``LiveDriver.post`` keeps the newest message per figure and a solver thread turns each
into a pose by ``manikin.solve_ik`` (the natural method on H-Anim humanoids, from the figure's
current pose: the previous answer), so a sender faster than the solve never builds a queue: the
messages in between are dropped (``LiveDriver.coalesced``). The pose goes into the studio's
state like any edit, and the render thread pushes it to every browser.

Entry points: ``Studio.drive`` (Python), the websocket path ``/drive`` on the studio's own port
(``drive_socket``: the gate's token, Origin and Host checks apply to it as to the page) and
``manikin studio --drive FILE.csv`` (``load_tracker_csv``, ``Replayer``: recorded points at their
recorded rate, looping). Formats: ``docs/studio.md``, *Live avatars*.
"""

from __future__ import annotations

import json
import math
import threading
import time as _time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParseError
from .state import StudioError

#: tracker name -> the H-Anim joint it gives (head: the skull base on top of the neck; hands:
#: the wrists; pelvis: the root; feet: the ankles)
TRACKERS = {"head": "skullbase", "lhand": "l_radiocarpal", "rhand": "r_radiocarpal",
            "pelvis": "humanoid_root", "lfoot": "l_talocrural", "rfoot": "r_talocrural"}
#: trackers every message must give (a VR headset and two controllers)
REQUIRED = ("head", "lhand", "rhand")
#: the largest message accepted (bytes of JSON); a message with all six trackers is ~600
MAX_MESSAGE = 8192
#: tracker coordinates beyond this distance (metres) from the figure's spot are refused
MAX_DISTANCE = 100.0
#: the IK options of a live solve (``manikin.solve_ik``): the pelvis moves, the feet are free
#: unless tracked, joints no tracker needs drift to the pose prior's mean, 1 mm is close enough
SOLVE_OPTIONS = {"move_root": True, "pin_feet": False, "posture": "prior", "tolerance": 1e-3}
#: recordings (``load_tracker_csv``): at most this many rows (4.6 h at 60 Hz) and bytes
MAX_ROWS = 1_000_000
MAX_CSV_BYTES = 64 * 2**20
MESSAGE_FIELDS = ("figure", "trackers", "t")


class DriveError(StudioError):
    """A tracker message that cannot be used; the message names the field
    (``trackers/head/p: ...``)."""


@dataclass(frozen=True)
class TrackerFrame:
    """One checked message: ``figure``, ``positions`` ``{tracker: (3,)}``, ``orientations``
    ``{tracker: (4,) unit wxyz}`` (only the trackers that gave one), ``time`` (the sender's,
    seconds, or ``None``) and ``received`` (``time.perf_counter()`` on arrival)."""

    figure: str
    positions: dict
    orientations: dict
    time: float | None
    received: float


@dataclass(frozen=True)
class LiveStatus:
    """The last solve of a driven figure: the sender's ``time``, the seconds from arrival to the
    stored pose (``latency``) and spent in the solver (``solve``), the largest tracker position
    error (metres, in the figure's frame), whether the solver converged, and counts."""

    time: float | None
    latency: float
    solve: float
    error: float
    converged: bool
    solved: int
    coalesced: int


# ---- checking messages --------------------------------------------------------------------
def _numbers(value, n: int, where: str) -> np.ndarray:
    if (not isinstance(value, list | tuple | np.ndarray) or len(value) != n
            or not all(isinstance(v, int | float | np.number) and not isinstance(v, bool)
                       for v in value)):
        shown = repr(value)
        raise DriveError(f"{where}: expected {n} numbers, got "
                         f"{shown if len(shown) <= 60 else shown[:57] + '...'}")
    a = np.array(value, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise DriveError(f"{where}: expected finite numbers, got {a.tolist()}")
    return a


def _tracker(name: str, value, where: str) -> tuple[np.ndarray, np.ndarray | None]:
    if not isinstance(value, dict):
        raise DriveError(f"{where}: expected {{\"p\": [x, y, z], \"q\": [w, x, y, z]}}, got "
                         f"{type(value).__name__}")
    extra = set(value) - {"p", "q"}
    if extra:
        raise DriveError(f"{where}: unknown field {sorted(map(str, extra))[0]!r} (a tracker "
                         f"has \"p\" and optionally \"q\")")
    if "p" not in value:
        raise DriveError(f"{where}/p: missing (the tracker's position [x, y, z] in metres)")
    p = _numbers(value["p"], 3, f"{where}/p")
    if np.abs(p).max() > MAX_DISTANCE:
        raise DriveError(f"{where}/p: {p.tolist()} is more than {MAX_DISTANCE:g} m from the "
                         f"figure's spot")
    q = None
    if value.get("q") is not None:
        q = _numbers(value["q"], 4, f"{where}/q")
        norm = float(np.linalg.norm(q))
        if norm < 1e-6:
            raise DriveError(f"{where}/q: a zero quaternion is no rotation")
        q = q / norm
    return p, q


def check_trackers(trackers, where: str = "trackers"):
    """``(positions, orientations)`` from ``{tracker: {"p": [x, y, z], "q": [w, x, y, z]}}``
    (``q`` optional), every name and number checked; raises ``DriveError``."""
    if not isinstance(trackers, dict) or not trackers:
        raise DriveError(f"{where}: expected an object of trackers "
                         f"({', '.join(TRACKERS)}), got "
                         f"{type(trackers).__name__ if trackers != {} else 'none'}")
    positions, orientations = {}, {}
    for name, value in trackers.items():
        if name not in TRACKERS:
            raise DriveError(f"{where}: unknown tracker {str(name)[:40]!r}; trackers: "
                             f"{', '.join(TRACKERS)}")
        p, q = _tracker(name, value, f"{where}/{name}")
        positions[name] = p
        if q is not None:
            orientations[name] = q
    missing = [n for n in REQUIRED if n not in positions]
    if missing:
        raise DriveError(f"{where}: missing {', '.join(missing)} (every message gives "
                         f"{', '.join(REQUIRED)})")
    return positions, orientations


def check_time(value, where: str = "t") -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise DriveError(f"{where}: expected a number of seconds, got {type(value).__name__}")
    t = float(value)
    if not math.isfinite(t):
        raise DriveError(f"{where}: expected a finite number, got {value!r}")
    return t


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def parse_message(raw) -> dict:
    """The JSON object of one network message (``str`` or UTF-8 ``bytes``), bounded and
    checked for shape: ``{"figure": str, "trackers": {...}, "t": number}`` (``t`` optional).
    Raises ``DriveError``; the trackers are checked by ``check_trackers``."""
    if isinstance(raw, bytes | bytearray | memoryview):
        raw = bytes(raw)
        if len(raw) > MAX_MESSAGE:
            raise DriveError(f"message of {len(raw)} bytes: at most {MAX_MESSAGE}")
        try:
            raw = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise DriveError("message: not UTF-8 text") from None
    if not isinstance(raw, str):
        raise DriveError(f"message: expected JSON text, got {type(raw).__name__}")
    if len(raw) > MAX_MESSAGE:
        raise DriveError(f"message of {len(raw)} characters: at most {MAX_MESSAGE}")
    try:
        msg = json.loads(raw, parse_constant=_no_constant)
    except RecursionError:
        raise DriveError("message: nested too deeply") from None
    except ValueError as exc:
        raise DriveError(f"message: not JSON ({exc})") from None
    if not isinstance(msg, dict):
        raise DriveError(f"message: expected a JSON object {{\"figure\": ..., \"trackers\": "
                         f"...}}, got {type(msg).__name__}")
    extra = [k for k in msg if k not in MESSAGE_FIELDS]
    if extra:
        raise DriveError(f"message: unknown field {str(extra[0])[:40]!r}; fields: "
                         f"{', '.join(MESSAGE_FIELDS)}")
    if "figure" not in msg or "trackers" not in msg:
        raise DriveError("message: needs \"figure\" and \"trackers\"")
    if not isinstance(msg["figure"], str):
        raise DriveError(f"figure: expected a figure id (a string), got "
                         f"{type(msg['figure']).__name__}")
    return msg


# ---- the tracker frame -> the figure's own frame -------------------------------------------
def tracker_targets(fig, positions: dict, orientations: dict) -> dict:
    """``{joint: Target}`` in ``fig``'s own units and frame from tracker points relative to its
    spot (``Figure.placement``): ``Figure.drawing`` undone but for its offset."""
    from ..ik.targets import Target
    from .drawing import Placement

    here = Placement(fig.drawing.scale, fig.drawing.rotation)  # points are from the spot
    out = {}
    for name in TRACKERS:  # one order whatever the sender's: the solver's chains are cached
        if name not in positions:
            continue
        p, q = positions[name], orientations.get(name)
        out[TRACKERS[name]] = Target(
            position=here.to_figure(p),
            orientation=None if q is None else here.turn_to_figure(q))
    return out


def check_drivable(fig, trackers) -> None:
    """Raise ``DriveError`` unless ``fig`` has the joint of every tracker named."""
    names = set(fig.skeleton.names)
    for t in trackers:
        if TRACKERS[t] not in names:
            raise DriveError(f"figure {fig.id!r} has no joint {TRACKERS[t]} for tracker {t}: "
                             f"only H-Anim humanoids can be driven by trackers")


def drive_target(state, recording, figure: str | None = None) -> str:
    """The id of the figure a recording drives: ``figure`` (checked) or the first one that has
    the joints of every tracker recorded; raises ``DriveError``."""
    if figure is not None:
        try:
            fig = state.figure(figure)
        except StudioError as exc:
            raise DriveError(f"--drive-figure: {exc}") from None
        check_drivable(fig, recording.positions)
        return fig.id
    for fig in state.figures():
        try:
            check_drivable(fig, recording.positions)
        except DriveError:
            continue
        return fig.id
    raise DriveError("--drive: no figure in the scene can be driven by trackers (H-Anim "
                     "humanoids only); load one or drop --no-family")


# ---- the driver: newest message per figure, one solver thread ------------------------------
class LiveDriver:
    """Solves tracker messages into poses of ``state``'s figures, the newest first.

    ``post`` checks a message and keeps it as its figure's pending one (replacing an unsolved
    older one: ``coalesced`` counts those); the ``start``-ed thread solves pending messages as
    fast as it can, each from the figure's current pose, and stores the pose with
    ``StudioState.set_pose`` (as the server: no one's undo step). ``status(figure)`` tells how
    the last one went. Thread-safe.
    """

    def __init__(self, state, *, on_error=None):
        self.state = state
        self.on_error = on_error  # called with (figure, message) when a solve fails
        self.received = 0
        self.coalesced = 0
        self.solved = 0
        self.rejected = 0
        self.last_error = ""
        self._pending: dict[str, TrackerFrame] = {}
        self._status: dict[str, LiveStatus] = {}
        self._cond = threading.Condition()
        self._stopping = False
        self._thread: threading.Thread | None = None

    # ---- sending --------------------------------------------------------------------------
    def frame(self, figure, trackers, time=None) -> TrackerFrame:
        """A checked ``TrackerFrame``; raises ``DriveError`` naming what is wrong."""
        if not isinstance(figure, str):
            raise DriveError(f"figure: expected a figure id (a string), got "
                             f"{type(figure).__name__}")
        positions, orientations = check_trackers(trackers)
        t = check_time(time)
        try:
            fig = self.state.figure(figure)
        except StudioError as exc:
            raise DriveError(str(exc)) from None
        check_drivable(fig, positions)
        return TrackerFrame(figure, positions, orientations, t, _time.perf_counter())

    def post(self, figure, trackers, time=None) -> TrackerFrame:
        """Check a message and make it the figure's next pose to solve (non-blocking)."""
        try:
            frame = self.frame(figure, trackers, time)
        except DriveError as exc:
            self.reject(exc)
            raise
        with self._cond:
            self.received += 1
            if frame.figure in self._pending:
                self.coalesced += 1
            self._pending[frame.figure] = frame
            self._cond.notify()
        return frame

    def post_json(self, raw) -> TrackerFrame:
        """``post`` for one network message (JSON text; see ``parse_message``)."""
        try:
            msg = parse_message(raw)
        except DriveError as exc:
            self.reject(exc)
            raise
        return self.post(msg["figure"], msg["trackers"], msg.get("t"))

    def reject(self, exc: DriveError) -> None:
        """Count a message turned away (``rejected``, ``last_error``)."""
        with self._cond:
            self.rejected += 1
            self.last_error = str(exc)

    def status(self, figure: str) -> LiveStatus | None:
        with self._cond:
            return self._status.get(figure)

    # ---- solving ---------------------------------------------------------------------------
    def solve(self, frame: TrackerFrame):
        """Solve one frame from the figure's current pose and store the pose; returns the
        ``IKResult``."""
        from ..ik.solve import solve_ik

        fig = self.state.figure(frame.figure)
        check_drivable(fig, frame.positions)
        targets = tracker_targets(fig, frame.positions, frame.orientations)
        t0 = _time.perf_counter()
        result = solve_ik(fig.skeleton, fig.pose, targets, **SOLVE_OPTIONS)
        t1 = _time.perf_counter()
        self.state.set_pose(frame.figure, result.pose)
        done = _time.perf_counter()
        err = float(np.max(result.position_errors)) * fig.drawing.scale
        with self._cond:
            self.solved += 1
            self._status[frame.figure] = LiveStatus(frame.time, done - frame.received, t1 - t0,
                                                    err, bool(result.converged), self.solved,
                                                    self.coalesced)
        return result

    def solve_pending(self) -> int:
        """Solve every pending message now (the newest per figure); returns how many."""
        with self._cond:
            frames, self._pending = list(self._pending.values()), {}
        for frame in frames:
            try:
                self.solve(frame)
            except Exception as exc:  # a figure removed meanwhile, a solver failure: report
                msg = f"figure {frame.figure!r}: {exc}"
                with self._cond:
                    self.last_error = msg
                if self.on_error is not None:
                    self.on_error(frame.figure, msg)
        return len(frames)

    def _loop(self) -> None:
        while True:
            with self._cond:
                while not self._pending and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
            self.solve_pending()

    def start(self) -> LiveDriver:
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="manikin-live",
                                            daemon=True)
            self._thread.start()
        return self

    def stop(self) -> None:
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=5)


# ---- the websocket path ---------------------------------------------------------------------
DRIVE_PATH = "/drive"


def drive_socket(driver: LiveDriver):
    """The handler of websocket connections to ``DRIVE_PATH`` (after the gate let them in):
    each text message is a tracker message; a message that cannot be used is answered with
    ``{"error": "..."}`` and changes nothing; the connection stays open."""

    async def handler(connection) -> None:
        from websockets.exceptions import ConnectionClosed

        try:
            async for raw in connection:
                try:
                    if not isinstance(raw, str):
                        exc = DriveError("message: send JSON as a text message, not binary")
                        driver.reject(exc)
                        raise exc
                    driver.post_json(raw)
                except DriveError as exc:
                    await connection.send(json.dumps({"error": str(exc)}))
        except ConnectionClosed:  # the sender went away, cleanly or not
            pass

    return handler


# ---- recordings -----------------------------------------------------------------------------
@dataclass(frozen=True)
class TrackerRecording:
    """Recorded tracker points: ``times (T,)`` seconds, strictly increasing;
    ``positions {tracker: (T, 3)}``; ``orientations {tracker: (T, 4)}`` (unit wxyz, only for
    trackers recorded with one); ``source``: where it came from (the file)."""

    times: np.ndarray
    positions: dict
    orientations: dict
    source: str = ""

    def __len__(self) -> int:
        return len(self.times)

    @property
    def period(self) -> float:
        """Seconds of one loop: the recording's span plus one median frame interval."""
        if len(self.times) < 2:
            return 1.0 / 60.0
        return float(self.times[-1] - self.times[0] + np.median(np.diff(self.times)))

    def trackers(self, i: int) -> dict:
        """Row ``i`` as a tracker message's ``trackers`` object."""
        out = {}
        for name, p in self.positions.items():
            out[name] = {"p": p[i]}
            if name in self.orientations:
                out[name]["q"] = self.orientations[name][i]
        return out


AXES = ("x", "y", "z")
QUAT = ("qw", "qx", "qy", "qz")


def _columns(header: list[str], path: str, line: int) -> dict:
    """``{tracker: (position columns, orientation columns or None)}`` from the header."""
    seen: dict[str, int] = {}
    for i, name in enumerate(header):
        if name in seen:
            raise ParseError(f"column {name!r} appears twice", path, line)
        seen[name] = i
    if "t" not in seen:
        raise ParseError("no 't' column (seconds)", path, line)
    out = {}
    used = {"t"}
    for tracker in TRACKERS:
        pos = [f"{tracker}_{a}" for a in AXES]
        ori = [f"{tracker}_{a}" for a in QUAT]
        have_p = [c in seen for c in pos]
        have_q = [c in seen for c in ori]
        if any(have_p) and not all(have_p):
            raise ParseError(f"tracker {tracker}: needs all of {', '.join(pos)}", path, line)
        if any(have_q) and not all(have_q):
            raise ParseError(f"tracker {tracker}: needs all of {', '.join(ori)}", path, line)
        if all(have_q) and not all(have_p):
            raise ParseError(f"tracker {tracker}: an orientation without {', '.join(pos)}",
                             path, line)
        if all(have_p):
            out[tracker] = ([seen[c] for c in pos], [seen[c] for c in ori] if all(have_q)
                            else None)
            used |= set(pos) | (set(ori) if all(have_q) else set())
    unknown = [c for c in header if c not in used]
    if unknown:
        raise ParseError(f"unknown column {unknown[0]!r}; columns are t and "
                         f"<tracker>_x/_y/_z[/_qw/_qx/_qy/_qz] for trackers "
                         f"{', '.join(TRACKERS)}", path, line)
    missing = [t for t in REQUIRED if t not in out]
    if missing:
        raise ParseError(f"missing tracker {', '.join(missing)} (a recording gives "
                         f"{', '.join(REQUIRED)})", path, line)
    return out


def load_tracker_csv(path) -> TrackerRecording:
    """Read a recording: comment lines starting with ``#`` first, then a header ``t,
    head_x, head_y, head_z[, head_qw, head_qx, head_qy, head_qz], lhand_x, ...`` (any order) and
    one row of numbers per frame. Raises ``ParseError`` naming the file, line and column."""
    p = Path(path)
    name = str(path)
    try:
        size = p.stat().st_size
        if not p.is_file():
            raise ParseError("not a regular file", name)
        if size > MAX_CSV_BYTES:
            raise ParseError(f"{size} bytes: a recording may have at most {MAX_CSV_BYTES}",
                             name)
        with open(p, "rb") as fh:
            data = fh.read(MAX_CSV_BYTES + 1)
    except OSError as exc:
        raise ParseError(exc.strerror or str(exc), name) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ParseError(f"not UTF-8 text (byte {exc.start})", name) from None
    lines = text.splitlines()
    k = 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        k += 1
    if k == len(lines):
        raise ParseError("no header line (t, head_x, head_y, ...)", name)
    header = [c.strip() for c in lines[k].split(",")]
    cols = _columns(header, name, k + 1)
    rows = []
    for i in range(k + 1, len(lines)):
        s = lines[i].strip()
        if not s or s.startswith("#"):
            continue
        cells = s.split(",")
        if len(cells) != len(header):
            raise ParseError(f"{len(cells)} values, the header has {len(header)}", name, i + 1)
        row = []
        for c, cell in zip(header, cells, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise ParseError(f"column {c}: {cell.strip()[:30]!r} is not a number", name,
                                 i + 1) from None
            if not math.isfinite(v):
                raise ParseError(f"column {c}: {cell.strip()} is not finite", name, i + 1)
            row.append(v)
        rows.append((i + 1, row))
        if len(rows) > MAX_ROWS:
            raise ParseError(f"more than {MAX_ROWS} rows", name, i + 1)
    if not rows:
        raise ParseError("no rows after the header", name)
    table = np.array([r for _, r in rows], dtype=np.float64)
    line_of = [n for n, _ in rows]
    times = table[:, header.index("t")]
    bad = np.flatnonzero(np.diff(times) <= 0)
    if len(bad):
        r = int(bad[0]) + 1
        raise ParseError(f"t = {times[r]:g} s does not come after {times[r - 1]:g} s (times must "
                         f"increase)", name, line_of[r])
    positions, orientations = {}, {}
    for tracker, (pc, qc) in cols.items():
        pos = table[:, pc]
        far = np.flatnonzero(np.abs(pos).max(axis=1) > MAX_DISTANCE)
        if len(far):
            raise ParseError(f"tracker {tracker}: {pos[far[0]].tolist()} is more than "
                             f"{MAX_DISTANCE:g} m from the figure's spot", name,
                             line_of[int(far[0])])
        positions[tracker] = pos
        if qc is not None:
            q = table[:, qc]
            norm = np.linalg.norm(q, axis=1)
            zero = np.flatnonzero(norm < 1e-6)
            if len(zero):
                raise ParseError(f"tracker {tracker}: zero quaternion", name,
                                 line_of[int(zero[0])])
            orientations[tracker] = q / norm[:, None]
    return TrackerRecording(times, positions, orientations, name)


def save_tracker_csv(path, recording: TrackerRecording, comments=(), digits: int = 5) -> None:
    """Write ``recording`` in ``load_tracker_csv``'s format (atomically), ``comments`` as
    ``#`` lines first."""
    from .._files import atomic_write_text

    header = ["t"]
    blocks = [recording.times[:, None]]
    for tracker in TRACKERS:
        if tracker not in recording.positions:
            continue
        header += [f"{tracker}_{a}" for a in AXES]
        blocks.append(recording.positions[tracker])
        if tracker in recording.orientations:
            header += [f"{tracker}_{a}" for a in QUAT]
            blocks.append(recording.orientations[tracker])
    table = np.concatenate(blocks, axis=1)
    out = [f"# {c}" for c in comments] + [",".join(header)]
    out += [",".join(f"{v:.{digits}f}".rstrip("0").rstrip(".") if v != 0 else "0"
                     for v in row) for row in table]
    atomic_write_text(path, "\n".join(out) + "\n")


class Replayer:
    """Plays a ``TrackerRecording`` into a ``LiveDriver`` for ``figure`` at its recorded rate,
    looping, on its own thread (``start`` / ``stop``). When the thread falls behind it skips to
    the row due now rather than playing late rows (live, not a queue)."""

    def __init__(self, driver: LiveDriver, figure: str, recording: TrackerRecording):
        driver.frame(figure, recording.trackers(0), 0.0)  # the figure can take these trackers
        self.driver = driver
        self.figure = figure
        self.recording = recording
        self.sent = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _loop(self) -> None:
        rec = self.recording
        rel = rec.times - rec.times[0]
        period = rec.period
        t0 = _time.perf_counter()
        last = -1
        while not self._stop.is_set():
            elapsed = _time.perf_counter() - t0
            loop, within = divmod(elapsed, period)
            i = int(np.searchsorted(rel, within, side="right")) - 1
            key = int(loop) * len(rel) + i
            if key != last:
                last = key
                try:
                    self.driver.post(self.figure, rec.trackers(i), loop * period + rel[i])
                    self.sent += 1
                except DriveError as exc:  # the figure was removed: stop replaying
                    self.driver.last_error = f"replay stopped: {exc}"
                    return
            nxt = i + 1
            due = (loop * period + (rel[nxt] if nxt < len(rel) else period))
            self._stop.wait(max(0.0, due - (_time.perf_counter() - t0)))

    def start(self) -> Replayer:
        self._thread = threading.Thread(target=self._loop, name="manikin-replay", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
