"""The dashboard's cost to the robot's side: the demo (the twin at 1 kHz, the monitor and the
dashboard in one process) with no browser, then with ``--browsers`` headless Chromium pages open
on the dashboard, and with a stalled client (one that never reads) beside them; then with the
Foxglove protocol on (``--foxglove``) and ``--viewers`` Foxglove protocol clients subscribed to the
estimate and the 1 kHz cylinder states, with a stalled one beside them.

For each run: the samples the monitor used against what the twin sent (its simulated seconds x
1 kHz), gaps and rejections, the demo process's CPU per sample the monitor used (the browsers
slow the twin, so CPU per wall second would compare different loads), and each page's update
rate as the browser saw it (frames counted by the page over a wall-clock window), or each
Foxglove viewer's cylinder-state messages a second.

    .venv/bin/python benchmarks/dashboard.py [--duration 20] [--browsers 2] [--viewers 2]
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))


def run(duration: float, browsers: int, stalled: bool, domain: int, viewers: int = 0) -> dict:
    import psutil
    from browser import Browser
    from foxglove_client import FoxgloveClient
    out = pathlib.Path(tempfile.mkdtemp(prefix="bench_dashboard_"))
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    demo = subprocess.Popen([sys.executable, "-m", "scalf_energy_ros.cli", "demo", "--duration",
                             str(duration), "--no-record", "--dashboard", "0", "--out",
                             str(out), *(["--foxglove", "0"] if viewers else [])],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    threading.Thread(target=lambda: lines.extend(demo.stdout), daemon=True).start()
    pages, sock, rates, clients = [], None, [], []
    try:
        deadline = time.monotonic() + 120
        url = None
        while url is None and time.monotonic() < deadline and demo.poll() is None:
            m = re.search(r"(http://127\.0\.0\.1:\d+/)", "".join(lines))
            url = m.group(1) if m else None
            time.sleep(0.1)
        if url is None:
            return {"error": "".join(lines)[-2000:]}
        if viewers:
            ws = None
            while ws is None and time.monotonic() < deadline and demo.poll() is None:
                m = re.search(r"(ws://127\.0\.0\.1:\d+)", "".join(lines))
                ws = m.group(1) if m else None
                time.sleep(0.1)
            wanted = ["/scalf/energy", "/scalf/cylinder_states"]
            clients = [FoxgloveClient(ws, wanted).__enter__() for _ in range(viewers)]
            clients.append(FoxgloveClient(ws, wanted, stall=stalled).__enter__())
            for c in clients:
                c.wait_subscribed()
        elif stalled:
            sock = socket.create_connection(("127.0.0.1", int(url.rsplit(":", 1)[1].strip("/"))))
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            sock.sendall(b"GET /events HTTP/1.1\r\nHost: x\r\n\r\n")
        for _ in range(browsers):
            page = Browser()
            page.open(url)
            page.wait_for("document.getElementById('status').textContent === 'live'", 90,
                          "the page live")
            pages.append(page)
        _wait_walking(url)                           # both runs measured from the same point
        proc = psutil.Process(demo.pid)
        cpu0, wall0, used0 = sum(proc.cpu_times()[:2]), time.monotonic(), _samples_used(url)
        def counts():
            return ([int(p.evaluate("Number(document.getElementById('frames').textContent)"))
                     for p in pages] + [c.count("/scalf/cylinder_states") for c in clients[:-1]])
        counts0 = counts()
        time.sleep(min(10.0, duration / 2))          # the measurement window itself
        counts1 = counts()
        window = time.monotonic() - wall0
        used = _samples_used(url) - used0
        cpu = 1e6 * (sum(proc.cpu_times()[:2]) - cpu0) / max(used, 1)
        rates = [(b - a) / window for a, b in zip(counts0, counts1)]
        demo.wait(timeout=duration * 20 + 120)
    finally:
        for p in pages:
            p.close()
        for c in clients:
            c.__exit__()
        if sock is not None:
            sock.close()
        if demo.poll() is None:
            demo.kill()
            demo.wait()
    s = json.loads((out / "demo_summary.json").read_text())["summary"]
    text = "".join(lines)
    m = re.search(r"simulated ([\d.]+) s", text)
    return {"used": s["samples_used"], "rejected": s["samples_rejected"], "gaps": s["gaps"],
            "cycle_samples": s.get("cycle_samples"), "cpu_pct": cpu, "rates": rates,
            "simulated": float(m.group(1)) if m else None}


def _samples_used(url: str) -> int:
    """The monitor's samples so far, from the dashboard's next frame."""
    import urllib.request
    with urllib.request.urlopen(url + "events", timeout=60) as stream:
        for line in stream:
            if line.startswith(b"data: "):
                return int(json.loads(line[6:])["estimate"]["samples_used"])
    return 0


def _wait_walking(url: str, timeout: float = 120.0) -> None:
    """Until the dashboard shows an estimate with two whole cycles (the twin walks)."""
    import urllib.request
    deadline = time.monotonic() + timeout
    with urllib.request.urlopen(url + "events", timeout=timeout) as stream:
        for line in stream:
            if line.startswith(b"data: "):
                e = json.loads(line[6:])["estimate"]
                if e and (e["cycles_completed"] or 0) >= 2:
                    return
            if time.monotonic() > deadline:
                raise TimeoutError("the twin did not walk")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated s per run")
    parser.add_argument("--browsers", type=int, default=2, help="pages open in the second run")
    parser.add_argument("--viewers", type=int, default=2,
                        help="Foxglove viewers in the third run (0: no third run)")
    args = parser.parse_args()
    domain = 150 + os.getpid() % 50
    print(f"domain {domain}: the twin at 1 kHz, {args.duration:g} s each run; the monitor's "
          "samples of a whole cycle at T = 0.5 s are 500")
    print(f"{'run':<32} | {'used':>6} | {'rejected':>8} | {'gaps':>4} | {'cycle':>5} | "
          f"{'CPU us/sample':>13} | page updates/s (Foxglove: cylinder messages/s)")
    runs = [("no browser", 0, False, 0),
            (f"{args.browsers} browsers + 1 stalled", args.browsers, True, 0)]
    if args.viewers:
        runs.append((f"Foxglove: {args.viewers} viewers + 1 stalled", 0, True, args.viewers))
    for name, browsers, stalled, viewers in runs:
        r = run(args.duration, browsers, stalled, domain, viewers)
        if "error" in r:
            print(f"{name:<32} | {r['error']}")
            continue
        rates = ", ".join(f"{x:.1f}" for x in r["rates"]) or "-"
        print(f"{name:<32} | {r['used']:6d} | {r['rejected']:8d} | {r['gaps']:4d} | "
              f"{r['cycle_samples'] or 0:5d} | {r['cpu_pct']:13.1f} | {rates}", flush=True)


if __name__ == "__main__":
    main()
