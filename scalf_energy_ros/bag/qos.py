"""QoS profiles as rosbag2 stores them (metadata.yaml version 9 and MCAP channel metadata).

A replayed topic must be offered with the QoS it was recorded with: ``ros2 bag play`` falls back
to reliable/volatile when a topic has no ``offered_qos_profiles``, and a transient-local
subscriber (the energy monitor's gait subscription) then never matches. The recorder stores
what each publisher offered; bags written by the tools without a live publisher
(``write_messages``, ``recover`` of a bag that lost its metadata) get the package's own QoS of
that topic (:func:`default_profile`).
"""
from __future__ import annotations

from typing import List, Sequence

import yaml

from ..topics import Profile, qos_of
from ..yamlio import safe_load

# rosbag2's encoding of "infinite" durations (rmw's RMW_DURATION_INFINITE as sec/nsec)
INFINITE = {"sec": 9223372036, "nsec": 854775807}


def as_dict(profile: Profile) -> dict:
    """The rosbag2 (version 9) form of a profile."""
    return {"history": profile.history, "depth": int(profile.depth),
            "reliability": profile.reliability, "durability": profile.durability,
            "deadline": dict(INFINITE), "lifespan": dict(INFINITE),
            "liveliness": profile.liveliness, "liveliness_lease_duration": dict(INFINITE),
            "avoid_ros_namespace_conventions": False}


def from_dict(d: dict) -> Profile:
    """A profile from its rosbag2 form (any version's names; unknown fields ignored)."""
    def name(key, default):
        value = str(d.get(key, default)).lower()
        return {"system_default": default, "unknown": default}.get(value, value)
    return Profile(reliability=name("reliability", "reliable"),
                   durability=name("durability", "volatile"),
                   history=name("history", "keep_last"), depth=int(d.get("depth", 10) or 10),
                   liveliness=name("liveliness", "automatic"))


def default_profile(topic: str) -> Profile:
    """The QoS the package's nodes offer on ``topic`` (the topic table, :mod:`..topics`)."""
    return qos_of(topic)


def dump(profiles: Sequence[Profile]) -> List[dict]:
    """metadata.yaml's ``offered_qos_profiles`` list."""
    return [as_dict(p) for p in profiles]


def dump_text(profiles: Sequence[Profile]) -> str:
    """The MCAP channel metadata value ``offered_qos_profiles`` (the same list as YAML text)."""
    return yaml.safe_dump(dump(profiles), default_flow_style=False, sort_keys=False)


def parse(value) -> List[Profile]:
    """Profiles from metadata.yaml's list or an MCAP channel's YAML text ([] if unreadable)."""
    if isinstance(value, str):
        try:
            value = safe_load(value)
        except yaml.YAMLError:
            return []
    if not isinstance(value, list):
        return []
    return [from_dict(d) for d in value if isinstance(d, dict)]


def of_rclpy(qos) -> Profile:
    """From an rclpy ``QoSProfile`` (what ``get_publishers_info_by_topic`` reports)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    return Profile(
        reliability="best_effort" if qos.reliability == ReliabilityPolicy.BEST_EFFORT
        else "reliable",
        durability="transient_local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
        else "volatile",
        history="keep_all" if qos.history == HistoryPolicy.KEEP_ALL else "keep_last",
        depth=int(qos.depth) if qos.depth else 10)
