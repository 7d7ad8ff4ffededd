"""Studio server costs: one render pass (FK + batched-mesh updates for every figure), one
posing command, and one IK drag update (a five-effector whole-body solve on the LOA2 humanoid),
for the paper's family (two 71-joint humanoids and the dog).

``python benchmarks/studio.py [--write]``. Server side only, no browser connected: what it takes
the server to produce a frame, which bounds the update rate it can hold.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from common import machine_markdown, publish_with_machine, table, time_call  # noqa: E402


def clients_held(studio, state, n_clients: int = 8, seconds: float = 4.0) -> dict:
    """Render passes per second and messages per second received by ``n_clients`` raw
    websocket clients while every figure is edited at 60 Hz."""
    import threading
    import time

    import numpy as np
    import viser
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    url = f"ws://127.0.0.1:{studio.port}/"
    stop = threading.Event()
    counts = [[0, 0] for _ in range(n_clients)]

    def client(n):
        with connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                     additional_headers=studio.auth_headers()) as ws:
            while not stop.is_set():
                try:
                    m = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                except ConnectionClosed:
                    return
                n[0] += 1
                n[1] += len(m)

    threads = [threading.Thread(target=client, args=(n,), daemon=True) for n in counts]
    for t in threads:
        t.start()
    time.sleep(2.0)  # connections open, initial scene sent
    for n in counts:
        n[0] = n[1] = 0
    ids = [f.id for f in state.figures()]
    moving = {fid: [j for j in range(len(state.figure(fid).skeleton.names))
                    if state.figure(fid).skeleton.n_axes[j] > 0][:3] for fid in ids}
    p0, t0, k = studio.push_count, time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        for fid in ids:
            for j in moving[fid]:
                state.set_dof(fid, j, 0, 0.3 * np.sin(0.05 * k + j))
        k += 1
        time.sleep(max(0.0, t0 + k / 60.0 - time.perf_counter()))
    dt = time.perf_counter() - t0
    pushes = studio.push_count - p0
    rates = [n[0] / dt for n in counts]
    mb = sum(n[1] for n in counts) / len(counts) / dt / 1e6
    stop.set()
    for t in threads:
        t.join(timeout=2)
    return {"clients": n_clients, "edit_rate": k / dt, "push_rate": pushes / dt,
            "client_rates": rates, "mb_per_s": mb}


def edit_latency(studio, state, n: int = 40) -> tuple[float, float]:
    """Median and 95th percentile seconds from a posing command to the first websocket message
    it causes at a connected client (one edit every 60 ms, so nothing is coalesced)."""
    import statistics
    import time

    import viser
    from websockets.sync.client import connect

    url = f"ws://127.0.0.1:{studio.port}/"
    out = []
    with connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                 additional_headers=studio.auth_headers()) as ws:
        time.sleep(1.0)
        for i in range(n + 5):
            while True:  # drain
                try:
                    ws.recv(timeout=0.05)
                except TimeoutError:
                    break
            t0 = time.perf_counter()
            state.set_dof("adult", 1, 0, 0.01 * (i % 20))
            ws.recv(timeout=5)
            if i >= 5:
                out.append(time.perf_counter() - t0)
            time.sleep(0.06)
    out.sort()
    return statistics.median(out), out[int(0.95 * (len(out) - 1))]


def edit_to_all_clients(studio, state, n_clients: int = 8, n: int = 30) -> tuple[float, float]:
    """Median and 95th percentile seconds from a posing command until every one of
    ``n_clients`` connected websocket clients has received a message it caused (one edit every
    100 ms, so nothing is coalesced)."""
    import statistics
    import threading
    import time

    import viser
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect

    url = f"ws://127.0.0.1:{studio.port}/"
    mark = [0.0]
    got = [0.0] * n_clients  # arrival time of the first message after the mark
    stop = threading.Event()

    def client(k):
        with connect(url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                     additional_headers=studio.auth_headers()) as ws:
            while not stop.is_set():
                try:
                    ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                except ConnectionClosed:
                    return
                now = time.perf_counter()
                if mark[0] and got[k] < mark[0]:
                    got[k] = now

    threads = [threading.Thread(target=client, args=(k,), daemon=True)
               for k in range(n_clients)]
    for t in threads:
        t.start()
    time.sleep(3.0)  # connections open, initial scene sent
    out = []
    for i in range(n + 3):
        time.sleep(0.1)
        mark[0] = time.perf_counter()
        state.set_dof("adult", 1, 0, 0.01 * (i % 20))
        end = mark[0] + 5.0
        while min(got) < mark[0] and time.perf_counter() < end:
            time.sleep(0.0005)
        if i >= 3 and min(got) >= mark[0]:
            out.append(max(got) - mark[0])
    stop.set()
    for t in threads:
        t.join(timeout=2)
    out.sort()
    return statistics.median(out), out[int(0.95 * (len(out) - 1))]


def startup_to_drawn(repeats: int = 3, project: bool = True) -> dict:
    """Seconds from launching ``manikin studio --port 0 [--project NEW_FOLDER]`` (a new
    process, as ``make run`` does) until a real browser (Debian's Chromium through Playwright,
    already running, as a user's is) shows every figure of the default scene.

    "Shows" is judged on screenshots of the page, polled as fast as they can be taken: each
    figure's colour (hue within 0.06, saturation over 0.08; the ground and background are grey)
    covers at least 200 pixels. The time is taken after the screenshot that first shows all of
    them, so it errs late by up to one screenshot. Also returns the medians of two earlier
    stages: the URL printed (server up) and the page's panel shown."""
    import colorsys
    import io
    import os
    import re
    import shutil
    import statistics
    import subprocess
    import tempfile
    import time

    import numpy as np
    from matplotlib.colors import rgb_to_hsv
    from PIL import Image
    from playwright.sync_api import sync_playwright

    from manikin.studio.app import default_family
    from manikin.studio.state import StudioState

    st = StudioState()
    default_family(st)
    hues = [colorsys.rgb_to_hsv(*(np.array(f.color) / 255.0))[0] for f in st.figures()]

    def shows_every_figure(png: bytes) -> bool:
        hsv = rgb_to_hsv(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")) / 255.0)
        hsv = hsv[hsv[..., 1] > 0.08]
        return all(np.sum(np.minimum(abs(hsv[:, 0] - w), 1 - abs(hsv[:, 0] - w)) < 0.06) >= 200
                   for w in hues)

    env = dict(os.environ, PYTHONPATH=str(Path(__file__).parents[1] / "src"))
    args = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
    stages = {"server up": [], "panel shown": [], "figures drawn": []}
    with sync_playwright() as pw, tempfile.TemporaryDirectory() as tmp:
        browser = pw.chromium.launch(executable_path=shutil.which("chromium"), headless=True,
                                     args=args)
        for k in range(repeats):
            cmd = [sys.executable, "-m", "manikin.cli", "studio", "--port", "0"]
            if project:
                cmd += ["--project", str(Path(tmp) / f"project-{k}")]
            page = browser.new_context(viewport={"width": 1280, "height": 800}).new_page()
            t0 = time.perf_counter()
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env)
            try:
                url = None
                for line in proc.stdout:
                    m = re.search(r"open (http://127\.0\.0\.1:\d+/\S*)", line)
                    if m:
                        url = m.group(1)
                        break
                if url is None:
                    raise RuntimeError("manikin studio printed no URL")
                stages["server up"].append(time.perf_counter() - t0)
                page.goto(url)
                page.get_by_text("manikin studio").first.wait_for(timeout=60000)
                stages["panel shown"].append(time.perf_counter() - t0)
                while not shows_every_figure(page.screenshot()):
                    if time.perf_counter() - t0 > 60:
                        raise TimeoutError("no figures drawn within 60 s")
                stages["figures drawn"].append(time.perf_counter() - t0)
            finally:
                page.context.close()
                proc.terminate()
                proc.wait(timeout=30)
        browser.close()
    return {name: statistics.median(v) for name, v in stages.items()} | {
        "runs": [round(v, 2) for v in stages["figures drawn"]]}


IK_EFFECTORS = ("l_radiocarpal", "r_radiocarpal", "l_talocrural", "r_talocrural", "skullbase")


def ik_drag_updates(method: str, n: int = 120) -> dict:
    """Server time per IK drag update: the left hand dragged along a 12 cm arc in ``n`` steps
    (a 2 s drag at 60 Hz) with the other hand, both feet and the head pinned: five effectors,
    whole body (no base). Each update is ``IKDrag.drag`` -> ``StudioState.solve_ik``:
    ``manikin.solve_ik`` from the current pose, DOF angles for the panel, the new pose stored
    and the listeners told. Returns median / 95th percentile ms, the solver's share, and the
    largest effector error."""
    import statistics
    import time

    import numpy as np

    from manikin.studio.app import default_family
    from manikin.studio.ikdrag import IKDrag
    from manikin.studio.scene import display_points
    from manikin.studio.state import StudioState

    class _Client:
        client_id = 0

    st = StudioState()
    default_family(st)
    fig = st.figure("adult")
    sk = fig.skeleton
    ik = IKDrag(_Client(), st)
    ik.settings.method = method
    ik.settings.precision = 1e-3
    ik.pins["adult"] = set(IK_EFFECTORS[1:])
    j = sk.index(IK_EFFECTORS[0])
    start = display_points(fig)[0][j].copy()
    times, solver, worst, converged = [], [], 0.0, 0
    for k in range(n + 10):
        u = (k % n) / n
        target = start + np.array([-0.06 * (1 - np.cos(np.pi * u)), 0.12 * np.sin(np.pi * u),
                                   0.12 * u])
        t0 = time.perf_counter()
        result = ik.drag("adult", j, "start" if k == 0 else "update", target)
        dt = time.perf_counter() - t0
        if k >= 10:
            times.append(dt)
            solver.append(ik.last.milliseconds / 1e3)
            worst = max(worst, float(np.nanmax(result.position_errors)))
            converged += bool(result.converged)
    times.sort()
    return {"method": method, "median": statistics.median(times) * 1e3,
            "p95": times[int(0.95 * (len(times) - 1))] * 1e3,
            "solver": statistics.median(solver) * 1e3, "worst_error": worst * 1e3,
            "converged": converged / n}


def main(write: bool = False) -> str:
    import numpy as np

    from manikin.studio.app import Studio, default_family
    from manikin.studio.scene import figure_geometry
    from manikin.studio.state import StudioState

    st = StudioState()
    default_family(st)
    studio = Studio(st, port=0).start()
    try:
        ids = {f.id for f in st.figures()}
        joints = {f.id: len(f.skeleton.names) for f in st.figures()}
        rng = np.random.default_rng(0)
        fig = st.figure("adult")
        j = fig.skeleton.index("l_shoulder")

        def command():
            st.set_dof("adult", j, 0, float(rng.uniform(-1, 1)))

        def geometry():
            for f in st.figures():
                figure_geometry(f)

        def render():
            studio.render(ids)

        t_cmd = time_call(command)
        t_geo = time_call(geometry)
        t_render = time_call(render, min_time=0.5)
        ik_rows = []
        for method in ("dls", "vector", "jacobian_transpose", "ccd", "fabrik"):
            r = ik_drag_updates(method)
            ik_rows.append([f"`{method}`", f"{r['median']:.2f}", f"{r['p95']:.2f}",
                            f"{r['solver']:.2f}", f"{r['converged'] * 100:.0f} %",
                            f"{r['worst_error']:.2f}"])
        held = clients_held(studio, st, n_clients=8, seconds=4.0)
        lat50, lat95 = edit_latency(studio, st)
    finally:
        studio.stop()
    rows_clients = [[held["clients"], f"{held['edit_rate']:.0f}", f"{held['push_rate']:.1f}",
                     f"{min(held['client_rates']):.1f} – {max(held['client_rates']):.1f}",
                     f"{held['mb_per_s']:.2f}"]]
    rows = [
        ["posing command (`set_dof`, limits on)", f"{t_cmd * 1e3:.3f}", ""],
        ["geometry of all figures (FK + bone transforms)", f"{t_geo * 1e3:.3f}", ""],
        ["render pass: all figures pushed (+ panels)", f"{t_render * 1e3:.3f}",
         f"{1.0 / t_render:.0f} Hz"],
    ]
    figs = ", ".join(f"{k} {v} joints" for k, v in joints.items())
    md = [
        "## Studio",
        "",
        f"`python benchmarks/studio.py` — the default scene ({figs}), server side, no browser.",
        "A render pass recomputes FK and sends new instance transforms for every figure's",
        "joint and bone meshes; the render thread coalesces edits and pushes at most 60 passes",
        "per second.",
        "",
        table(["step", "ms per call", "rate bound"], rows),
        "",
        "### IK drag update",
        "",
        "Server time per IK drag update on the LOA2 adult (71 joints): the left hand dragged",
        "along a 12 cm arc in 120 steps while the right hand, both feet and the head are",
        "pinned, a five-effector whole-body solve at precision 1 mm, each update starting from",
        "the previous pose (`IKDrag.drag`: `manikin.solve_ik`, the DOF angles for the panel,",
        "the pose stored, listeners told). Target: median ≤ 5 ms.",
        "",
        table(["method", "median ms", "95th pct ms", "`StudioState.solve_ik` ms (median)",
               "updates converged", "largest error mm"], ik_rows),
        "",
        "### Update rate held with connected clients",
        "",
        "Eight websocket clients speaking viser's protocol (not browsers: software WebGL here",
        "draws 1–4 frames per second, which measures the renderer, not the studio) receive",
        "while a thread edits 3 DOF of each of the three figures at 60 rounds per second for",
        "4 s. The render thread coalesces the edits; each pass sends every figure's new",
        "transforms to every client.",
        "",
        table(["clients", "edit rounds/s", "render passes/s", "messages/s per client",
               "MB/s per client"], rows_clients),
        "",
        "Edit to client latency (a `set_dof` until the first websocket message it causes at a",
        f"connected client, one edit every 60 ms): median {lat50 * 1e3:.1f} ms, 95th percentile",
        f"{lat95 * 1e3:.1f} ms (the issue's target: within 100 ms on the local machine).",
        "",
    ]
    return publish_with_machine("Studio", md, write)


def clients_main() -> str:
    """Only the issue-11 §8 numbers: start-up to the scene, an edit to all of 8 clients."""
    from manikin.studio.app import Studio, default_family
    from manikin.studio.state import StudioState

    try:
        t = startup_to_drawn(repeats=3)
        start = (f"{t['figures drawn']:.2f} s median (runs {t['runs']}; server up "
                 f"{t['server up']:.2f} s, panel shown {t['panel shown']:.2f} s)")
    except TimeoutError:  # a loaded machine: no figures within 60 s
        start = "no figures drawn within 60 s"
    st = StudioState()
    default_family(st)
    studio = Studio(st, port=0).start()
    try:
        lat50, lat95 = edit_to_all_clients(studio, st, n_clients=8)
    finally:
        studio.stop()
    return (f"start-up to the scene at a client: {start}; an edit to all of "
            f"8 clients: median {lat50 * 1e3:.1f} ms, 95th percentile {lat95 * 1e3:.1f} ms\n"
            + machine_markdown())


if __name__ == "__main__":
    if "--clients" in sys.argv:
        print(clients_main())
    else:
        main(write="--write" in sys.argv)
