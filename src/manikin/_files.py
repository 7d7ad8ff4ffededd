"""Atomic file writes shared by every writer: readers see the old file or the whole new one.

A temporary file in the target's folder (so ``os.replace`` stays on one file system), written,
flushed and fsynced, given the permissions a plain ``open(path, "w")`` would give (``0o666``
less the umask; ``mkstemp`` alone would leave ``0o600``), then renamed over the target. On any
error the temporary file is removed and the target is untouched.
"""

from __future__ import annotations

import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_save", "file_mode"]

_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    try:  # Linux: read it without changing it
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:  # elsewhere: set and restore (the lock keeps our threads consistent)
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a new file gets from ``open(..., "w")`` under the current umask."""
    return 0o666 & ~_umask()


def _temporary(path: Path) -> tuple[int, str]:
    # same folder, same suffix (writers that pick the format by extension still work)
    return tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}",
                            dir=path.parent)


def _finish(tmp: str, path: Path) -> None:
    os.chmod(tmp, file_mode())
    os.replace(tmp, path)


def _discard(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (parent folders are created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temporary(path)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        _finish(tmp, path)
    except BaseException:
        _discard(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` as UTF-8 with ``\\n`` line ends to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_save(path, writer: Callable[[Path], object]) -> None:
    """Call ``writer(tmp)`` with a temporary path next to ``path`` (same suffix), then fsync and
    rename it over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temporary(path)
    os.close(fd)
    try:
        writer(Path(tmp))
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        _finish(tmp, path)
    except BaseException:
        _discard(tmp)
        raise
