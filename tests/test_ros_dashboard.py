"""energy_dashboard on the bus (issue 35): the node serves what its namespace's topics say, one
line and exit 2 for a bad port, and the page in a real browser during a demo shows the numbers
of the EnergyEstimate, while a stalled client costs the monitor no sample."""
import json
import re
import socket
import subprocess
import sys
import threading
import time
import urllib.request

import pytest

pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from scalf_energy_msgs.msg import EnergyEstimate, GaitParameters  # noqa: E402

from browser import CHROMIUM, MISSING, Browser  # noqa: E402
from ros_harness import NodeProcess, ros_env  # noqa: E402
from scalf_energy_ros.nodes.qos import qos_for  # noqa: E402

pytestmark = pytest.mark.ros
URL = re.compile(r"(http://127\.0\.0\.1:\d+/)")


def wait_url(text_of, procs, timeout=60.0) -> str:
    deadline = time.monotonic() + timeout
    while True:
        m = URL.search(text_of())
        if m:
            return m.group(1)
        assert time.monotonic() < deadline, f"no URL in: {text_of()[-2000:]}"
        assert all(p.poll() is None for p in procs), text_of()[-2000:]
        time.sleep(0.05)                          # waiting for a condition, not a result


def frames(url, count, timeout=30.0):
    out = []
    with urllib.request.urlopen(url + "events", timeout=timeout) as stream:
        deadline = time.monotonic() + timeout
        while len(out) < count and time.monotonic() < deadline:
            line = stream.readline().decode()
            if line.startswith("data: "):
                out.append(json.loads(line[6:]))
    return out


def test_the_node_serves_its_namespaces_topics(domain, probe):
    energy = probe.node.create_publisher(EnergyEstimate, "/r1/scalf/energy",
                                         qos_for("scalf/energy"))
    gait = probe.node.create_publisher(GaitParameters, "/r1/scalf/gait_parameters",
                                       qos_for("scalf/gait_parameters"))
    diags = probe.node.create_publisher(DiagnosticArray, "/diagnostics", qos_for("/diagnostics"))
    gait.publish(GaitParameters(step_length=0.25, gait_cycle=0.5, step_height=0.08,
                                standing_height=0.6, duty_cycle=0.4, velocity=1.25,
                                support_model="physical"))
    with NodeProcess("energy_dashboard", domain, {"port": 0}, namespace="/r1") as dash:
        url = wait_url(dash.output, [dash.proc])
        probe.wait_for(lambda: energy.get_subscription_count() > 0, 60, "the dashboard", [dash])
        msg = EnergyEstimate(leg_name=["rf", "lf", "rh", "lh"],
                             leg_total_power=[1.0, 2.0, 3.0, 4.0], leg_energy=[5.0, 6.0, 7.0, 8.0],
                             energy_cost=712.5, predicted_energy_cost=660.06, energy=1234.5,
                             supply_power=18440.0, hydraulic_efficiency=0.061,
                             supply_mode="pressure_compensated", samples_used=4000)
        msg.header.stamp.sec = 100
        statuses = DiagnosticArray(status=[
            DiagnosticStatus(name="r1/energy_monitor: cylinder sensors", message="receiving"),
            DiagnosticStatus(name="r2/energy_monitor: cylinder sensors", message="another's")])

        def shown():
            # both again each time: /diagnostics is volatile, and the node's subscription to it
            # may match after the estimate's (a busy machine's discovery lost the one publish)
            energy.publish(msg)
            diags.publish(statuses)
            probe.spin_for(0.1)
            f = frames(url, 1)[0]
            return f if f["estimate"] and f["gait"] and f["diagnostics"] else None
        probe.wait_for(lambda: shown() is not None, 60, "the estimate on the page", [dash])
        f = shown()
    e = f["estimate"]
    for key in ("energy_cost", "predicted_energy_cost", "energy", "supply_power",
                "hydraulic_efficiency", "supply_mode", "samples_used"):
        assert e[key] == getattr(msg, key), key
    assert e["leg_energy"] == [5.0, 6.0, 7.0, 8.0] and f["legs"] == ["rf", "lf", "rh", "lh"]
    assert f["namespace"] == "/r1" and f["gait"]["duty_cycle"] == 0.4
    assert list(f["diagnostics"]) == ["r1/energy_monitor: cylinder sensors"]   # not r2's


FOXGLOVE_URL = re.compile(r"(ws://127\.0\.0\.1:\d+)")


