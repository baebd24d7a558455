"""The dashboard's web server (Tornado), in a thread of its own beside the ROS executor.

Three kinds of path, every other one a 404:

* ``/``: the page (``static/index.html``, the robot's namespace in its title);
* ``/static/...``: the page's script and style, and the pinned uPlot with its licence
  (``static/vendor/``); nothing outside that folder;
* ``/events``: server-sent events, one JSON frame of :class:`.state.DashboardState` at
  ``update_rate``. Each browser gets at most one frame in flight: while its last one is still
  unsent (a stalled or slow client), the next is dropped for it and counted, so a browser that
  never reads holds one frame of memory and never slows the robot's side.

It serves and reads nothing else: the dashboard commands nothing.
"""
from __future__ import annotations

import asyncio
import html
import ipaddress
import json
import pathlib
import threading
import time
from typing import Callable, Dict, Optional

import tornado.httpserver
import tornado.netutil
import tornado.web
from tornado.ioloop import PeriodicCallback

STATIC = pathlib.Path(__file__).resolve().parent / "static"
MAX_CLIENTS = 32


def is_loopback(address: str) -> bool:
    """Whether ``address`` (an IP or 'localhost') is on this machine only."""
    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        return False


class _Client:
    __slots__ = ("handler", "pending", "sent", "dropped", "done")

    def __init__(self, handler) -> None:
        self.handler = handler
        self.pending = None          # the Future of the frame in flight
        self.sent = 0
        self.dropped = 0
        self.done = asyncio.get_running_loop().create_future()


class DashboardServer:
    """Serve ``state`` on ``bind``:``port`` (0: a free port, :attr:`port` tells which)."""

    def __init__(self, state, port: int = 8080, bind: str = "127.0.0.1",
                 update_rate: float = 10.0,
                 log: Optional[Callable[[str], None]] = None) -> None:
        self.state = state
        self.bind, self.requested_port = bind, int(port)
        self.update_rate = float(update_rate)
        self.log = log or (lambda text: None)
        self.port: Optional[int] = None
        self.clients: Dict[int, _Client] = {}
        self.frames = 0              # frames made
        self.dropped = 0             # frames a client had no room for, all clients
        self._loop: Optional[asyncio.AbstractEventLoop] = None
        self._thread: Optional[threading.Thread] = None
        self._ready = threading.Event()
        self._error: Optional[BaseException] = None

    # -- life --------------------------------------------------------------------------------
    def start(self) -> "DashboardServer":
        """Bind and serve in a thread; raises OSError when the port cannot be bound."""
        self._thread = threading.Thread(target=self._run, name="dashboard", daemon=True)
        self._thread.start()
        self._ready.wait(30.0)
        if self._error is not None:
            raise self._error
        return self

    def stop(self) -> None:
        if self._loop is not None and self._loop.is_running():
            self._loop.call_soon_threadsafe(self._loop.stop)
        if self._thread is not None:
            self._thread.join(10.0)

    @property
    def url(self) -> str:
        host = self.bind if ":" not in self.bind else f"[{self.bind}]"
        return f"http://{host}:{self.port}/"

    def _run(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        self._loop = loop
        try:
            server = self._make_server()
        except BaseException as exc:  # noqa: BLE001 - handed to start()
            self._error = exc
            self._ready.set()
            loop.close()
            return
        ticker = PeriodicCallback(self._tick, 1000.0 / self.update_rate)
        ticker.start()
        self._ready.set()
        try:
            loop.run_forever()
        finally:
            ticker.stop()
            server.stop()
            for client in list(self.clients.values()):
                client.handler.finish_stream()
            loop.run_until_complete(asyncio.sleep(0))
            loop.close()

    def _make_server(self):
        app = tornado.web.Application([
            (r"/", _Page, {"server": self}),
            (r"/events", _Events, {"server": self}),
            (r"/static/(.*)", _Static, {"path": str(STATIC)}),
        ], default_handler_class=_NotFound, compress_response=True,
            log_function=self._log_request)
        sockets = tornado.netutil.bind_sockets(self.requested_port, address=self.bind)
        self.port = sockets[0].getsockname()[1]
        server = tornado.httpserver.HTTPServer(app, xheaders=False)
        server.add_sockets(sockets)
        return server

    def _log_request(self, handler) -> None:
        """Only what went wrong on our side; a browser's 404 is not news."""
        if handler.get_status() >= 500:
            self.log(f"{handler.get_status()} {handler.request.method} {handler.request.uri}")

    # -- frames ------------------------------------------------------------------------------
    def _tick(self) -> None:
        if not self.clients:
            return
        frame = self.state.frame()
        self.frames += 1
        frame["server"] = {"clients": len(self.clients), "frames": self.frames,
                           "dropped": self.dropped, "update_rate": self.update_rate,
                           "time": time.time()}
        data = ("data: " + json.dumps(frame, allow_nan=False, separators=(",", ":"))
                + "\n\n")
        for client in list(self.clients.values()):
            self._send(client, data)

    def _send(self, client: _Client, data: str) -> None:
        if client.pending is not None and not client.pending.done():
            client.dropped += 1           # its last frame is still unsent: this one is not
            self.dropped += 1
            return
        try:
            client.handler.write(data)
            client.pending = client.handler.flush()
            client.sent += 1
        except Exception:  # noqa: BLE001 - the stream closed under us
            self.leave(client.handler)

    def join(self, handler) -> Optional[_Client]:
        if len(self.clients) >= MAX_CLIENTS:
            return None
        client = _Client(handler)
        self.clients[id(handler)] = client
        return client

    def leave(self, handler) -> None:
        client = self.clients.pop(id(handler), None)
        if client is not None and not client.done.done():
            client.done.set_result(None)


class _Base(tornado.web.RequestHandler):
    def set_default_headers(self) -> None:
        self.set_header("X-Content-Type-Options", "nosniff")
        self.set_header("Cache-Control", "no-store")

    def check_xsrf_cookie(self) -> None:     # GET only: nothing to forge
        return None


class _NotFound(_Base):
    def prepare(self) -> None:
        self.send_error(404)


class _Page(_Base):
    def initialize(self, server: DashboardServer) -> None:
        self.server = server

    def get(self) -> None:
        text = (STATIC / "index.html").read_text()
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.write(text.replace("{{namespace}}", html.escape(self.server.state.namespace)))


class _Events(_Base):
    def initialize(self, server: DashboardServer) -> None:
        self.server = server
        self.client: Optional[_Client] = None

    async def get(self) -> None:
        self.client = self.server.join(self)
        if self.client is None:
            self.send_error(503)
            return
        self.set_header("Content-Type", "text/event-stream")
        self.write("retry: 1000\n\n")
        try:
            await self.flush()
            await self.client.done
        except Exception:  # noqa: BLE001 - the browser went away
            pass
        finally:
            self.server.leave(self)

    def finish_stream(self) -> None:
        """The server stops: end this stream."""
        self.server.leave(self)

    def on_connection_close(self) -> None:
        self.server.leave(self)


class _Static(tornado.web.StaticFileHandler):
    def set_extra_headers(self, path: str) -> None:
        self.set_header("X-Content-Type-Options", "nosniff")

    async def get(self, path: str, include_body: bool = True) -> None:
        try:
            await super().get(path, include_body)
        except tornado.web.HTTPError as exc:    # outside the folder, or a folder: not ours
            if exc.status_code == 403:
                raise tornado.web.HTTPError(404) from None
            raise
