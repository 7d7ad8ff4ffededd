"""Studio project persistence: what one edit costs to make durable, and what start-up costs, as
the project grows (the family with N keys on the adult), for the edit journal and for the
whole-scene autosave it replaced.

``python benchmarks/studio_persistence.py [--write] [--before-rev REV]``. The "before" code is
``src/manikin/studio/persistence.py`` at git revision REV (default ``main``), loaded beside the
current one; ``manikin studio`` start-up is timed as a fresh process from launch to the printed
URL, with the current sources and, for "before", a checkout of REV's ``src`` in a temporary
folder.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from common import machine_markdown, publish, table, time_call  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SIZES = (0, 300, 1000)


def before_module(rev: str):
    """``manikin.studio.persistence`` as it was at ``rev`` (a module beside the current one)."""
    text = subprocess.run(["git", "show", f"{rev}:src/manikin/studio/persistence.py"],
                          cwd=ROOT, capture_output=True, text=True, check=True).stdout
    path = Path(tempfile.mkdtemp()) / "persistence_before.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("manikin.studio._persistence_before", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def project_state(n_keys: int):
    from manikin.studio.app import default_family
    from manikin.studio.state import StudioState

    st = StudioState()
    default_family(st)
    for k in range(n_keys):
        st.set_dof("adult", "l_shoulder", 0, 0.0005 * k)
        st.set_key("adult", 0.01 * k)
    return st


def startup_seconds(src: Path, project: Path) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), PYTHONUNBUFFERED="1")
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "manikin.cli", "studio", "--port", "0",
                             "--project", str(project)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env)
    try:
        for line in proc.stdout:
            if re.search(r"open http://", line):
                return time.perf_counter() - t0
        raise RuntimeError("the studio did not start")
    finally:
        proc.terminate()
        proc.wait(timeout=60)


def measure(n: int, before, after, old_src: Path | None) -> list:
    """One table row for a project with ``n`` keys."""
    from manikin.studio.state import StudioState

    st = project_state(n)
    tmp = Path(tempfile.mkdtemp())
    old_dir, new_dir = tmp / "before", tmp / "after"
    edits = [0]

    def edit():
        edits[0] += 1
        st.set_dof("adult", "skullbase", 1, 0.001 * (edits[0] % 50))

    def old_save():  # before: every autosave rewrote the whole scene
        edit()
        before.save_project(st, old_dir, {})

    t_old = time_call(old_save, min_time=0.5, repeats=3)
    scene_old = (old_dir / "scene.json").stat().st_size
    t_old_load = time_call(lambda: before.load_project(StudioState(), old_dir),
                           min_time=0.5, repeats=3)
    # after: one journal append (+ fsync) per edit; snapshots only now and then
    saver = after.Autosaver(st, new_dir, interval=3600, compact_bytes=2**40)
    appended = []

    def new_save():
        edit()
        appended.append(saver.flush())

    t_new = time_call(new_save, min_time=0.5, repeats=3)
    saver._journal.close()
    journal = (new_dir / after.JOURNAL_FILE).stat().st_size
    t_new_load = time_call(lambda: after.load_project(StudioState(), new_dir),
                           min_time=0.5, repeats=3)
    s_old = s_new = float("nan")
    if old_src is not None:  # start-up of a fresh ``manikin studio`` on each folder
        s_old = startup_seconds(old_src, old_dir)
        after.Autosaver(st, tmp / "fresh", interval=3600).stop()
        s_new = startup_seconds(ROOT / "src", tmp / "fresh")
    row = [n, f"{scene_old / 1e6:.2f}", f"{t_old * 1e3:.1f}", f"{t_new * 1e3:.2f}",
           f"{sum(appended) / len(appended) / 1e3:.1f}", f"{t_old_load * 1e3:.0f}",
           f"{t_new_load * 1e3:.0f}", f"{journal / 1e6:.2f}", f"{s_old:.1f}", f"{s_new:.1f}"]
    print(row, flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--before-rev", default="main")
    ap.add_argument("--no-startup", action="store_true", help="skip the process start-ups")
    args = ap.parse_args()

    from manikin.studio import persistence as after

    before = before_module(args.before_rev)
    old_src = Path(tempfile.mkdtemp()) / "src"
    if not args.no_startup:
        archive = subprocess.run(["git", "archive", args.before_rev, "src"], cwd=ROOT,
                                 capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(old_src.parent)], input=archive, check=True)
        for src in (old_src, ROOT / "src"):  # compile (numba's cache) before timing
            startup_seconds(src, Path(tempfile.mkdtemp()) / "warm")
    rows = [measure(n, before, after, None if args.no_startup else old_src) for n in SIZES]
    text = "\n".join([
        "## Studio persistence",
        "",
        f"`python benchmarks/studio_persistence.py` — the default family with N keys on the "
        f"adult (each key: 71 joint rotations); \"before\" is the whole-scene autosave of "
        f"`{args.before_rev}` (every autosave rewrote `scene.json` and waited 2 s), \"after\" "
        "the edit journal (one checksummed line per changed figure, appended and fsynced "
        "within 0.3 s; a snapshot only when the journal outgrows the last one). An edit: one "
        "DOF of the adult. Load: `load_project` (after: the snapshot plus a journal of "
        "the timed edits replayed). Start-up: a fresh `manikin studio --project` process, "
        "launch to printed URL.",
        "",
        table(["keys", "scene MB", "save per edit, before ms", "after ms", "after KB written",
               "load before ms", "load after ms", "journal replayed MB",
               "start-up before s", "after s"], rows),
        "",
        "Machine:",
        "",
        machine_markdown(),
    ])
    publish("Studio persistence", text, args.write)


if __name__ == "__main__":
    main()
