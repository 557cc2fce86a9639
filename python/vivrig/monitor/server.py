"""The monitor's web server: the page, its static files and one websocket per client, on a
thread of its own with its own event loop.

Security, by default: it binds to 127.0.0.1 (another address needs `public`, said on the
command line as --public); it is read-only; the one control (the supervisor's controlled
stop) exists only with `allow_stop` and needs the run's token; a request whose Host header is
not one of the served address's names is refused (DNS rebinding: a page of another site whose
name was made to resolve to this machine sends its own name as Host), and so is a websocket
or stop whose Origin is not one of them (cross-site websocket hijacking); the page puts every
value from a run into the document as text, never as markup.
"""

from __future__ import annotations

import asyncio
import contextlib
import ipaddress
import json
import re
import secrets
import socket
import struct
import threading
from importlib import resources
from pathlib import Path

from aiohttp import WSMsgType, web

from vivrig.errors import ConfigError
from vivrig.monitor.campaign import campaign_status
from vivrig.monitor.store import RunStore

STATIC = {"monitor.js": "text/javascript", "uPlot.iife.min.js": "text/javascript",
          "campaign.js": "text/javascript", "uPlot.min.css": "text/css", "monitor.css": "text/css",
          "uPlot.LICENSE": "text/plain"}  # fmt: skip
FRAME_HZ = 20.0
SEND_TIMEOUT_S = 3.0  # a client that cannot take a frame in this long has stopped reading


class MonitorServer:
    """Serve `store` at http://host:port/ until `stop()`."""

    def __init__(
        self,
        store: RunStore | None,
        host: str = "127.0.0.1",
        port: int = 8765,
        allow_stop: bool = False,
        campaign: Path | None = None,
    ):
        """Serve a run's `store`, or with `campaign` (and no store) a campaign folder's progress."""
        self.store, self.host, self.port, self.allow_stop = store or RunStore(), host, port, allow_stop
        self.campaign = campaign
        self.hosts: frozenset[str] = frozenset()  # the Host values this server answers, once bound
        self.token = secrets.token_urlsafe(16)
        self.clients = 0
        self.served_pages = 0  # websockets ever opened: a page was there to be closed
        self.dropped_clients = 0
        self._frames: dict[tuple[int, float, int], bytes] = {}
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._serve, name="vivrig-monitor", daemon=True)

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def start(self) -> MonitorServer:
        self._thread.start()
        self._ready.wait(10.0)
        if self._error is not None:
            raise ConfigError(
                f"monitor: cannot serve on {self.host}:{self.port} ({self._error}); pick another HOST:PORT"
            )
        return self

    def stop(self) -> None:
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._stopping.set)
        self._thread.join(10.0)

    # --- the server's own thread ------------------------------------------------------------
    def _serve(self) -> None:
        self._loop = asyncio.new_event_loop()
        try:
            self._loop.run_until_complete(self._main())
        except BaseException as err:  # reported to start(); the run itself goes on without us
            self._error = err
            self._ready.set()

    async def _main(self) -> None:
        self._stopping = asyncio.Event()
        app = web.Application(middlewares=[self._host_check])
        app.add_routes([web.get("/", self._index), web.get("/static/{name}", self._static),
                        web.get("/ws", self._ws), web.post("/stop", self._stop),
                        web.get("/campaign.json", self._campaign),
                        web.get("/records/{name}", self._record)])  # fmt: skip
        runner = web.AppRunner(app, access_log=None)
        await runner.setup()
        site = web.TCPSite(runner, self.host, self.port)
        await site.start()
        server = site._server
        assert server is not None and hasattr(server, "sockets"), "a started TCP site has its sockets"
        self.port = server.sockets[0].getsockname()[1]  # the port chosen for port 0
        self.hosts = served_names(self.host, self.port)
        self._ready.set()
        await self._stopping.wait()
        await runner.cleanup()

    async def _index(self, request: web.Request) -> web.Response:
        name = "campaign.html" if self.campaign is not None else "index.html"
        page = resources.files("vivrig.monitor").joinpath(f"static/{name}").read_text(encoding="utf-8")
        return web.Response(text=page, content_type="text/html", headers=_NO_FRAMING)

    async def _static(self, request: web.Request) -> web.Response:
        name = request.match_info["name"]
        if name not in STATIC:
            raise web.HTTPNotFound()
        body = resources.files("vivrig.monitor").joinpath(f"static/{name}").read_bytes()
        return web.Response(body=body, content_type=STATIC[name], headers=_NO_FRAMING)

    async def _campaign(self, request: web.Request) -> web.Response:
        if self.campaign is None:
            raise web.HTTPNotFound()
        status = await asyncio.get_running_loop().run_in_executor(None, campaign_status, self.campaign)
        return web.json_response(_finite(status), headers=_NO_FRAMING)

    async def _record(self, request: web.Request) -> web.StreamResponse:
        """A campaign run's record, by its file name in runs/ (nothing else is served)."""
        name = request.match_info["name"]
        if self.campaign is None or not re.fullmatch(r"[0-9a-f]{16}\.h5", name):
            raise web.HTTPNotFound()
        path = self.campaign / "runs" / name
        if not path.is_file():
            raise web.HTTPNotFound()
        return web.FileResponse(path, headers={"Content-Disposition": f"attachment; filename={name}"})

    @web.middleware
    async def _host_check(self, request: web.Request, handler):
        if request.host.lower() not in self.hosts:
            answers = ", ".join(sorted(self.hosts))
            raise web.HTTPMisdirectedRequest(
                text=f"Host {request.host!r} is not this monitor's address (it answers {answers})"
            )
        return await handler(request)

    def _same_origin(self, request: web.Request) -> bool:
        origin = request.headers.get("Origin")
        # a browser always sends Origin on a websocket; a script without one is not a page
        # another site could have opened, so it cannot be the hijacking this check defeats.
        # The Origin is held to the served address's names, never to the client's own Host.
        return origin is None or (origin.startswith("http://") and origin[7:].lower() in self.hosts)

    async def _stop(self, request: web.Request) -> web.Response:
        if not self.allow_stop:
            raise web.HTTPForbidden(text="this monitor is read-only (start it with --allow-stop)")
        if not self._same_origin(request):
            raise web.HTTPForbidden(text="cross-origin request refused")
        if not secrets.compare_digest(request.headers.get("X-Vivrig-Token", ""), self.token):
            raise web.HTTPForbidden(text="wrong or missing token")
        if not self.store.request_stop():
            raise web.HTTPConflict(text="no run to stop")
        return web.json_response({"stopping": True})

    async def _ws(self, request: web.Request) -> web.WebSocketResponse:
        if not self._same_origin(request):
            raise web.HTTPForbidden(text="cross-origin websocket refused")
        ws = web.WebSocketResponse(heartbeat=10.0)
        await ws.prepare(request)
        self.clients += 1
        self.served_pages += 1
        want = {"window": 10.0, "bins": 600}
        hello = {"hello": True, "allow_stop": self.allow_stop, "frame_hz": FRAME_HZ}
        await ws.send_str(json.dumps(hello))
        reader = asyncio.ensure_future(self._read(ws, want))
        sent_version, sent_want = -1, None
        try:
            while not ws.closed and not self._stopping.is_set():
                if self.store.version != sent_version or want != sent_want:
                    sent_version, sent_want = self.store.version, dict(want)
                    msg = self._frame(sent_version, want["window"], int(want["bins"]))
                    try:
                        await asyncio.wait_for(ws.send_bytes(msg), SEND_TIMEOUT_S)
                    except TimeoutError:  # it stopped reading: dropped, and counted
                        self.dropped_clients += 1
                        break
                    except ConnectionError:  # it went away (a closed page, a lost link)
                        break
                await asyncio.sleep(1.0 / FRAME_HZ)
        finally:
            reader.cancel()
            self.clients -= 1
            await ws.close()
        return ws

    def _frame(self, version: int, window: float, bins: int) -> bytes:
        """One frame message, made once per store version and view and shared by every client
        that shows that view (five clients cost one envelope, not five)."""
        key = (version, window, bins)
        if key not in self._frames:
            if self._frames and next(iter(self._frames))[0] != version:
                self._frames.clear()
            self.store.server_stats = {"clients": self.clients, "dropped_clients": self.dropped_clients}
            header, payload = self.store.frame(window, bins)
            head = json.dumps(_finite(header), allow_nan=False).encode()
            self._frames[key] = struct.pack("<I", len(head)) + head + payload.tobytes()
        return self._frames[key]

    async def _read(self, ws: web.WebSocketResponse, want: dict) -> None:
        async for msg in ws:
            if msg.type != WSMsgType.TEXT:
                continue
            try:
                ask = json.loads(msg.data)
                want["window"] = min(max(float(ask.get("window", want["window"])), 0.0), 1e6)
                want["bins"] = int(min(max(int(ask.get("bins", want["bins"])), 10), 4000))
            except (ValueError, TypeError, AttributeError):
                continue  # a malformed request changes nothing


