"""Shared helpers for the benchmark scripts: timing, machine and version reporting."""

from __future__ import annotations

import statistics
import time

from manikin._machine import machine


def machine_markdown() -> str:
    m = machine()
    v = ", ".join(f"{k} {val}" for k, val in m["versions"].items())
    return (f"- CPU: {m['cpu']} ({m['cores']} cores visible), {m['platform']}\n"
            f"- Python {m['python']}; {v}\n- measured {m['date']}, load average "
            f"{m['load']:.1f} (a shared machine: compare ratios, not absolute times)")


def time_call(fn, *, min_time: float = 0.2, repeats: int = 5, clock=time.perf_counter) -> float:
    """Median seconds per call of ``fn()`` over ``repeats`` runs of at least ``min_time`` s;
    ``clock=time.thread_time`` counts the calling thread's CPU time only (time slices taken by
    other processes on a loaded machine do not count)."""
    fn()  # warm up (compilation, caches)
    n = 1
    while True:
        t0 = clock()
        for _ in range(n):
            fn()
        dt = clock() - t0
        if dt >= min_time / 4:
            break
        n *= 4
    n = max(1, int(n * (min_time / max(dt, 1e-9)) / 4))
    runs = []
    for _ in range(repeats):
        t0 = clock()
        for _ in range(n):
            fn()
        runs.append((clock() - t0) / n)
    return statistics.median(runs)


def table(headers: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def publish(section: str, text: str, write: bool) -> str:
    """Print a section's Markdown and, with ``write``, put it into docs/benchmarks.md."""
    print(text)
    if write:
        from update_docs import replace_section

        replace_section(section, text)
    return text


def publish_with_machine(section: str, lines: list[str], write: bool) -> str:
    """``publish`` the Markdown ``lines`` followed by the description of the machine."""
    return publish(section, "\n".join([*lines, "Machine:", "", machine_markdown(), ""]), write)
