"""Helpers of the batch tests: a corpus of real clips, a real Dask cluster on 127.0.0.1."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "data" / "bvh"

#: real captures with three skeletons and three units (CMU MotionBuilder names in CMU units,
#: CMU 3dsMax names in metres, PyMO names in inches)
SOURCES = ("cmu_12_01_walk", "cmu_131_03_maxfriendly_meters", "pymo_AV_8Walk_Meredith_HVHA_Rep1")


def truncated_bvh(src: Path, dst: Path, frames: int, start: int = 0) -> None:
    """A real BVH file cut to ``frames`` rows of motion from row ``start`` (header kept)."""
    lines = src.read_text().splitlines(keepends=True)
    for i, line in enumerate(lines):
        if line.strip().startswith("Frames:"):
            lines[i] = f"Frames: {frames}\n"
            body = i + 2  # after "Frame Time:"
            break
    dst.write_text("".join(lines[:body] + lines[body + start: body + start + frames]))


def make_corpus(folder: Path, repeats: int, frames: int = 12, corrupt: bool = True) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for k in range(repeats):
        for name in SOURCES:
            truncated_bvh(DATA / f"{name}.bvh", folder / f"{name}_{k:02d}.bvh", frames + k % 3,
                          start=7 * k)
    if corrupt:  # a real file with one damaged number in its motion data
        lines = (DATA / "fairmotion_sinusoidal.bvh").read_text().splitlines(keepends=True)
        lines[-5] = lines[-5].replace(lines[-5].split()[2], "1.0e", 1)
        (folder / "zz_corrupt.bvh").write_text("".join(lines))
    return folder


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or "dask"


class Cluster:
    """A ``dask scheduler`` and ``dask worker`` processes started for the tests."""

    def __init__(self, logs: Path):
        self.logs = logs
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: dict[str, subprocess.Popen] = {}
        self._start("scheduler", [DASK, "scheduler", "--host", "127.0.0.1", "--port",
                                  str(self.port), "--no-dashboard", "--idle-timeout", "600"])

    def _start(self, name, argv):
        log = open(self.logs / f"{name}.log", "wb")
        self.procs[name] = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, start_new_session=True)
        log.close()

    def add_worker(self, name: str, timeout: float = 60.0) -> None:
        """Start a worker process (no nanny: killing it kills the worker) and wait for it."""
        self._start(name, [DASK, "worker", self.address, "--host", "127.0.0.1",
                           "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", name,
                           "--death-timeout", "60"])
        self.wait_for(lambda info: any(w.get("name") == name
                                       for w in info["workers"].values()), timeout)

    def info(self):
        from distributed import Client

        with Client(self.address, timeout="20s") as c:
            return c.scheduler_info()

    def wait_for(self, cond, timeout: float) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            try:
                if cond(self.info()):
                    return
            except OSError:
                pass
            time.sleep(0.3)
        raise RuntimeError(f"dask cluster not ready; logs in {self.logs}")

    def worker_address(self, name: str) -> str:
        for addr, w in self.info()["workers"].items():
            if w.get("name") == name:
                return addr
        raise KeyError(name)

    def kill(self, name: str) -> None:
        proc = self.procs[name]
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)

    def close(self) -> None:
        procs = [p for p in reversed(list(self.procs.values())) if p.poll() is None]
        for proc in procs:  # workers first, then the scheduler; nothing of theirs is kept
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)