def test_foxglove_viewers_get_the_namespaces_topics_as_published(domain, probe):
    """foxglove_port: a protocol client sees /r1's topics advertised with their ROS types, and
    the EnergyEstimate it gets is, byte for byte and field for field, the one published."""
    pytest.importorskip("foxglove")
    from rclpy.serialization import deserialize_message
    from rosbags.typesys import Stores, get_typestore
    from foxglove_client import FoxgloveClient
    from scalf_energy_ros.bag.typestore import register_embedded
    energy = probe.node.create_publisher(EnergyEstimate, "/r1/scalf/energy",
                                         qos_for("scalf/energy"))
    msg = EnergyEstimate(leg_name=["rf", "lf", "rh", "lh"], energy_cost=712.5,
                         leg_total_power=[1.0, 2.0, 3.0, 4.0], supply_mode="load_sensing",
                         samples_used=4000, predicted_energy_cost=660.06)
    msg.header.stamp.sec = 100
    with NodeProcess("energy_dashboard", domain, {"port": 0, "foxglove_port": 0},
                     namespace="/r1") as dash:
        wait_url(dash.output, [dash.proc])
        probe.wait_for(lambda: FOXGLOVE_URL.search(dash.output()), 60, "the Foxglove URL",
                       [dash])
        url = FOXGLOVE_URL.search(dash.output()).group(1)
        with FoxgloveClient(url, ["/r1/scalf/energy"]) as client:
            client.wait_subscribed()
            advertised = {t: c["schemaName"] for t, c in client.channels.items()}

            def heard():
                energy.publish(msg)
                probe.spin_for(0.1)
                return client.count("/r1/scalf/energy") > 0
            probe.wait_for(heard, 60, "the estimate through Foxglove", [dash])
            schema = client.channels["/r1/scalf/energy"]["schema"]
        _, payload = client.received["/r1/scalf/energy"][0]
    assert advertised == {
        "/r1/scalf/energy": "scalf_energy_msgs/msg/EnergyEstimate",
        "/r1/scalf/cylinder_states": "scalf_energy_msgs/msg/CylinderState",
        "/r1/scalf/gait_parameters": "scalf_energy_msgs/msg/GaitParameters",
        "/r1/scalf/optimizer_state": "scalf_energy_msgs/msg/OptimizerState",
        "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray"}
    assert deserialize_message(payload, EnergyEstimate) == msg
    store = get_typestore(Stores.EMPTY)       # the advertised schema alone decodes it
    assert register_embedded(store, "scalf_energy_msgs/msg/EnergyEstimate", schema)
    got = store.deserialize_cdr(payload, "scalf_energy_msgs/msg/EnergyEstimate")
    for field, kind in EnergyEstimate.get_fields_and_field_types().items():
        ours, theirs = getattr(msg, field), getattr(got, field)
        if field == "header":
            assert (theirs.stamp.sec, theirs.frame_id) == (ours.stamp.sec, ours.frame_id)
        elif kind.startswith("sequence"):
            assert list(theirs) == list(ours), field
        else:
            assert theirs == ours, field


@pytest.mark.parametrize("params, words", [({"port": 70000}, "port"),
                                            ({"update_rate": 0.0}, "update_rate"),
                                            ({"foxglove_port": -2}, "foxglove_port"),
                                            ({"bind": "not-an-address"}, "cannot listen")])
def test_a_bad_port_or_address_is_one_line(domain, params, words):
    with NodeProcess("energy_dashboard", domain, params) as p:
        p.proc.wait(timeout=60)
        out = p.output()
    assert p.proc.returncode == 2, out
    lines = [ln for ln in out.strip().splitlines() if "error" in ln]
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in out, out


def test_a_port_in_use_is_one_line(domain):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen(1)
    try:
        r = subprocess.run([sys.executable, "-m", "scalf_energy_ros.cli", "dashboard", "--port",
                            str(taken.getsockname()[1])], capture_output=True, text=True,
                           timeout=60, env=ros_env(domain))
    finally:
        taken.close()
    assert r.returncode == 2 and "cannot listen on 127.0.0.1" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.skipif(CHROMIUM is None, reason=MISSING)
