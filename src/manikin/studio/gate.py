"""The studio's request gate: token, ``Origin`` and ``Host`` checked on every request.

viser 1.1.1 has no authentication hook: its websocket server answers every HTTP request with the
client page and every websocket with the scene, from a ``process_request`` closure built inside
its server thread. ``guarded_viser_server`` builds the ``ViserServer`` with that closure wrapped
by a ``RequestGuard``, so the one port the studio opens checks, before viser sees anything:

- ``Host`` (DNS rebinding): an IP literal, a loopback name, this machine's name, or the host of
  an ``--allow-origin`` entry; any other name is refused;
- ``Origin`` (cross-site websocket hijacking): absent (not a browser), or the page's own origin
  (``http(s)://`` + the request's ``Host``), or an ``--allow-origin`` entry, as Jupyter does;
- the token, when one is in force: ``?token=...`` (the URL the studio prints), the cookie set on
  that first page load (the viser client opens its websocket without the query string), or an
  ``Authorization: token ...`` header (scripts).

A refused request gets ``403`` and never reaches viser. Incoming websocket messages are also
capped (``MAX_MESSAGE``) instead of viser's 50 MB. A websocket to a path in
``RequestGuard.routes`` (the live avatars' ``/drive``) is handed to the studio's own handler
instead of viser's, after the same checks. Built only on ``websockets``, which viser
already depends on.
"""

from __future__ import annotations

import contextlib
import fcntl
import hmac
import http
import ipaddress
import secrets
import socket
import struct
import threading
from http.cookies import SimpleCookie
from urllib.parse import parse_qs, urlsplit

LOCAL_NAMES = {"localhost", "localhost.localdomain", "ip6-localhost", "ip6-loopback"}
#: the largest websocket message a client may send (bytes): the viser client sends uploads in
#: 512 KB parts and everything else in a few KB
MAX_MESSAGE = 4 * 2**20


def is_local_host(host: str) -> bool:
    """True if ``host`` binds to the loopback interface only."""
    h = host.strip().strip("[]").lower()
    if h in LOCAL_NAMES:
        return True
    try:
        return ipaddress.ip_address(h).is_loopback
    except ValueError:
        return False


def is_wildcard_host(host: str) -> bool:
    return host.strip().strip("[]") in ("", "0.0.0.0", "::")


def new_token() -> str:
    """A fresh URL-safe random token (32 bytes of entropy)."""
    return secrets.token_urlsafe(32)


def cookie_name(port: int) -> str:
    return f"manikin_studio_token_{port}"


def interface_addresses() -> list[str]:
    """This machine's IPv4 addresses other than loopback (Linux ``SIOCGIFADDR`` per interface,
    else the addresses its host name resolves to), for the URLs of a ``0.0.0.0`` bind."""
    found: list[str] = []
    with contextlib.suppress(OSError, AttributeError):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _index, name in socket.if_nameindex():
                with contextlib.suppress(OSError):
                    packed = fcntl.ioctl(s.fileno(), 0x8915,  # SIOCGIFADDR
                                         struct.pack("256s", name.encode()[:15]))
                    found.append(socket.inet_ntoa(packed[20:24]))
    if not found:
        with contextlib.suppress(OSError):
            found = [i[4][0] for i in socket.getaddrinfo(socket.gethostname(), None,
                                                         socket.AF_INET)]
    out = []
    for a in found:
        if not ipaddress.ip_address(a).is_loopback and a not in out:
            out.append(a)
    return out


def normalise_origin(origin: str) -> str:
    """``scheme://host[:port]`` in lower case without a trailing slash (``*`` stays ``*``)."""
    o = origin.strip().rstrip("/").lower()
    if o == "*":
        return o
    parts = urlsplit(o)
    if parts.scheme not in ("http", "https") or not parts.hostname:
        raise ValueError(f"--allow-origin {origin!r}: expected http(s)://host[:port] or *")
    return f"{parts.scheme}://{parts.netloc}"


def _host_name(host_header: str) -> str:
    """The host part of a ``Host`` header (``[::1]:8080`` -> ``::1``), lower case."""
    h = host_header.strip().lower()
    if h.startswith("["):
        return h[1:h.find("]")] if "]" in h else h[1:]
    return h.rsplit(":", 1)[0] if h.count(":") == 1 else h


