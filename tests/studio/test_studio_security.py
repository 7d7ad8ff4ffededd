"""The studio's gate and bounds, tried at the protocol level as an attacker would: a foreign web
page's websocket, a DNS-rebound Host, a request without the token on every port the process
opens, viser's share-tunnel request, and uploads that are too big, lie about their size, expand
(gzip bomb) or never end. Real websocket clients speaking viser's wire format, real servers."""

from __future__ import annotations

import gzip
import re
import threading
import time
import urllib.error
import urllib.request
import uuid
import zlib
from pathlib import Path

import pytest
from helpers.studio_client import Client, connected_session, start
from helpers.waiting import wait_for

viser = pytest.importorskip("viser")
from viser import _messages  # noqa: E402
from websockets.exceptions import InvalidStatus  # noqa: E402

from manikin.studio.app import Studio  # noqa: E402
from manikin.studio.gate import interface_addresses  # noqa: E402
from manikin.studio.state import StudioState  # noqa: E402


@pytest.fixture(scope="module")
def studio():
    s = Studio(StudioState(), port=0, upload_stall=1.5).start()
    yield s
    s.stop()


def page_status(url: str, headers: dict | None = None) -> int:
    try:
        with urllib.request.urlopen(urllib.request.Request(url, headers=headers or {}),
                                    timeout=30) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code


# ---- Origin, Host, token ---------------------------------------------------------------------
def test_a_foreign_web_page_cannot_open_the_websocket(studio):
    refused = studio.gate.refused
    for origin in ("http://evil.example", "null", f"http://evil.example:{studio.port}",
                   "http://127.0.0.1:1"):
        with pytest.raises(InvalidStatus) as info:
            Client(studio.port, {**studio.auth_headers(), "Origin": origin})
        assert info.value.response.status_code == 403
        assert b"Origin" in info.value.response.body
    assert studio.gate.refused == refused + 4
    # the studio's own page (same origin as the Host it was loaded from) gets in
    own = Client(studio.port, {**studio.auth_headers(),
                               "Origin": f"http://127.0.0.1:{studio.port}"})
    wait_for(lambda: own.received > 0, what="the scene")
    own.close()


def test_a_dns_rebound_host_is_refused_even_with_the_token(studio):
    assert page_status(studio.url) == 200
    assert page_status(studio.url, {"Host": f"attacker.example:{studio.port}"}) == 403
    assert page_status(studio.url, {"Host": f"localhost:{studio.port}"}) == 200
    with pytest.raises(InvalidStatus):
        Client(studio.port, {**studio.auth_headers(),
                             "Origin": f"http://attacker.example:{studio.port}"},
               host="attacker.example")


def test_allow_origin_admits_a_proxy_page_and_nothing_else():
    s = Studio(StudioState(), port=0, allow_origins=["https://studio.example.org"]).start()
    try:
        ok = Client(s.port, {**s.auth_headers(), "Origin": "https://studio.example.org"},
                    host="studio.example.org")
        wait_for(lambda: ok.received > 0, what="the scene through the proxy name")
        ok.close()
        with pytest.raises(InvalidStatus):
            Client(s.port, {**s.auth_headers(), "Origin": "https://other.example.org"})
    finally:
        s.stop()


def test_a_local_bind_has_a_token_by_default_and_the_url_carries_it(studio):
    assert studio.token and len(studio.token) >= 32
    assert studio.url.endswith(f"?token={studio.token}")
    assert page_status(studio.url.split("?")[0]) == 403
    with pytest.raises(InvalidStatus):
        Client(studio.port, {})
    with pytest.raises(InvalidStatus):
        Client(studio.port, {"Authorization": "token not-the-token-000"})