def test_the_page_in_a_browser_shows_the_monitors_numbers(domain, probe, tmp_path):
    """A demo (the twin, 1 kHz) with the dashboard; headless Chromium loads the page: the
    energy cost it shows is the EnergyEstimate of the stamp it shows. Meanwhile a second client
    stalls (never reads), a third comes and goes and the page reloads: the demo's monitor still
    loses no sample (the twin follows its own clock and never skips one, so a gap would be a
    sample the monitor's queue lost). With --foxglove, a Foxglove viewer gets the monitor's
    estimates as published and the 1 kHz cylinder states, beside one that stalls."""
    from contextlib import ExitStack
    from rclpy.serialization import deserialize_message
    estimates = probe.collect(EnergyEstimate, "scalf/energy")
    foxglove = pytest.importorskip("foxglove") and ["--foxglove", "0"]
    demo = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.cli", "demo",
                             "--duration", "10", "--no-record", "--dashboard", "0", *foxglove,
                             "--out", str(tmp_path / "demo")], env=ros_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    printed = []
    reader = threading.Thread(target=lambda: printed.extend(demo.stdout), daemon=True)
    reader.start()
    stalled = None
    viewers = ExitStack()
    try:
        url = wait_url(lambda: "".join(printed), [demo])
        probe.wait_for(lambda: FOXGLOVE_URL.search("".join(printed)), 60, "the Foxglove URL", [])
        ws = FOXGLOVE_URL.search("".join(printed)).group(1)
        from foxglove_client import FoxgloveClient
        viewer = viewers.enter_context(FoxgloveClient(ws, ["/scalf/energy",
                                                           "/scalf/cylinder_states"]))
        viewers.enter_context(FoxgloveClient(ws, ["/scalf/cylinder_states"], stall=True))
        port = int(url.rsplit(":", 1)[1].strip("/"))
        stalled = socket.create_connection(("127.0.0.1", port))
        stalled.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        stalled.sendall(b"GET /events HTTP/1.1\r\nHost: x\r\n\r\n")
        with Browser() as page:
            page.open(url)
            page.wait_for("document.getElementById('status').textContent === 'live' && "
                          "document.getElementById('energy_cost').textContent !== '–' && "
                          "Number(document.getElementById('cycles_completed').textContent) > 2",
                          90, "a live estimate with whole cycles on the page")
            shown = page.evaluate(
                "({stamp: Number(document.body.dataset.estimateStamp), cost: "
                "document.getElementById('energy_cost').textContent, energy: "
                "document.getElementById('energy').textContent, title: document.title})")
            assert shown["title"] == "SCalf energy /"
            # the message of that stamp, as the monitor published it (within one update)
            probe.wait_for(lambda: any(abs(_stamp(m) - shown["stamp"]) < 1e-6
                                       for _, m in estimates), 30, "that estimate", [])
            msg = next(m for _, m in estimates if abs(_stamp(m) - shown["stamp"]) < 1e-6)
            assert shown["cost"] == f"{msg.energy_cost:.1f}"
            assert shown["energy"] == f"{msg.energy:.1f}"
            frames(url, 2)                              # a client that comes and goes
            page.call("Page.reload")                    # the browser reconnects
            page.wait_for("document.getElementById('status').textContent === 'live'", 60,
                          "the page live again after a reload")
            page.screenshot(tmp_path / "dashboard.png")
            probe.wait_for(lambda: viewer.count("/scalf/energy") > 2, 60,
                           "estimates through Foxglove", [])
        assert demo.wait(timeout=120) == 0, "".join(printed)
    finally:
        viewers.close()
        if stalled is not None:
            stalled.close()
        if demo.poll() is None:
            demo.kill()
            demo.wait()
    reader.join(10)
    out = "".join(printed)
    # the demo's summary: none rejected, no gaps
    summary = json.loads((tmp_path / "demo" / "demo_summary.json").read_text())["summary"]
    assert summary["samples_rejected"] == 0 and summary["gaps"] == 0, out[-3000:]
    assert (tmp_path / "dashboard.png").stat().st_size > 10_000
    # what Foxglove got is what the monitor published, byte for byte (matched by stamp)
    by_stamp = {_stamp(m): m for _, m in estimates}
    relayed = [deserialize_message(p, EnergyEstimate) for _, p in viewer.received["/scalf/energy"]]
    assert relayed and all(by_stamp[_stamp(r)] == r for r in relayed if _stamp(r) in by_stamp)
    assert sum(_stamp(r) in by_stamp for r in relayed) >= 2
    assert viewer.count("/scalf/cylinder_states") > 100, "the 1 kHz stream through Foxglove"


def _stamp(m) -> float:
    return m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
