"""Make a pip-installed ament_python package runnable the ROS way: ``ros2 run PKG EXE`` and
launch_ros' ``Node(package=PKG, executable=EXE)`` look in ``<prefix>/lib/PKG/``, where colcon
puts console scripts (setup.cfg's install_scripts) and pip does not (it puts them in bin/).
Links lib/PKG/<script> -> ../../bin/<script> for every console script of PKG; idempotent.

    python tools/link_ros_executables.py scalf_energy_ros
"""
import importlib.metadata
import os
import sys


def main(package: str) -> int:
    libexec = os.path.join(sys.prefix, "lib", package)
    os.makedirs(libexec, exist_ok=True)
    linked = 0
    for ep in importlib.metadata.distribution(package).entry_points:
        target = os.path.join(sys.prefix, "bin", ep.name)
        if ep.group != "console_scripts" or not os.path.isfile(target):
            continue
        link = os.path.join(libexec, ep.name)
        if os.path.lexists(link):
            os.remove(link)
        os.symlink(os.path.join("..", "..", "bin", ep.name), link)
        linked += 1
    print(f"{linked} executables of {package} linked into {libexec}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1] if len(sys.argv) > 1 else "scalf_energy_ros"))
