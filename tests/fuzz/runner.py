"""Run mutated inputs through a reader and count what happens.

Each input ends as: loaded (and every value finite, FK included), ``ParseError`` / other
``ManikinError``, or a failure: another exception, a non-finite value in what loaded, more than
``slow`` seconds of CPU time (CPU, not wall clock: the machine is shared), or more than
``memory_mb`` of new memory (``MemoryError`` under an address-space limit). Failures are saved
as reproducer files with a ``.txt`` note next to them.
"""

from __future__ import annotations

import hashlib
import random
import resource
import signal
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .corpus import EXTENSIONS, seeds
from .mutate import mutate

READERS = tuple(EXTENSIONS)


class _Timeout(BaseException):
    pass


def _alarm(signum, frame):
    raise _Timeout


def read(reader: str, path: Path):
    """Load ``path`` with the reader under test."""
    if reader == "project":
        from manikin.studio.persistence import load_project
        from manikin.studio.state import StudioState

        st = StudioState()
        load_project(st, path.parent)
        return st
    from manikin.io.formats import load

    return load(path)


def non_finite(obj) -> str | None:
    """What in a loaded object is not finite (``None`` if everything is)."""
    from manikin.kinematics import forward_kinematics
    from manikin.motion import Motion
    from manikin.skeleton import Skeleton

    if isinstance(obj, Skeleton):
        obj = obj.rest_pose()
        arrays = {"offsets": None}
        rot, root, tr = obj.rotations[None], obj.root_position[None], None
        sk = None
    elif isinstance(obj, Motion):
        sk, rot, root, tr = obj.skeleton, obj.rotations, obj.root_positions, obj.translations
        arrays = {"rotations": rot, "root_positions": root, "translations": tr,
                  "offsets": sk.offsets, "frame_time": np.array([obj.frame_time])}
        for name, a in arrays.items():
            if a is not None and not np.all(np.isfinite(a)):
                return name
        if not obj.frame_time > 0:
            return "frame_time"
        _, p = forward_kinematics(sk, rot, root, tr)
        if not np.all(np.isfinite(p)):
            return "forward kinematics positions"
        return None
    else:  # a studio state
        for fig in obj.figures():
            for name in ("rotations", "root_position", "translations"):
                a = getattr(fig.pose, name)
                if a is not None and not np.all(np.isfinite(a)):
                    return f"figure {fig.id} pose {name}"
            _, p = forward_kinematics(fig.skeleton, fig.pose.rotations, fig.pose.root_position,
                                      fig.pose.translations)
            if not np.all(np.isfinite(p)):
                return f"figure {fig.id} forward kinematics"
        return None
    return None


@dataclass
class Report:
    reader: str
    tried: int = 0
    loaded: int = 0
    parse_errors: int = 0
    other_manikin_errors: int = 0
    failures: list = field(default_factory=list)  # (kind, detail, reproducer path)
    slow: int = 0
    memory: int = 0
    seconds: float = 0.0
    slowest: float = 0.0

    def line(self) -> str:
        return (f"{self.reader:8s} tried {self.tried:7d}  loaded {self.loaded:7d}  "
                f"ParseError {self.parse_errors:7d}  other ManikinError "
                f"{self.other_manikin_errors:5d}  other exceptions "
                f"{sum(1 for f in self.failures if f[0] == 'exception'):4d}  non-finite "
                f"{sum(1 for f in self.failures if f[0] == 'non-finite'):3d}  over 2 s "
                f"{self.slow:3d}  over memory {self.memory:3d}  slowest {self.slowest:.2f} s CPU  "
                f"({self.seconds:.0f} s)")


def _address_space_limit(memory_mb: float) -> None:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[0])
    now = pages * resource.getpagesize()
    limit = now + int(memory_mb * 2**20)
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def run(reader: str, count: int, seed: int = 0, *, small: bool = True, out: Path | None = None,
        slow: float = 2.0, hard_timeout: float = 20.0, memory_mb: float | None = None,
        on_failure=None) -> Report:
    """``count`` mutated inputs for ``reader`` from seed ``seed``."""
    from manikin.errors import ManikinError, ParseError

    pool = seeds(small)[reader]
    if not small:
        pool = pool + seeds(True)[reader] * 3  # real files in full, and many quick ones
    rep = Report(reader)
    rng = random.Random(f"{reader}-{seed}")
    ext = EXTENSIONS[reader]
    if memory_mb is not None:
        _address_space_limit(memory_mb)
    old = signal.signal(signal.SIGPROF, _alarm)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(dir="/dev/shm" if Path("/dev/shm").is_dir() else None) as tmp:
        folder = Path(tmp)
        path = folder / ("scene.json" if reader == "project" else "input" + ext)
        try:
            for i in range(count):
                name, base = pool[rng.randrange(len(pool))]
                data = mutate(reader, base, rng)
                path.write_bytes(data)
                rep.tried += 1
                kind, detail = None, ""
                t0 = time.process_time()
                signal.setitimer(signal.ITIMER_PROF, hard_timeout)
                try:
                    obj = read(reader, path)
                    bad = non_finite(obj)
                    if bad:
                        kind, detail = "non-finite", f"loaded with non-finite {bad}"
                    else:
                        rep.loaded += 1
                except ParseError:
                    rep.parse_errors += 1
                except ManikinError:
                    rep.other_manikin_errors += 1
                except _Timeout:
                    kind, detail = "slow", f"over {hard_timeout} s CPU (stopped)"
                except MemoryError:
                    kind, detail = "memory", f"MemoryError (over {memory_mb} MB)"
                    rep.memory += 1
                except RecursionError:
                    kind, detail = "exception", "RecursionError"
                except Exception as exc:  # noqa: BLE001 - what the fuzzer is looking for
                    tb = traceback.extract_tb(exc.__traceback__)[-1]
                    kind = "exception"
                    detail = (f"{type(exc).__name__}: {str(exc)[:200]} at "
                              f"{Path(tb.filename).name}:{tb.lineno}")
                finally:
                    signal.setitimer(signal.ITIMER_PROF, 0)
                took = time.process_time() - t0
                rep.slowest = max(rep.slowest, took)
                if took > slow and kind is None:
                    kind, detail = "slow", f"{took:.2f} s CPU"
                if kind == "slow":
                    rep.slow += 1
                if kind is not None:
                    saved = None
                    if out is not None:
                        out.mkdir(parents=True, exist_ok=True)
                        h = hashlib.sha1(data).hexdigest()[:10]
                        saved = out / f"{reader}-{h}{ext}"
                        saved.write_bytes(data)
                        saved.with_suffix(saved.suffix + ".txt").write_text(
                            f"reader {reader}, seed file {name}, run seed {seed}, input {i}\n"
                            f"{kind}: {detail}\n")
                    rep.failures.append((kind, detail, saved))
                    if on_failure is not None:
                        on_failure(rep, kind, detail, saved)
        finally:
            signal.signal(signal.SIGPROF, old)
    rep.seconds = time.perf_counter() - start
    return rep
