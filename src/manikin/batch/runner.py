"""Run a batch job over many clips: in this process, on a local Dask cluster, or on a remote one.

``run_batch("fit", ["cmu/"], "fitted/")`` finds the clips, skips those whose outputs are already
complete (resume), and runs the rest as Dask tasks (``client.submit`` / ``as_completed``; Dask
reschedules the tasks of a worker that dies, and every task is idempotent), with a progress bar.
At the end it writes the tables ``summary.csv`` (one row per clip done, this run or before),
``failures.csv`` (clip, path, error: the reader's message) and, for ``stats``, ``stats.csv`` (every
clip's rows). Nothing is scheduled by hand: Dask does it.

Workers: ``scheduler="tcp://host:8786"`` uses that cluster; otherwise a
``distributed.LocalCluster`` of ``workers`` processes (default: the machine's cores), one thread
each, bound to 127.0.0.1; ``workers=0`` runs in this process without Dask.
"""

from __future__ import annotations

import glob
import logging
import os
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ManikinError
from ..io.formats import CLIP_FORMATS
from . import jobs as _jobs

#: extensions the batch reads from a folder (and ``convert`` writes)
CLIP_EXTENSIONS = CLIP_FORMATS

_OUTPUT_TABLES = ("summary.csv", "failures.csv", "stats.csv")


@dataclass
class BatchReport:
    """What ``run_batch`` did.

    clips: clips found; ran: clips processed in this run; skipped: already complete (resume);
    failed: failure records (``clip``, ``path``, ``error``); frames: frames processed in this run;
    seconds: wall time of the run (start of the engine included); workers: worker processes
    (0: this process); records: the records of every complete clip, sorted by clip.
    """

    job: str
    out: Path
    clips: int = 0
    ran: int = 0
    skipped: int = 0
    failed: list = field(default_factory=list)
    frames: int = 0
    seconds: float = 0.0
    workers: int = 0
    records: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failed

    @property
    def frames_per_second(self) -> float:
        return self.frames / self.seconds if self.seconds > 0 else 0.0


# ------------------------------------------------------------------------------ inputs
def collect_clips(inputs, out=None) -> list[tuple[str, Path]]:
    """``[(key, path)]`` of the clips named by ``inputs`` (files, folders, globs), sorted by key.

    A folder contributes every motion file below it (hidden files and the output folder
    excepted), keyed by its path below the folder without the extension (``walks/01_01``); a
    file or a glob match is keyed by its stem. Two clips with one key are an error.
    """
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    out_resolved = Path(out).resolve() if out is not None else None
    found: dict[str, Path] = {}

    def add(key: str, path: Path):
        if key in found and found[key].resolve() != path.resolve():
            raise ManikinError(f"two clips would share the output name {key!r}: {found[key]} "
                               f"and {path}; rename one or run them separately")
        found[key] = path

    for item in inputs:
        p = Path(item)
        if p.is_dir():
            for f in sorted(p.rglob("*")):
                rel = f.relative_to(p)
                if any(part.startswith(".") for part in rel.parts):
                    continue
                if not f.is_file() or f.suffix.lower() not in CLIP_EXTENSIONS:
                    continue
                if out_resolved is not None and out_resolved in f.resolve().parents:
                    continue
                add(rel.with_suffix("").as_posix(), f)
        elif p.is_file():
            add(p.stem, p)
        else:
            matches = sorted(glob.glob(str(item), recursive=True))
            files = [Path(m) for m in matches if Path(m).is_file()]
            if not files:
                raise ManikinError(f"{item}: no such file or folder, and no file matches it")
            for f in files:
                add(f.stem, f)
    return sorted(found.items())


# ------------------------------------------------------------------------------ progress
class Progress:
    """A one-line progress bar on stderr: clips done, frames per second, time left."""

    def __init__(self, job: str, total: int, enabled: bool = True, stream=None):
        self.job = job
        self.total = total
        self.enabled = enabled and total > 0
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.done = 0
        self.failed = 0
        self.frames = 0
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._printed_end = False

    def update(self, record: dict) -> None:
        self.done += 1
        if record.get("ok"):
            self.frames += int(record.get("frames", 0))
        else:
            self.failed += 1
        self.show()

    def line(self) -> str:
        dt = max(time.perf_counter() - self.t0, 1e-9)
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(24 * frac) + "." * (24 - int(24 * frac))
        left = dt / self.done * (self.total - self.done) if self.done else float("nan")
        eta = "--:--" if left != left else f"{int(left) // 60:d}:{int(left) % 60:02d}"
        fail = f"  {self.failed} failed" if self.failed else ""
        return (f"{self.job} [{bar}] {self.done}/{self.total} clips  "
                f"{self.frames / dt:,.0f} frames/s  {eta} left{fail}")

    def show(self, final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            self.stream.write("\r" + self.line() + ("\n" if final else ""))
            self.stream.flush()
        elif (final and not self._printed_end) or now - self._last >= 5.0 or (
                self.done == self.total and not self._printed_end):
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._last = now
            self._printed_end = self.done == self.total


# ------------------------------------------------------------------------------ engine
def _dask():
    try:
        import distributed
    except ImportError:  # pragma: no cover - depends on the install
        raise ManikinError("batch jobs on workers need Dask: pip install 'manikin[batch]' "
                           "(or run in this process with --workers 0)") from None
    return distributed


def start_client(workers: int | None = None, scheduler: str | None = None):
    """``(client, cluster)``: a client of ``scheduler``, or of a new local cluster of
    ``workers`` processes (``cluster`` is ``None`` for a remote scheduler)."""
    distributed = _dask()
    if scheduler:
        try:
            client = distributed.Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ManikinError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") \
                from None
        return client, None
    if workers is None:
        try:
            workers = len(os.sched_getaffinity(0))  # the cores this process may use
        except AttributeError:  # not on Linux
            workers = os.cpu_count() or 1
    n = max(1, int(workers))
    cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", scheduler_port=0,
                                       dashboard_address=None, silence_logs=logging.ERROR)
    return distributed.Client(cluster), cluster


