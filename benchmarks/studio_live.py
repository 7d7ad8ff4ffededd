"""Live avatars: latency from a tracker message to the avatar's pose at the other clients.

``python benchmarks/studio_live.py [--quick] [--write]``. A real ``manikin studio`` process
(the default family) on 127.0.0.1; in this process, one sender on the studio's ``/drive``
websocket and 1 or 8 viewers speaking viser's own websocket protocol (what a browser's viser
client receives; not browsers: software WebGL here draws 1-4 frames per second, which would
measure the renderer). The sender plays the real recording
``tests/data/trackers/cmu_12_01_walk_trackers.csv`` (CMU 12_01 fitted onto the adult) at its
60 Hz, as 3 points (head and hands, positions and orientations: a VR headset and controllers)
or 6 (plus pelvis and feet).

Each viewer decodes every message it receives; an update of the adult's joint mesh
(``/figures/adult/joints``, world positions) is matched to the message whose tracker targets
lie nearest the head and wrists it shows (the solve reaches them within ~1 mm; consecutive
messages are 2 mm or more apart there: updates where two messages are within 2 mm of each
other are counted as ambiguous and left out). Latency = time received at the viewer - time the
matched message was sent (one clock: sender and viewers share this process). Messages the
server coalesced (newer ones arrived while it solved) have no update of their own.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import publish_with_machine, table  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
WALK = ROOT / "tests/data/trackers/cmu_12_01_walk_trackers.csv"
PROTOCOLS = {"3 points": ("head", "lhand", "rhand"),
             "6 points": ("head", "lhand", "rhand", "pelvis", "lfoot", "rfoot")}
MATCHED = ("head", "lhand", "rhand")
TOKEN = "bench-live-token-0123456789"


def decode(raw: bytes):
    """``(messages, buffers)`` of one server -> client websocket message (viser 1.1.1's wire
    format: sizes, zstd'd msgpack, 8-byte aligned raw buffers)."""
    import msgspec
    import zstandard

    size = int.from_bytes(raw[:8], "little")
    clen = int.from_bytes(raw[8:16], "little")
    inner = msgspec.msgpack.decode(
        zstandard.ZstdDecompressor().decompress(raw[16:16 + clen], max_output_size=size))
    buffers, off = [], 16 + clen
    for n in inner.get("binaryBufferLengths", ()):
        off += (8 - off % 8) % 8
        buffers.append(raw[off:off + n])
        off += n
    return inner["messages"], buffers


class Viewer:
    """A viser-protocol client that records ``(time, (J, 3) joint positions)`` of each update
    of one figure's joint mesh."""

    def __init__(self, port: int, figure: str):
        import numpy as np
        import viser
        from websockets.sync.client import connect

        self.np = np
        self.node = f"/figures/{figure}/joints"
        self.updates: list[tuple[float, object]] = []
        self.ws = connect(f"ws://127.0.0.1:{port}/", subprotocols=[f"viser-v{viser.__version__}"],
                          additional_headers={"Authorization": f"token {TOKEN}"},
                          max_size=None, open_timeout=120)
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        from websockets.exceptions import ConnectionClosed

        np = self.np
        try:
            for raw in self.ws:
                now = time.perf_counter()
                messages, buffers = decode(raw)
                for m in messages:
                    if m.get("type") != "SceneNodeUpdateMessage" or m.get("name") != self.node:
                        continue
                    ph = m["updates"].get("batched_positions")
                    if isinstance(ph, dict) and "__binary_index" in ph:
                        pos = np.frombuffer(buffers[ph["__binary_index"]],
                                            dtype=np.dtype(ph["dtype"])).reshape(-1, 3)
                        self.updates.append((now, pos.astype(float)))
        except ConnectionClosed:
            pass

    def close(self) -> None:
        self.ws.close()


def start_studio():
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "manikin.cli", "studio", "--port", "0",
                             "--token", TOKEN], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=env)
    deadline = time.time() + 180
    while time.time() < deadline:
        line = proc.stdout.readline()
        m = re.search(r"open http://127\.0\.0\.1:(\d+)/", line)
        if m:
            threading.Thread(target=proc.stdout.read, daemon=True).start()
            return proc, int(m.group(1))
        if not line and proc.poll() is not None:
            break
    proc.kill()
    raise RuntimeError("the studio did not start")


def run(port: int, n_viewers: int, protocol: str, n_messages: int, fig, rec) -> dict:
    """Send ``n_messages`` rows at 60 Hz; latencies at every viewer."""
    import json

    import numpy as np
    from websockets.sync.client import connect

    from manikin.studio.live import TRACKERS

    names = PROTOCOLS[protocol]
    viewers = [Viewer(port, "adult") for _ in range(n_viewers)]
    time.sleep(3.0)  # the scene's backlog arrives
    sk = fig.skeleton
    idx = [sk.index(TRACKERS[n]) for n in MATCHED]
    sent_t = np.full(n_messages, np.nan)
    targets = np.empty((n_messages, len(MATCHED), 3))
    with connect(f"ws://127.0.0.1:{port}/drive",
                 additional_headers={"Authorization": f"token {TOKEN}"}) as ws:
        # warm: the first solves of a new target set compile / fill caches
        for i in range(30):
            ws.send(json.dumps(message(rec, i, names)))
            time.sleep(1 / 60)
        time.sleep(2.0)
        for v in viewers:
            v.updates.clear()
        t0 = time.perf_counter()
        for k in range(n_messages):
            i = (30 + k) % len(rec)
            targets[k] = [fig.placement + rec.positions[n][i] for n in MATCHED]
            time.sleep(max(0.0, t0 + k / 60 - time.perf_counter()))
            sent_t[k] = time.perf_counter()
            ws.send(json.dumps(message(rec, i, names)))
        send_time = time.perf_counter() - t0
        time.sleep(1.0)
    for v in viewers:
        v.close()
    latencies, ambiguous, per_viewer = [], 0, []
    matched = set()
    for v in viewers:
        got = 0
        for now, pos in v.updates:
            d = np.linalg.norm(targets - pos[idx][None], axis=-1).sum(axis=1)
            cand = np.flatnonzero(sent_t <= now)
            if not len(cand):
                continue
            order = cand[np.argsort(d[cand])]
            best = order[0]
            if d[best] > 0.03:  # not one of ours (a warm-up pose)
                continue
            if len(order) > 1 and d[order[1]] - d[best] < 0.002:
                ambiguous += 1
                continue
            latencies.append(now - sent_t[best])
            matched.add(int(best))
            got += 1
        per_viewer.append(len(v.updates))
    lat = np.sort(np.array(latencies))
    return {"viewers": n_viewers, "protocol": protocol, "sent": n_messages,
            "rate": n_messages / send_time, "updates": float(np.mean(per_viewer)),
            "shown": len(matched), "ambiguous": ambiguous, "n": len(lat),
            "median": float(np.median(lat)) if len(lat) else float("nan"),
            "p95": float(lat[int(0.95 * (len(lat) - 1))]) if len(lat) else float("nan")}


