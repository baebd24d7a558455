"""A client of the Foxglove WebSocket protocol (subprotocol ``foxglove.sdk.v1``), written for the
tests from the protocol's description, not from the server's code: it reads ``serverInfo`` and
``advertise``, subscribes to channels by topic, and collects ``messageData`` frames (opcode 1:
subscription id u32, log time u64, payload), as the Foxglove app does. It runs its own asyncio
loop in a thread, so a test keeps spinning its ROS probe meanwhile."""
from __future__ import annotations

import asyncio
import json
import struct
import threading
import time
from typing import Dict, List, Sequence, Tuple

from tornado.websocket import websocket_connect

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def decode_message_data(frame: bytes) -> Tuple[int, int, bytes]:
    """(subscription id, log time ns, payload) of a binary messageData frame."""
    assert frame[0] == MESSAGE_DATA, f"opcode {frame[0]}"
    sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
    return sub_id, log_time, bytes(frame[13:])


class FoxgloveClient:
    """Connect to ``url`` (ws://host:port) and subscribe to ``topics``. :attr:`received` maps a
    topic to its (log time, payload) pairs; :attr:`channels` the advertised channels by topic.
    ``stall=True`` subscribes and then never reads another frame (tornado's read queue holds
    one message, so the socket's buffers fill and the server has to drop for it)."""

    def __init__(self, url: str, topics: Sequence[str], stall: bool = False) -> None:
        self.url, self.topics, self.stall = url, list(topics), stall
        self.server_info: dict = {}
        self.channels: Dict[str, dict] = {}
        self.received: Dict[str, List[Tuple[int, bytes]]] = {t: [] for t in self.topics}
        self.error: BaseException | None = None
        self._subscribed = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> "FoxgloveClient":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(30)

    def wait_subscribed(self, timeout: float = 60.0) -> None:
        if not self._subscribed.wait(timeout):
            raise AssertionError(f"no advertise of {self.topics} from {self.url}: "
                                 f"{self.error!r}, advertised {sorted(self.channels)}")

    def count(self, topic: str) -> int:
        return len(self.received[topic])

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # noqa: BLE001 - reported by the test's assertions
            self.error = exc

    async def _main(self) -> None:
        ws = await websocket_connect(self.url, subprotocols=[SUBPROTOCOL])
        try:
            assert ws.selected_subprotocol == SUBPROTOCOL, ws.selected_subprotocol
            by_id: Dict[int, str] = {}
            deadline = time.monotonic() + 60
            while not self._subscribed.is_set() and time.monotonic() < deadline:
                text = await asyncio.wait_for(ws.read_message(), 60)
                assert isinstance(text, str), "a binary frame before any subscription"
                op = json.loads(text)
                if op["op"] == "serverInfo":
                    self.server_info = op
                elif op["op"] == "advertise":
                    for ch in op["channels"]:
                        self.channels[ch["topic"]] = ch
                if all(t in self.channels for t in self.topics):
                    subs = [{"id": i, "channelId": self.channels[t]["id"]}
                            for i, t in enumerate(self.topics)]
                    by_id = {i: t for i, t in enumerate(self.topics)}
                    await ws.write_message(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    self._subscribed.set()
            while not self._stop.is_set():
                if self.stall:
                    await asyncio.sleep(0.05)
                    continue
                try:
                    frame = await asyncio.wait_for(ws.read_message(), 0.2)
                except asyncio.TimeoutError:
                    continue
                if frame is None:
                    raise ConnectionError("the server closed the connection")
                if isinstance(frame, bytes):
                    sub_id, log_time, payload = decode_message_data(frame)
                    self.received[by_id[sub_id]].append((log_time, payload))
        finally:
            stream = ws.protocol.stream if ws.protocol is not None else None
            ws.close()
            if stream is not None:
                stream.close()                   # the TCP connection, now (not after 5 s)
