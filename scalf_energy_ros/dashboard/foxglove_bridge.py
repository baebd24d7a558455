"""The Foxglove WebSocket protocol beside the page (``foxglove_port``; docs/dashboard.md).

The Foxglove app (and any client of the ``foxglove.sdk.v1`` subprotocol) opens the robot's
topics live, with the shipped layout (config/layouts/scalf_energy.foxglove.json) and no ROS on
the viewer's side. Each topic is one channel: its messages are forwarded as the CDR bytes that
came off the bus (schema encoding ``ros2msg``, the type's full definition, as rosbag2 writes
it in an MCAP bag), so the app decodes the very message the monitor published and this side
converts nothing. A channel nobody subscribes to costs one check a message.

The server is the ``foxglove-sdk`` package's (its own threads, not the executor's). A slow or
stalled viewer holds at most ``BACKLOG`` messages: the oldest is dropped, never the robot's
side slowed. Nothing a viewer sends reaches the robot: no client publishing, parameters or
services are offered.
"""
from __future__ import annotations

import re
import threading
from typing import Dict, Optional

from ..errors import ScalfError

BACKLOG = 1024          # messages queued per viewer before the oldest is dropped
STOP_TIMEOUT = 2.0      # s a shutdown waits for the viewers' connections to close


class FoxgloveError(ScalfError):
    """The Foxglove server cannot start (the SDK is missing, the port is taken)."""


class _Subscriptions:
    """The SDK's ServerListener: how many viewer subscriptions are open (its threads call it)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.open = 0

    def on_subscribe(self, client, channel) -> None:
        with self._lock:
            self.open += 1

    def on_unsubscribe(self, client, channel) -> None:
        with self._lock:
            self.open -= 1


class FoxgloveBridge:
    """A Foxglove WebSocket server on ``bind``:``port`` (0: a free port, :attr:`port`)."""

    def __init__(self, port: int, bind: str = "127.0.0.1", name: str = "scalf_energy_ros") -> None:
        try:
            import foxglove
        except ImportError:
            raise FoxgloveError("the Foxglove bridge needs the foxglove-sdk package "
                                "(pip install foxglove-sdk)") from None
        self._foxglove = foxglove
        self.context = foxglove.Context()
        self._subscriptions = _Subscriptions()
        try:
            self.server = foxglove.start_server(name=name, host=bind, port=int(port),
                                                context=self.context,
                                                server_listener=self._subscriptions,
                                                message_backlog_size=BACKLOG)
        except Exception as exc:  # noqa: BLE001 - the SDK raises its own RuntimeError kinds
            why = re.sub(r" \(os error \d+\)$", "", str(exc).removeprefix("FoxgloveError: "))
            raise FoxgloveError(f"cannot serve Foxglove on {bind}:{port}: {why}") from None
        self.bind = bind
        self.channels: Dict[str, object] = {}
        self.forwarded = 0
        self._closer: Optional[threading.Thread] = None

    @property
    def port(self) -> int:
        return int(self.server.port)

    @property
    def subscriptions(self) -> int:
        """Viewer subscriptions open now, over all channels."""
        return self._subscriptions.open

    @property
    def url(self) -> str:
        return f"ws://{self.bind}:{self.port}"

    def add(self, topic: str, msgtype: str, msgdef: str) -> None:
        """Advertise ``topic`` of ROS type ``msgtype`` ('pkg/msg/Type') with its definition."""
        fg = self._foxglove
        self.channels[topic] = fg.Channel(
            topic, schema=fg.Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode()),
            message_encoding="cdr", context=self.context)

    def forward(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """One message's CDR bytes, to every viewer subscribed to ``topic``."""
        channel = self.channels[topic]
        if channel.has_sinks():
            channel.log(bytes(data), log_time=int(log_time_ns))
            self.forwarded += 1

    def stop(self, timeout: float = STOP_TIMEOUT) -> bool:
        """Close the channels and the server; False when a viewer held the shutdown beyond
        ``timeout`` s. The SDK's stop waits for every viewer's queue to drain, which a stalled
        viewer never does (foxglove-sdk 0.30.3), so it runs in a thread of its own and a node's
        shutdown never hangs on a viewer: the server's threads end with the process."""
        if self._closer is None:          # once: a second call waits for the same stop
            def close() -> None:
                for channel in self.channels.values():
                    channel.close()
                self.server.stop()
            self._closer = threading.Thread(target=close, name="foxglove-stop", daemon=True)
            self._closer.start()
        self._closer.join(timeout)
        return not self._closer.is_alive()