def server_side(st, rec, protocol: str, n_messages: int) -> dict:
    """The server's share, in this process without a network: ``LiveDriver`` fed at 60 Hz;
    per solve, arrival -> pose stored and the solver's own time (``LiveStatus``)."""
    import numpy as np

    from manikin.studio.live import LiveDriver

    driver = LiveDriver(st).start()
    seen = []
    solve = driver.solve

    def recorded(frame):
        result = solve(frame)
        seen.append(driver.status(frame.figure))
        return result

    driver.solve = recorded
    names = PROTOCOLS[protocol]
    try:
        t0 = time.perf_counter()
        for k in range(n_messages):
            i = (30 + k) % len(rec)
            time.sleep(max(0.0, t0 + k / 60 - time.perf_counter()))
            driver.post("adult", message(rec, i, names)["trackers"], float(k))
        time.sleep(1.0)
    finally:
        driver.stop()
    seen = seen[5:]
    return {"stored": float(np.median([s.latency for s in seen])),
            "solve": float(np.median([s.solve for s in seen])), "solved": len(seen) + 5}


def message(rec, i: int, names) -> dict:
    tr = {}
    for n in names:
        tr[n] = {"p": [round(float(x), 6) for x in rec.positions[n][i]]}
        if n in rec.orientations:
            tr[n]["q"] = [round(float(x), 6) for x in rec.orientations[n][i]]
    return {"figure": "adult", "trackers": tr, "t": float(rec.times[i])}


def main(write: bool = False, quick: bool = False) -> str:
    from manikin.studio.app import default_family
    from manikin.studio.live import load_tracker_csv
    from manikin.studio.state import StudioState

    st = StudioState()
    default_family(st)
    fig = st.figure("adult")
    rec = load_tracker_csv(WALK)
    n = 120 if quick else 300
    server = {p: server_side(st, rec, p, n) for p in PROTOCOLS}
    proc, port = start_studio()
    results = []
    try:
        for protocol in PROTOCOLS:
            for viewers in (1, 8):
                r = run(port, viewers, protocol, n, fig, rec)
                results.append(r)
                print(r, flush=True)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    rows = [[r["protocol"], r["viewers"], f"{r['sent']} at {r['rate']:.0f} Hz",
             f"{r['shown']} ({100 * r['shown'] / r['sent']:.0f} %)", f"{r['updates']:.0f}",
             f"{r['n']}" + (f" (+{r['ambiguous']} ambiguous)" if r["ambiguous"] else ""),
             f"{r['median'] * 1e3:.1f}", f"{r['p95'] * 1e3:.1f}"] for r in results]
    md = [
        "## Live avatars",
        "",
        "`python benchmarks/studio_live.py` — a real `manikin studio` process (the default",
        "family); one sender on its `/drive` websocket plays the recorded CMU walk",
        "(`tests/data/trackers/cmu_12_01_walk_trackers.csv`) into the adult at 60 Hz; 1 or 8",
        "viewers speak viser's websocket protocol (what a browser receives) and decode every",
        "message. Latency: the sender's `send` until a viewer receives the adult's joint mesh",
        "update showing that message's pose (matched by the head and wrist positions, within",
        "~1 mm of the targets; ambiguous matches left out), over every viewer. *Shown*: messages",
        "whose pose reached the viewers (the others were coalesced: a newer one came while the",
        "server solved). Solves use the natural IK (`manikin.solve_ik` default on the humanoid,",
        "`move_root`, posture toward the prior, 1 mm), warm from the previous pose.",
        "Target (issue 11 §8): an edit reaches every other client within 50 ms median with 8",
        "clients.",
        "",
        table(["trackers", "viewers", "messages sent", "shown", "updates per viewer",
               "latencies", "median ms", "95th pct ms"], rows),
        "",
        "The server's share, measured in-process without a network (`LiveDriver` fed the same",
        "stream at 60 Hz): median arrival to pose stored (the solve, the DOF angles for the",
        "panels, the pose committed) and the solver's own time, per solve:",
        "",
        table(["trackers", "solves of the messages", "arrival to pose stored ms",
               "`solve_ik` ms"],
              [[p, f"{r['solved']} of {n}", f"{r['stored'] * 1e3:.1f}",
                f"{r['solve'] * 1e3:.1f}"] for p, r in server.items()]),
        "",
    ]
    return publish_with_machine("Live avatars", md, write)


if __name__ == "__main__":
    main(write="--write" in sys.argv, quick="--quick" in sys.argv)