def _failure_from_exception(job, key, path, exc) -> dict:
    return {"clip": key, "path": str(path), "job": job, "ok": False,
            "error": f"{type(exc).__name__}: {exc}", "error_type": type(exc).__name__}


def run_batch(job: str, inputs, out, *, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True, resume: bool = True,
              client=None, stream=None, **options) -> BatchReport:
    """Run ``job`` (``positions``, ``convert``, ``fit``, ``stats``) on every clip of ``inputs``.

    out: the output folder (created). workers / scheduler / client: where to run (see the module
    docstring; a given ``client`` is used as is and left open). resume: skip clips whose
    outputs are complete for the same options. options: the job's keyword arguments
    (``to``, ``scale``, ``up`` for convert; ``map``, ``scale``, ``up``, ``stature`` for fit and
    stats). Returns a ``BatchReport``; check ``report.ok``.
    """
    _jobs.check_job(job)
    options = {k: v for k, v in options.items() if v is not None}
    if job == "convert":
        to = str(options.get("to", "")).lower().lstrip(".")
        if not to:
            raise ManikinError("convert needs an output format: --to "
                               + "|".join(e[1:] for e in CLIP_EXTENSIONS))
        if "." + to not in CLIP_EXTENSIONS:
            raise ManikinError(f"--to {options['to']!r}: cannot write that format; writable: "
                               f"{', '.join(e[1:] for e in CLIP_EXTENSIONS)}")
        options["to"] = to
    if job in ("fit", "stats") and options.get("map") is not None:
        from .namemap import load_name_map

        load_name_map(options["map"])  # a bad map is one clear error, not one per clip
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ManikinError(f"--out {out}: is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    clips = collect_clips(inputs, out)
    report = BatchReport(job, out, clips=len(clips))
    done: dict[str, dict] = {}
    todo = []
    for key, path in clips:
        rec = _jobs.completed(out, key, job, options) if resume else None
        if rec is not None:
            done[key] = rec
        else:
            todo.append((key, path))
    report.skipped = len(done)
    bar = Progress(job, len(todo), progress, stream)
    failures = []

    def collect(rec):
        bar.update(rec)
        if rec.get("ok"):
            done[rec["clip"]] = rec
            report.frames += int(rec.get("frames", 0))
        else:
            failures.append(rec)

    # largest files first: the last tasks are short, so workers finish together
    todo.sort(key=lambda kp: -kp[1].stat().st_size)
    if todo and workers == 0 and scheduler is None and client is None:
        report.workers = 0
        for key, path in todo:
            collect(_jobs.run_clip(job, str(path), str(out), key, options))
    elif todo:
        own = client is None
        cluster = None
        if own:
            client, cluster = start_client(workers, scheduler)
        try:
            report.workers = len(client.scheduler_info().get("workers", {}))
            distributed = _dask()
            token = uuid.uuid4().hex[:8]
            futures = {}
            for key, path in todo:
                fut = client.submit(_jobs.run_clip, job, str(path), str(out), key, options,
                                    key=f"manikin-{job}-{token}-{key}", pure=False, retries=1)
                futures[fut] = (key, path)
            for fut in distributed.as_completed(list(futures)):
                key, path = futures[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # the engine gave up on it (e.g. KilledWorker)
                    rec = _failure_from_exception(job, key, path, exc)
                collect(rec)
                fut.release()
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    bar.show(final=True)
    report.ran = len(todo)
    report.failed = sorted(failures, key=lambda r: r["clip"])
    report.records = [done[k] for k in sorted(done)]
    write_tables(job, out, report.records, report.failed)
    report.seconds = time.perf_counter() - t0
    return report


def write_tables(job: str, out, records: list, failures: list) -> None:
    """``summary.csv``, ``failures.csv`` (and ``stats.csv`` for ``stats``), atomically."""
    out = Path(out)
    _jobs.atomic_write_text(out / "summary.csv",
                            _jobs.csv_text(_jobs.SUMMARY_COLUMNS[job],
                                           [r["row"] for r in records]))
    _jobs.atomic_write_text(out / "failures.csv",
                            _jobs.csv_text(("clip", "path", "error"), failures))
    if job == "stats":
        parts = [_jobs.csv_text(_jobs.STATS_COLUMNS, [])]
        for r in records:
            text = (out / Path(r["clip"]).parent / r["outputs"][0]).read_text("utf-8")
            parts.append(text.split("\n", 1)[1])
        _jobs.atomic_write_text(out / "stats.csv", "".join(parts))
