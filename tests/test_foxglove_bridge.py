"""The dashboard's Foxglove bridge without ROS (issue 35, item 5): a protocol client sees the
advertised channels with a schema it can decode on its own, gets the forwarded bytes unchanged,
and a stalled viewer never holds the forwarding up. A missing SDK and a port in use are one
clear error."""
import socket
import sys
import time

import pytest

pytest.importorskip("foxglove")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from foxglove_client import FoxgloveClient  # noqa: E402
from scalf_energy_ros.bag.typestore import register_embedded, typestore  # noqa: E402
from scalf_energy_ros.dashboard.foxglove_bridge import FoxgloveBridge, FoxgloveError  # noqa: E402

DIAG = "diagnostic_msgs/msg/DiagnosticArray"


def _diagnostics(n: int, text: str = "receiving"):
    """A DiagnosticArray (nested types: Header, DiagnosticStatus, KeyValue) as CDR bytes."""
    store = typestore()
    T = store.types
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=n, nanosec=7),
                                      frame_id="")
    status = T["diagnostic_msgs/msg/DiagnosticStatus"](
        level=1, name="/energy_monitor: cylinder sensors", message=text, hardware_id="scalf",
        values=[T["diagnostic_msgs/msg/KeyValue"](key="samples_used", value=str(n))])
    msg = T[DIAG](header=header, status=[status])
    return msg, bytes(store.serialize_cdr(msg, DIAG))


@pytest.fixture
def bridge():
    b = FoxgloveBridge(0, "127.0.0.1", name="test")
    b.add("/diagnostics", DIAG, typestore().generate_msgdef(DIAG, ros_version=2)[0])
    yield b
    b.stop()


def _until(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, what
        time.sleep(0.02)                          # waiting for a condition, not a result


def test_a_client_decodes_the_forwarded_bytes_from_the_advertised_schema_alone(bridge):
    with FoxgloveClient(bridge.url, ["/diagnostics"]) as client:
        client.wait_subscribed()
        channel = client.channels["/diagnostics"]
        assert (channel["encoding"], channel["schemaEncoding"], channel["schemaName"]) == \
            ("cdr", "ros2msg", DIAG)
        _until(lambda: bridge.subscriptions == 1, 30, "the subscription")
        msg, data = _diagnostics(42)
        bridge.forward("/diagnostics", data, 123_456_789)
        _until(lambda: client.count("/diagnostics") >= 1, 30, "the message")
    log_time, payload = client.received["/diagnostics"][0]
    assert log_time == 123_456_789 and payload == data
    # a store that knows nothing but what the channel advertised
    store = get_typestore(Stores.EMPTY)
    assert register_embedded(store, DIAG, channel["schema"])
    got = store.deserialize_cdr(payload, DIAG)
    assert got.header.stamp.sec == 42 and got.status[0].message == "receiving"
    assert got.status[0].values[0].key == "samples_used" and got.status[0].values[0].value == "42"


def test_a_channel_nobody_subscribes_to_forwards_nothing(bridge):
    _, data = _diagnostics(1)
    for _ in range(100):
        bridge.forward("/diagnostics", data, 1)
    assert bridge.forwarded == 0


def test_a_stalled_viewer_never_holds_the_forwarding_up(bridge):
    """A viewer that subscribes and never reads, beside one that reads: 20,000 messages of
    ~0.5 kB go out without waiting for the stalled one, and the live one gets the last."""
    with FoxgloveClient(bridge.url, ["/diagnostics"], stall=True) as stalled, \
            FoxgloveClient(bridge.url, ["/diagnostics"]) as live:
        stalled.wait_subscribed()
        live.wait_subscribed()
        _until(lambda: bridge.subscriptions == 2, 30, "both subscriptions")
        messages = [_diagnostics(i, "x" * 400)[1] for i in range(200)]
        for i in range(20_000):
            bridge.forward("/diagnostics", messages[i % 200], i)
        _until(lambda: live.received["/diagnostics"]
               and live.received["/diagnostics"][-1][0] == 19_999, 60, "the last message")
        assert bridge.forwarded == 20_000 and stalled.count("/diagnostics") == 0
        # nor the shutdown: the SDK's own stop may wait for the stalled viewer forever, or
        # drop it when its queue is full (which of the two is the SDK's, and timing); the
        # bridge's stop returns by its timeout either way (bounded generously: a hang, not
        # a speed, is what fails here)
        began = time.monotonic()
        bridge.stop(timeout=1.0)
        assert time.monotonic() - began < 15.0, "stop() waited for a stalled viewer"
    assert bridge.stop(timeout=30.0)          # once it has gone, the server stops


def test_a_port_in_use_is_one_clear_error():
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    try:
        with pytest.raises(FoxgloveError) as err:
            FoxgloveBridge(taken.getsockname()[1])
    finally:
        taken.close()
    text = str(err.value)
    assert text.startswith("cannot serve Foxglove on 127.0.0.1:") and "in use" in text, text
    assert "\n" not in text and "os error" not in text


def test_without_the_sdk_the_bridge_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "foxglove", None)     # import foxglove raises ImportError
    with pytest.raises(FoxgloveError, match="needs the foxglove-sdk package"):
        FoxgloveBridge(0)
