"""Talking to a studio without a browser: ``manikin studio`` started as a subprocess, a raw viser
websocket client (speaking viser's wire format as a browser would), and the session a client
gets. viser and websockets are imported on use, so that a test module can skip without them."""

from __future__ import annotations

import re
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

from helpers.waiting import wait_for


def start(*args, cwd=None):
    """``manikin studio *args`` as a subprocess, once its scene is built: ``(process, URL it
    printed, lines so far)``. The URL is printed first, as soon as the server listens."""
    proc = subprocess.Popen([sys.executable, "-m", "manikin.cli", "studio", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            cwd=cwd)
    lines, url = [], None
    deadline = time.time() + 90
    while time.time() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"open (http://\S+)", line)
        if m:
            url = m.group(1)
        if line.startswith("manikin studio: ready,"):
            return proc, url, lines
    proc.kill()
    raise AssertionError("no URL and ready line printed:\n" + "".join(lines))


class Client:
    """A raw viser websocket client that reads (and drops) everything the server sends."""

    def __init__(self, port: int, headers: dict, host: str = "127.0.0.1"):
        """``host``: the name in the URL (and so in ``Host``); the socket goes to 127.0.0.1."""
        import viser
        from websockets.sync.client import connect

        sock = socket.create_connection(("127.0.0.1", port), timeout=30)
        self.ws = connect(f"ws://{host}:{port}/", sock=sock,
                          subprotocols=[f"viser-v{viser.__version__}"],
                          additional_headers=headers, max_size=None, open_timeout=30)
        self.received = 0
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def hello(self) -> Client:
        """What a browser sends first: viser counts a client as connected from its first
        camera report."""
        from viser import _messages

        self.send(_messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 1.4, 4.0), fov=1.0, near=0.01, far=100.0,
            image_height=600, image_width=800, look_at=(0.0, 0.75, 0.0),
            up_direction=(0.0, 1.0, 0.0)))
        return self

    def _read(self):
        from websockets.exceptions import ConnectionClosed

        try:
            for _ in self.ws:
                self.received += 1
        except ConnectionClosed:
            pass

    def send(self, message) -> None:
        import msgspec

        self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def close(self):
        self.ws.close()


def client_session(studio, client):
    """Say hello as ``client`` and wait for its session: ``(session, upload guard)``."""
    known = set(studio.sessions)
    client.hello()
    wait_for(lambda: set(studio.sessions) - known, what="the session")
    cid = max(set(studio.sessions) - known)
    wait_for(lambda: cid in studio.uploads, what="the upload guard")
    return studio.sessions[cid], studio.uploads.get(cid)


@contextmanager
def connected_session(studio):
    """A protocol ``Client`` of ``studio`` that said hello, with its session and upload guard:
    ``(client, session, guard)``; the client is closed afterwards."""
    client = Client(studio.port, studio.auth_headers())
    try:
        session, guard = client_session(studio, client)
        yield client, session, guard
    finally:
        client.close()
