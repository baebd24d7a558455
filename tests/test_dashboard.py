"""The dashboard's state and web server, without ROS (issue 35; docs/dashboard.md): bounded
series, the page and its static files, 404 for every other path, server-sent frames to
several clients, a reconnect, and a stalled client that never reads."""
import json
import socket
import time
import urllib.error
import urllib.request

import pytest

from scalf_energy_ros.dashboard.server import MAX_CLIENTS, DashboardServer, is_loopback
from scalf_energy_ros.dashboard.state import MAX_POINTS, DashboardState

LEGS = ["rf", "lf", "rh", "lh"]


def estimate(state, t, cost=700.0, **extra):
    state.add_estimate(t, {"energy_cost": cost, "predicted_energy_cost": 650.0,
                           "energy": 10.0 * t, "supply_power": 15000.0, **extra},
                       LEGS, [100.0, 200.0, 300.0, 400.0], [1.0, 2.0, 3.0, 4.0])


@pytest.fixture
def served():
    state = DashboardState("/robot1")
    server = DashboardServer(state, 0, "127.0.0.1", 20.0).start()
    yield state, server
    server.stop()


def get(server, path, timeout=10):
    try:
        with urllib.request.urlopen(server.url + path, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as exc:
        return exc.code, b""


class Events:
    """A server-sent-events client: its frames, read line by line."""

    def __init__(self, server, timeout=10):
        self.stream = urllib.request.urlopen(server.url + "events", timeout=timeout)

    def frame(self, deadline=10.0):
        end = time.monotonic() + deadline
        while time.monotonic() < end:
            line = self.stream.readline().decode()
            if line.startswith("data: "):
                return json.loads(line[6:])
        raise AssertionError("no frame")

    def close(self):
        self.stream.close()


def test_series_are_bounded_by_time_and_count():
    state = DashboardState("/", window=20.0)
    for i in range(3 * MAX_POINTS):
        estimate(state, 1000.0 + 0.001 * i)
    f = state.frame()
    assert len(f["power"]["t"]) == MAX_POINTS == len(f["power"]["legs"][0])
    for i in range(100):
        estimate(state, 2000.0 + 1.0 * i)                  # 1 Hz: the 20 s window binds
    f = state.frame()
    assert f["power"]["t"][0] >= -20.0 and f["power"]["t"][-1] == 0.0
    assert len(f["power"]["t"]) == 21


def test_bad_values_never_reach_the_page():
    state = DashboardState("/")
    estimate(state, float("nan"))                          # no stamp: ignored
    assert state.frame()["estimate"] is None
    estimate(state, 5.0, cost=float("inf"), distance_source="x" * 10_000)
    f = state.frame()
    assert f["estimate"]["energy_cost"] is None and len(f["estimate"]["distance_source"]) == 200
    json.dumps(f, allow_nan=False)
    for i in range(200):                                  # endless diagnostic names: capped
        state.set_diagnostic(f"node{i}: x", 0, "ok", {"k": "v"})
    assert len(state.frame()["diagnostics"]) == 64


def test_another_robot_or_a_clock_going_back_starts_the_series_over():
    state = DashboardState("/")
    estimate(state, 10.0)
    estimate(state, 11.0)
    estimate(state, 5.0)                                   # the clock went back (a new run)
    assert state.frame()["power"]["t"] == [0.0]
    state.add_estimate(6.0, {}, ["fl", "fr"], [1.0, 2.0], [0.0, 0.0])
    f = state.frame()
    assert f["legs"] == ["fl", "fr"] and len(f["power"]["t"]) == 1


def test_the_page_and_its_files(served):
    state, server = served
    status, body = get(server, "")
    page = body.decode()
    assert status == 200 and "<title>SCalf energy /robot1</title>" in page
    assert "/static/vendor/uplot-1.6.32/uPlot.iife.min.js" in page
    for path in ("static/dashboard.js", "static/dashboard.css",
                 "static/vendor/uplot-1.6.32/uPlot.iife.min.js",
                 "static/vendor/uplot-1.6.32/uPlot.min.css",
                 "static/vendor/uplot-1.6.32/LICENSE"):
        status, body = get(server, path)
        assert status == 200 and body, path
    assert b"MIT" in get(server, "static/vendor/uplot-1.6.32/LICENSE")[1]


@pytest.mark.parametrize("path", ["nope", "static/", "static/vendor", "static/../server.py",
                                  "static/%2e%2e/state.py", "static/..%2fstate.py",
                                  "..%2f..%2fetc/passwd", "events/x", "index.html%00",
                                  "static/" + "a" * 5000])
def test_any_other_path_is_a_404(served, path):
    assert get(served[1], path)[0] == 404


def test_the_namespace_in_the_title_is_escaped():
    state = DashboardState("/<script>")
    server = DashboardServer(state, 0).start()
    try:
        page = get(server, "")[1].decode()
        assert "<script>" not in page.split("<body>")[0] and "&lt;script&gt;" in page
    finally:
        server.stop()


def test_two_clients_and_a_reconnect_get_the_live_state(served):
    state, server = served
    estimate(state, 100.0, cost=701.0)
    a, b = Events(server), Events(server)
    try:
        fa, fb = a.frame(), b.frame()
        assert fa["estimate"]["energy_cost"] == fb["estimate"]["energy_cost"] == 701.0
        assert fa["namespace"] == "/robot1" and fa["legs"] == LEGS
        a.close()                                       # the browser reloads: a new stream
        estimate(state, 101.0, cost=702.0)
        c = Events(server)
        try:
            assert c.frame()["estimate"]["energy_cost"] == 702.0
            assert b.frame()["estimate"]["energy_cost"] == 702.0
        finally:
            c.close()
    finally:
        b.close()


def test_a_stalled_client_drops_frames_and_slows_nobody(served):
    """A client that sends its request and never reads: once its socket's buffers are full
    its frames are dropped and counted; another client keeps getting every update."""
    state, server = served
    for i in range(MAX_POINTS):                      # ~100 kB frames: the buffers fill fast
        estimate(state, 100.0 + 0.005 * i)
    stalled = socket.create_connection(("127.0.0.1", server.port))
    stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    stalled.sendall(b"GET /events HTTP/1.1\r\nHost: x\r\n\r\n")
    live = Events(server)
    try:
        deadline = time.monotonic() + 60
        while server.dropped == 0 and time.monotonic() < deadline:
            live.frame()
        assert server.dropped > 0, "the stalled client's frames were never dropped"
        first = live.frame()["server"]["frames"]
        later = [live.frame()["server"]["frames"] for _ in range(5)]
        assert later == list(range(first + 1, first + 6))     # the live one misses none
        stalled_client = next(c for c in server.clients.values() if c.dropped)
        assert stalled_client.sent < server.frames
    finally:
        live.close()
        stalled.close()


def test_clients_beyond_the_limit_are_refused(served):
    state, server = served
    streams = [Events(server) for _ in range(MAX_CLIENTS)]
    try:
        deadline = time.monotonic() + 30
        while len(server.clients) < MAX_CLIENTS and time.monotonic() < deadline:
            time.sleep(0.02)                         # waiting for a condition, not a result
        assert get(server, "events")[0] == 503
    finally:
        for s in streams:
            s.close()


def test_a_port_in_use_is_an_error_and_loopback_is_told_apart():
    state = DashboardState("/")
    first = DashboardServer(state, 0).start()
    try:
        with pytest.raises(OSError):
            DashboardServer(state, first.port).start()
    finally:
        first.stop()
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5")
