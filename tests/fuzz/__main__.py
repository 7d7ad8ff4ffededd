"""The long fuzz run: ``python -m tests.fuzz [--count N] [--readers bvh,gltf,...] [--out DIR]``.

Prints one report line per reader (inputs tried, loaded, ParseErrors, other exceptions, inputs
over 2 s or over the memory bound) and saves every failing input under ``--out`` with a note.
Exit status 1 if anything but a ``ManikinError`` or a clean load happened.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .runner import READERS, run


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tests.fuzz")
    ap.add_argument("--count", type=int, default=100_000, help="inputs per reader")
    ap.add_argument("--readers", default=",".join(READERS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("fuzz-failures"))
    ap.add_argument("--memory-mb", type=float, default=500.0)
    ap.add_argument("--chunk", type=int, default=5000, help="print progress every N inputs")
    ap.add_argument("--first-chunk", type=int, default=0,
                    help="resume a run: skip the first K chunks (their inputs are the same for "
                         "the same --seed and --chunk); the report counts the rest only")
    args = ap.parse_args(argv)
    failed = False
    print(f"fuzz: {args.count} inputs per reader, seed {args.seed}, failures to {args.out}",
          flush=True)
    # each reader in turn, in chunks, so a long run reports as it goes
    for reader in args.readers.split(","):
        t0 = time.time()
        total = None
        k = args.first_chunk
        done = k * args.chunk
        while done < args.count:
            n = min(args.chunk, args.count - done)
            rep = run(reader, n, seed=args.seed * 100_000 + k, small=False, out=args.out,
                      memory_mb=args.memory_mb if total is None else None,
                      on_failure=lambda r, kind, d, s: print(f"  {r.reader}: {kind}: {d} -> {s}",
                                                             flush=True))
            if total is None:
                total = rep
            else:
                for a in ("tried", "loaded", "parse_errors", "other_manikin_errors", "slow",
                          "memory", "seconds"):
                    setattr(total, a, getattr(total, a) + getattr(rep, a))
                total.failures += rep.failures
                total.slowest = max(total.slowest, rep.slowest)
            done += n
            k += 1
            print(f"  ... {total.line()}", flush=True)
        print(total.line(), f"wall {time.time() - t0:.0f} s", flush=True)
        failed |= bool(total.failures)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
