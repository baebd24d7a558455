"""One list of runtime dependencies: package.xml (rosdep keys), setup.py (install_requires)
and requirements.lock (pins) name the same packages."""
import ast
import pathlib
import re
import xml.etree.ElementTree as ET

REPO = pathlib.Path(__file__).resolve().parents[1]
# rosdep key -> the PyPI packages it installs (rosdistro rosdep/python.yaml; mcap-ros2-support
# depends on mcap, which depends on zstandard and lz4)
ROSDEP_TO_PIP = {
    "python3-numpy": {"numpy"}, "python3-yaml": {"PyYAML"}, "python3-scipy": {"scipy"},
    "python3-matplotlib": {"matplotlib"}, "python3-tqdm": {"tqdm"},
    "python3-rosbags-pip": {"rosbags"},
    "mcap-ros2-support": {"mcap", "zstandard", "lz4"},
    "python3-mujoco-pip": {"mujoco"},
    "python3-tornado": {"tornado"},
}
ROS_PACKAGES = {"rclpy", "scalf_energy_msgs", "std_msgs", "sensor_msgs", "geometry_msgs",
                "nav_msgs", "diagnostic_msgs", "builtin_interfaces", "rcl_interfaces"}


def install_requires():
    tree = ast.parse((REPO / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == "install_requires":
            return {elt.value for elt in node.value.elts} - {"setuptools"}
    raise AssertionError("no install_requires in setup.py")


def test_package_xml_setup_py_and_lock_agree():
    root = ET.parse(REPO / "package.xml").getroot()
    exec_deps = {e.text for e in root.iter("exec_depend")}
    python_keys = exec_deps - ROS_PACKAGES
    assert python_keys == set(ROSDEP_TO_PIP), python_keys ^ set(ROSDEP_TO_PIP)
    from_rosdep = set().union(*(ROSDEP_TO_PIP[k] for k in python_keys))
    assert from_rosdep == install_requires()
    pinned = {re.split(r"[=<>\[ ]", line)[0].lower() for line in
              (REPO / "requirements.lock").read_text().splitlines()
              if line and not line.startswith("#")}
    assert {p.lower() for p in install_requires()} <= pinned
    assert {"dask", "distributed", "pandas", "pyarrow"} <= pinned       # the fleet extra


def test_the_fleet_extra_is_pinned_and_optional():
    tree = ast.parse((REPO / "setup.py").read_text())
    extras = next(ast.literal_eval(n.value) for n in ast.walk(tree)
                  if isinstance(n, ast.keyword) and n.arg == "extras_require")
    names = {re.split(r"[\[=<>]", e)[0].lower()
             for e in extras["fleet"] + extras["seek"] + extras["foxglove"]}
    pinned = {re.split(r"[=<>\[ ]", line)[0].lower() for line in
              (REPO / "requirements.lock").read_text().splitlines()
              if line and not line.startswith("#")}
    assert names <= pinned
    # the serial analysis never imports Dask (it works without the extra)
    import subprocess
    import sys
    code = ("import sys, scalf_energy_ros.cli.analyze, scalf_energy_ros.fleet.task, "
            "scalf_energy_ros.fleet.inputs, scalf_energy_ros.fleet.table; "
            "print(any(m.split('.')[0] in ('dask', 'distributed') for m in sys.modules))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert r.stdout.strip() == "False", r.stderr
