"""A real browser for the tests: headless Chromium, driven over the DevTools protocol with
Tornado's WebSocket client (the dashboard's own dependency; no driver to install).

``chromium`` is Debian's package (``apt-get install chromium``; .ci/run installs it). Where it
is missing, the tests that need it skip and say so."""
from __future__ import annotations

import asyncio
import base64
import json
import re
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
MISSING = ("Debian's chromium is not installed (apt-get install chromium; .ci/run installs "
           "it): the dashboard's page is tested in a real browser only where it is")


class Browser:
    """One headless Chromium with one page; a context manager that ends it by PID."""

    def __init__(self, width: int = 1400, height: int = 1100) -> None:
        self.profile = tempfile.mkdtemp(prefix="chromium-")
        self.proc = subprocess.Popen(
            [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
             "--disable-dev-shm-usage", "--no-first-run", "--remote-debugging-port=0",
             "--remote-debugging-address=127.0.0.1", f"--user-data-dir={self.profile}",
             f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.loop = asyncio.new_event_loop()
        self.ws = None
        self._id = 0
        try:
            self._connect()
        except BaseException:
            self.close()
            raise

    def _connect(self, timeout: float = 60.0) -> None:
        from tornado.websocket import websocket_connect
        deadline = time.monotonic() + timeout
        port = None
        while port is None:
            assert time.monotonic() < deadline, "chromium did not start its DevTools server"
            line = self.proc.stderr.readline()
            assert line or self.proc.poll() is None, "chromium ended at start"
            m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", line)
            if m:
                port = int(m.group(1))
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as r:
            page = next(t for t in json.loads(r.read()) if t["type"] == "page")

        async def connect():                 # on this loop: Tornado binds to the running one
            return await websocket_connect(page["webSocketDebuggerUrl"],
                                           max_message_size=64 * 2 ** 20)
        self.ws = self.loop.run_until_complete(connect())
        # the pipe must not fill: drain chromium's log in the background (ends with it)
        threading.Thread(target=lambda: [None for _ in self.proc.stderr], daemon=True).start()

    def call(self, method: str, timeout: float = 30.0, **params) -> dict:
        """One DevTools command; its result."""
        self._id += 1
        ident = self._id

        async def run():
            await self.ws.write_message(json.dumps({"id": ident, "method": method,
                                                    "params": params}))
            while True:
                msg = json.loads(await self.ws.read_message())
                if msg.get("id") == ident:
                    return msg
        msg = self.loop.run_until_complete(asyncio.wait_for(run(), timeout))
        assert "error" not in msg, msg
        return msg["result"]

    def open(self, url: str) -> None:
        self.call("Page.enable")
        self.call("Page.navigate", url=url)

    def evaluate(self, expression: str):
        """A JavaScript expression's value (JSON-able)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float, what: str):
        """Poll ``expression`` until it is truthy; its value."""
        deadline = time.monotonic() + timeout
        while True:
            result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
            # an exception: the page is not there yet (still loading, or reloading)
            value = None if "exceptionDetails" in result else result["result"].get("value")
            if value:
                return value
            assert time.monotonic() < deadline, f"no {what} in {timeout} s"
            time.sleep(0.1)                          # polling a condition, not a result

    def screenshot(self, path) -> None:
        data = self.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)
        with open(path, "wb") as f:
            f.write(base64.b64decode(data["data"]))

    def close(self) -> None:
        if self.ws is not None:
            self.ws.close()
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.loop.close()
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> "Browser":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
