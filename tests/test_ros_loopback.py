"""Loopback is a boundary: with the shipped Fast DDS profile every socket of every node (and of
the test process) is bound to 127.0.0.1, none to 0.0.0.0 or another interface; and the nodes
still find each other."""
import os
import socket
import struct

import pytest

pytest.importorskip("rclpy")

from scalf_energy_msgs.msg import EnergyEstimate  # noqa: E402

from ros_harness import NodeProcess  # noqa: E402

pytestmark = pytest.mark.ros


def inet_sockets(pid: int):
    """(protocol, local address, port) of every IPv4/IPv6 socket the process holds."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = []
    for proto in ("udp", "udp6", "tcp", "tcp6"):
        try:
            rows = open(f"/proc/{pid}/net/{proto}").read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            cols = row.split()
            if cols[9] not in inodes:
                continue
            addr, port = cols[1].split(":")
            if len(addr) == 8:
                ip = socket.inet_ntoa(struct.pack("<I", int(addr, 16)))
            else:                                  # IPv6: four little-endian words
                raw = b"".join(struct.pack("<I", int(addr[i:i + 8], 16)) for i in range(0, 32, 8))
                ip = socket.inet_ntop(socket.AF_INET6, raw)
            found.append((proto, ip, int(port, 16)))
    return found


def test_nothing_bound_beyond_loopback(domain, probe):
    energy = probe.collect(EnergyEstimate, "scalf/energy")
    with NodeProcess("trajectory_publisher", domain) as pub, \
            NodeProcess("scalf_sim", domain) as sim, \
            NodeProcess("energy_monitor", domain) as mon:
        probe.wait_for(lambda: energy and energy[-1][1].samples_used > 200, 60,
                       "the monitor to integrate the simulator", [pub, sim, mon])
        bound = {p.name: inet_sockets(p.proc.pid) for p in (pub, sim, mon)}
    bound["test process"] = inet_sockets(os.getpid())
    for name, sockets in bound.items():
        assert sockets, f"{name}: no DDS socket found at all"
        outside = [s for s in sockets if s[1] not in ("127.0.0.1", "::1")]
        assert not outside, f"{name} is bound beyond loopback: {outside}"
