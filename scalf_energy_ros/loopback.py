"""Keep DDS on this machine: the Fast DDS loopback profile shipped in config/.

``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` alone limits discovery but not the sockets: every
node still binds UDP on all interfaces (measured: 0.0.0.0 and the Ethernet address), and for
that range rmw_fastrtps adds a wildcard unicast locator of its own. The profile
``config/fastdds_loopback.xml`` allows only 127.0.0.1 (and shared memory), with loopback
locators and initial peers; so that nothing overrides it, the discovery range is then left to
the profile (``SYSTEM_DEFAULT``). The demo and the test harness use :func:`environment`;
docs/security.md says what this protects and what it does not.
"""
from __future__ import annotations

import os
import pathlib
from typing import Dict, MutableMapping, Optional

from .shipped import shipped

PROFILE_NAME = "fastdds_loopback.xml"
PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"   # the name Fast DDS 2.14 (Jazzy) reads


def profile_path() -> Optional[pathlib.Path]:
    """The shipped profile: next to the installed config/scalf.yaml, or in the repository."""
    from .model.description.config import default_config_path
    try:
        here = default_config_path().parent / PROFILE_NAME
    except Exception:  # noqa: BLE001 - no config found: try the repository copy
        here = None
    if here is not None and here.is_file():      # beside the config in use
        return here
    return shipped("config", PROFILE_NAME)
    return None


def environment(env: Optional[MutableMapping[str, str]] = None) -> Dict[str, str]:
    """``env`` (default: a copy of os.environ) set up for loopback-only DDS.

    A profile the user already chose (``FASTRTPS_DEFAULT_PROFILES_FILE``) is kept. Without the
    shipped profile, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` is the fallback.
    """
    out = dict(os.environ if env is None else env)
    if out.get(PROFILE_ENV):
        out.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "SYSTEM_DEFAULT")
        return out
    profile = profile_path()
    if profile is None:
        out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        return out
    out[PROFILE_ENV] = str(profile)
    out["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    return out


def apply() -> None:
    """Set up this process (before rclpy creates its first participant)."""
    os.environ.update(environment())