def listening_ports(pid: int) -> set[int]:
    """TCP ports process ``pid`` listens on (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            m = re.fullmatch(r"socket:\[(\d+)\]", str(fd.readlink()))
        except OSError:
            continue
        if m:
            inodes.add(m.group(1))
    ports = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            f = line.split()
            if f[3] == "0A" and f[9] in inodes:  # LISTEN
                ports.add(int(f[1].rsplit(":", 1)[1], 16))
    return ports


def test_no_port_of_the_studio_process_serves_without_the_token():
    proc, url, _lines = start("--port", "0", "--no-family", "--token", "cli-token-0123456789")
    try:
        assert url and url.endswith("?token=cli-token-0123456789")
        ports = listening_ports(proc.pid)
        assert ports, "the studio listens somewhere"
        for port in ports:
            assert page_status(f"http://127.0.0.1:{port}/") == 403, port
            with pytest.raises(InvalidStatus):
                Client(port, {})
            assert page_status(f"http://127.0.0.1:{port}/?token=cli-token-0123456789") == 200
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_an_all_interfaces_bind_lists_the_urls_other_machines_use():
    s = Studio(host="0.0.0.0")  # not started: nothing binds outside loopback in the tests
    urls = s.public_urls(8080)
    assert urls[0] == f"http://127.0.0.1:8080/?token={s.token}"
    addresses = interface_addresses()
    assert [u.split("/")[2].rsplit(":", 1)[0] for u in urls[1:]] == addresses
    assert all(u.endswith(f"?token={s.token}") for u in urls)
    local = Studio(host="127.0.0.1", token="local-token-123")
    assert local.public_urls(8080) == ["http://127.0.0.1:8080/?token=local-token-123"]


# ---- viser's share tunnel ----------------------------------------------------------------------
def test_a_client_cannot_make_the_server_open_a_share_tunnel(studio):
    calls, seen = [], threading.Event()
    studio.server.request_share_url = lambda *a, **k: calls.append("share")
    studio.server.disconnect_share_url = lambda *a, **k: calls.append("disconnect")
    studio.server._websock_server.register_handler(_messages.ShareUrlRequest,
                                                   lambda cid, msg: seen.set())
    c = Client(studio.port, studio.auth_headers())
    try:
        c.send(_messages.ShareUrlRequest())
        c.send(_messages.ShareUrlDisconnect())
        assert seen.wait(30), "the request reached the server"
        time.sleep(1.0)  # viser ran its handlers on a thread pool
        assert calls == []
    finally:
        c.close()
        studio.server._websock_server.unregister_handler(_messages.ShareUrlRequest)


# ---- uploads -----------------------------------------------------------------------------------
def start_upload(client, session, name: str, size: int, parts: int) -> str:
    tid = uuid.uuid4().hex
    client.send(_messages.FileTransferStartUpload(
        source_component_uuid=session.upload_btn._impl.uuid, transfer_uuid=tid,
        filename=name, mime_type="application/octet-stream", part_count=parts, size_bytes=size))
    return tid


def send_part(client, session, tid: str, index: int, content: bytes) -> None:
    client.send(_messages.FileTransferPart(source_component_uuid=session.upload_btn._impl.uuid,
                                           transfer_uuid=tid, part_index=index,
                                           content=content))


def rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def still_responsive(studio) -> None:
    t0 = time.time()
    assert page_status(studio.url) == 200
    assert time.time() - t0 < 20


def test_a_200_mb_upload_is_refused_before_it_is_received(studio):
    with connected_session(studio) as (c, session, guard):
        before = rss_mb()
        part = bytes(512 * 1024)
        n = 400  # 200 MB, in the viser client's 512 KB parts
        tid = start_upload(c, session, "huge.bvh", n * len(part), n)
        wait_for(lambda: session.last_notice and "huge.bvh" in session.last_notice[1],
                 what="the refusal, before any part is sent")
        assert "more than the 64 MB" in session.last_notice[1]
        assert "Import refused" in session.exchange_md.content
        for i in range(n):  # a hostile client sends it all anyway
            send_part(c, session, tid, i, part)
        still_responsive(studio)
        assert guard.in_flight == 0 and not session.client.gui._current_file_upload_states
        assert rss_mb() - before < 120  # the 200 MB never stayed in the server


def test_an_upload_that_sends_more_than_it_declared_is_cut_off(studio):
    with connected_session(studio) as (c, session, guard):
        part = bytes(512 * 1024)
        tid = start_upload(c, session, "liar.bvh", 1000, 1)
        for _ in range(40):  # declares 1000 bytes, sends 20 MB (repeats of part 0)
            send_part(c, session, tid, 0, part)
        wait_for(lambda: session.last_notice and "liar.bvh" in session.last_notice[1],
                 what="the cut-off")
        assert "more than the 1000 bytes it announced" in session.last_notice[1]
        wait_for(lambda: guard.in_flight == 0, what="the transfer dropped")
        assert not session.client.gui._current_file_upload_states
        still_responsive(studio)


def test_an_upload_that_never_ends_is_dropped(studio):
    with connected_session(studio) as (c, session, guard):
        tid = start_upload(c, session, "slow.bvh", 1024 * 1024, 2)
        send_part(c, session, tid, 0, bytes(512 * 1024))  # ... and never the second part
        wait_for(lambda: guard.in_flight == 1, what="the transfer under way")
        wait_for(lambda: session.last_notice and "slow.bvh" in session.last_notice[1],
                 timeout=30, what="the time-out")
        assert "stopped before it was complete" in session.last_notice[1]
        assert guard.in_flight == 0 and not session.client.gui._current_file_upload_states
        still_responsive(studio)


def gzip_bomb(expanded: int) -> bytes:
    """A gzip'd VRML file of ``expanded`` bytes (mostly spaces): about 1000 times smaller."""
    comp = zlib.compressobj(9, zlib.DEFLATED, 31)
    out = [comp.compress(b"#VRML V2.0 utf8\n")]
    chunk = b" " * 2**20
    for _ in range(expanded // len(chunk)):
        out.append(comp.compress(chunk))
    out.append(comp.flush())
    return b"".join(out)


def test_a_gzip_bomb_is_measured_by_what_it_expands_to(studio):
    bomb = gzip_bomb(200 * 2**20)
    assert len(bomb) < 1 * 2**20
    with connected_session(studio) as (c, session, guard):
        parts = [bomb[i:i + 512 * 1024] for i in range(0, len(bomb), 512 * 1024)]
        tid = start_upload(c, session, "bomb.wrl", len(bomb), len(parts))
        for i, p in enumerate(parts):
            send_part(c, session, tid, i, p)
        wait_for(lambda: "bomb.wrl" in session.exchange_md.content, what="the refusal")
        assert "expands to more than the 64 MB" in session.exchange_md.content
        assert len(studio.state) == 0
        wait_for(lambda: session.upload_btn.value is None,  # the upload's bytes are let go
                 what="the upload button to drop its bytes")
        still_responsive(studio)


def test_a_small_gzip_upload_still_imports(studio, tmp_path):
    src = Path(__file__).parent.parent / "data"
    wrl = next(iter(sorted(src.rglob("*.wrl"))), None)
    if wrl is None:
        pytest.skip("no VRML file in tests/data")
    data = gzip.compress(wrl.read_bytes())
    try:
        with connected_session(studio) as (c, session, guard):
            tid = start_upload(c, session, wrl.name, len(data), 1)
            send_part(c, session, tid, 0, data)
            wait_for(lambda: f"Imported `{wrl.name}`" in session.exchange_md.content
                     or "failed" in session.exchange_md.content, what="the import")
            assert f"Imported `{wrl.name}`" in session.exchange_md.content
    finally:
        for f in studio.state.figures():
            studio.state.remove_figure(f.id)