def is_loopback(host: str) -> bool:
    """Whether `host` (a name or an address) is this machine's loopback only."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def served_names(host: str, port: int) -> frozenset[str]:
    """The `Host` header values a server bound to `host`:`port` answers: the address it was
    given, and for loopback or an any-address bind the names and addresses a user would type
    (this machine's name and its own addresses), never a name that only resolves here."""
    names = {host}
    if is_loopback(host) or host in ("0.0.0.0", "::", ""):
        names |= {"localhost", "127.0.0.1", "[::1]"}
    if host in ("0.0.0.0", "::", ""):
        own = {socket.gethostname(), socket.getfqdn()}
        for name in list(own):
            with contextlib.suppress(OSError):  # a name that does not resolve adds nothing
                own |= {str(a[4][0]) for a in socket.getaddrinfo(name, None)}
        names |= {f"[{n}]" if ":" in n else n for n in own}
    names = {f"[{n}]" if ":" in n and not n.startswith("[") else n for n in names}
    names -= {"0.0.0.0", "[::]", ""}
    bare = {n.lower() for n in names} if port == 80 else set()  # a browser leaves out port 80
    return frozenset({f"{n.lower()}:{port}" for n in names} | bare)


_NO_FRAMING = {"X-Frame-Options": "DENY", "Content-Security-Policy": "default-src 'self'; connect-src 'self'",
               "X-Content-Type-Options": "nosniff"}  # fmt: skip


def _finite(x):
    """JSON has no NaN: a non-finite reading (a sensor fault) travels as null."""
    if isinstance(x, float):
        return x if x == x and abs(x) != float("inf") else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x
