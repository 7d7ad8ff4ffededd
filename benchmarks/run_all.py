"""Run every benchmark area (``benchmarks/<area>.py`` with a ``main(write=...)``) and update
docs/benchmarks.md. ``python benchmarks/run_all.py [AREA ...] [--no-write]``."""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

AREAS = ("rotations", "fk", "mujoco_fk", "ik", "sparse_ik", "studio", "studio_live", "batch",
         "retarget")


def main() -> int:
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    write = "--no-write" not in sys.argv
    for area in args or AREAS:
        if not (HERE / f"{area}.py").exists():
            print(f"(no benchmarks/{area}.py yet)")
            continue
        print(f"\n=== benchmarks/{area}.py ===\n", flush=True)
        importlib.import_module(area).main(write=write)
    return 0


if __name__ == "__main__":
    sys.exit(main())
