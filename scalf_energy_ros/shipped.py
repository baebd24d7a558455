"""The files the package ships beside its code (``config/``, ``msg_defs/``), found the one way
every reader finds them: where a ROS install puts them (the ament index), where pip puts them
(``<prefix>/share/scalf_energy_ros``), or in a checkout of the repository."""
from __future__ import annotations

import pathlib
import sys
from typing import List, Optional

PACKAGE = "scalf_energy_ros"
REPOSITORY = pathlib.Path(__file__).resolve().parents[1]   # a checkout's root (package.xml)


def candidates(*parts: str) -> List[pathlib.Path]:
    """Where the shipped file ``parts`` (``"config", "scalf.yaml"``) may be, first first."""
    found = [pathlib.Path(sys.prefix, "share", PACKAGE, *parts), REPOSITORY.joinpath(*parts)]
    try:  # a real ROS install: the ament index knows the share directory
        from ament_index_python.packages import get_package_share_directory
        found.insert(0, pathlib.Path(get_package_share_directory(PACKAGE), *parts))
    except Exception:  # noqa: BLE001 - not installed through ament, or no ament index at all
        pass
    return found


def shipped(*parts: str) -> Optional[pathlib.Path]:
    """The first of :func:`candidates` that is a file (None: none is)."""
    return next((p for p in candidates(*parts) if p.is_file()), None)