class RequestGuard:
    """Decides, for each HTTP request and websocket handshake, whether it reaches viser.

    token: required on every request when not ``None``. allow_origins: extra page origins
    (``https://studio.example.org``; ``*``: any) allowed to open the websocket; their host names
    are also accepted in ``Host`` (a reverse proxy that keeps the public name).
    """

    def __init__(self, token: str | None, *, allow_origins=()):
        if token is not None and not token:
            raise ValueError("a token must not be empty")
        self.token = token
        self.allow_origins = {normalise_origin(o) for o in allow_origins}
        self.names = set(LOCAL_NAMES)
        for name in (socket.gethostname(), socket.getfqdn()):
            if name:
                self.names.add(name.lower())
        for o in self.allow_origins - {"*"}:
            self.names.add(urlsplit(o).hostname)
        self.port: int | None = None  # set once bound (names the cookie)
        #: websocket paths served by the studio itself instead of viser (``/drive``), each
        #: ``{path: async handler(connection)}``, reached only through the checks above
        self.routes: dict = {}
        self.refused = 0  # requests turned away (for tests and the log)
        self.last_refusal = ""
        self._lock = threading.Lock()

    # ---- the checks -----------------------------------------------------------------------
    def host_ok(self, host_header: str | None) -> bool:
        if not host_header:
            return False
        name = _host_name(host_header)
        try:
            ipaddress.ip_address(name)
            return True  # an IP literal cannot be re-pointed by DNS
        except ValueError:
            return name in self.names

    def origin_ok(self, origin: str | None, host_header: str) -> bool:
        if origin is None:
            return True  # not sent by a browser (scripts still need the token)
        o = origin.strip().rstrip("/").lower()
        if "*" in self.allow_origins or o in self.allow_origins:
            return True
        parts = urlsplit(o)
        return parts.scheme in ("http", "https") and parts.netloc == host_header.strip().lower()

    def _token_ok(self, value: str | None) -> bool:
        return bool(value) and hmac.compare_digest(value.encode(), self.token.encode())

    def token_in(self, request) -> tuple[bool, bool]:
        """(authorised, came in the query string)."""
        if self.token is None:
            return True, False
        query = parse_qs(urlsplit(request.path).query)
        if any(self._token_ok(v) for v in query.get("token", [])):
            return True, True
        auth = request.headers.get("Authorization", "")
        scheme, _, value = auth.partition(" ")
        if scheme.lower() in ("token", "bearer") and self._token_ok(value.strip()):
            return True, False
        raw = request.headers.get("Cookie")
        if raw and self.port is not None:
            jar = SimpleCookie()
            try:
                jar.load(raw)
            except Exception:  # a malformed cookie header is just not a token
                return False, False
            morsel = jar.get(cookie_name(self.port))
            if morsel is not None and self._token_ok(morsel.value):
                return True, False
        return False, False

    def refusal(self, request) -> tuple[str | None, bool]:
        """``(why it is refused or None, token came in the query string)``."""
        hosts = request.headers.get_all("Host")
        host = hosts[0] if len(hosts) == 1 else None
        if not self.host_ok(host):
            return f"Host {', '.join(hosts) or None!r} is not a name of this server", False
        origins = request.headers.get_all("Origin")
        if len(origins) > 1:
            return "more than one Origin header", False
        origin = origins[0] if origins else None
        if not self.origin_ok(origin, host):
            return (f"Origin {origin!r} is not this studio's page (start the studio with "
                    f"--allow-origin to allow it)"), False
        ok, in_query = self.token_in(request)
        if not ok:
            return ("this server needs its access token. Open the URL the server printed "
                    "(it ends in ?token=...)"), False
        return None, in_query

    # ---- viser's hook ---------------------------------------------------------------------
    def wrap(self, inner):
        """A ``process_request`` that checks first, then calls viser's ``inner`` one."""
        from websockets.datastructures import Headers
        from websockets.http11 import Response

        def process_request(connection, request):
            try:
                why, in_query = self.refusal(request)
            except Exception as exc:  # a request too odd to judge is refused, not a 500
                why, in_query = f"malformed request ({type(exc).__name__})", False
            if why is not None:
                with self._lock:
                    self.refused += 1
                    self.last_refusal = why
                body = f"manikin studio: {why}.\n".encode()
                return Response(http.HTTPStatus.FORBIDDEN, "Forbidden",
                                Headers({"Content-Type": "text/plain; charset=utf-8",
                                         "Content-Length": str(len(body))}), body)
            response = inner(connection, request) if inner is not None else None
            if response is not None:
                response.headers["X-Content-Type-Options"] = "nosniff"
                response.headers["X-Frame-Options"] = "DENY"
                if in_query and self.port is not None:
                    response.headers["Set-Cookie"] = (
                        f"{cookie_name(self.port)}={self.token}; Path=/; HttpOnly; "
                        f"SameSite=Strict")
            return response

        return process_request

    def route(self, inner):
        """The websocket handler: a connection to a path in ``routes`` goes to its handler,
        every other one to viser's ``inner``."""
        async def handler(connection):
            path = urlsplit(connection.request.path).path
            await self.routes.get(path, inner)(connection)

        return handler


# ---- building viser's server with the guard -------------------------------------------------
class _Delegate:
    """Attribute access forwarded to ``target`` except for ``overrides``."""

    def __init__(self, target, **overrides):
        self._target = target
        self.__dict__.update(overrides)

    def __getattr__(self, name):
        return getattr(self._target, name)


_BUILD_LOCK = threading.Lock()
_current_guard: RequestGuard | None = None


def _install_hook() -> None:
    """Route viser's call of ``websockets.asyncio.server.serve`` through ``_serve`` (once)."""
    from viser.infra import _infra

    if isinstance(_infra.websockets, _Delegate):
        return
    import websockets
    import websockets.asyncio.server as real_server

    real_serve = real_server.serve

    def _serve(handler, host, port, *args, process_request=None, max_size=None, **kw):
        guard = _current_guard
        if guard is None:  # a plain viser server built elsewhere in this process
            return real_serve(handler, host, port, *args, process_request=process_request,
                              max_size=max_size, **kw)
        return real_serve(guard.route(handler), host, port, *args,
                          process_request=guard.wrap(process_request), max_size=MAX_MESSAGE, **kw)

    server_ns = _Delegate(real_server, serve=_serve)
    _infra.websockets = _Delegate(websockets, asyncio=_Delegate(websockets.asyncio,
                                                                server=server_ns))


def guarded_viser_server(host: str, port: int, guard: RequestGuard, *, verbose: bool = False):
    """A started ``viser.ViserServer`` on ``host:port`` whose every request passes ``guard``
    first. (viser binds inside its constructor, on its own thread, while this one waits: the
    guard is handed over through a module slot held under a lock for that time.)"""
    import io

    import viser

    global _current_guard
    _install_hook()
    with _BUILD_LOCK:
        _current_guard = guard
        try:
            out = contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO())
            with out:
                server = viser.ViserServer(host=host, port=port, verbose=verbose)
        finally:
            _current_guard = None
    guard.port = server.get_port()
    return server
