"""ament_python package scalf_energy_ros (its messages live in msg_defs/, package scalf_energy_msgs)."""
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "scalf_energy_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["tests", "tests.*", "benchmarks"]),
    # the dashboard's page, script and the pinned uPlot with its licence
    package_data={"scalf_energy_ros.dashboard": ["static/*.*", "static/vendor/*/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml") + glob("config/*.xml")),
        (f"share/{PACKAGE}/config/layouts", glob("config/layouts/*")),
        (f"share/{PACKAGE}/config/twins", glob("config/twins/*.yaml")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
        (f"share/{PACKAGE}/msg_defs/msg", glob("msg_defs/msg/*.msg")),
    ],
    # the package's Python dependencies: package.xml names them by rosdep key,
    # requirements.lock pins them (tests/test_dependencies.py keeps the three equal)
    install_requires=["setuptools", "numpy", "PyYAML", "scipy", "matplotlib", "tqdm",
                      "rosbags", "mcap", "zstandard", "lz4", "mujoco", "tornado"],
    zip_safe=True,
    maintainer="scalf_energy_ros developers",
    maintainer_email="scalf-energy@example.org",
    description="Energy model of the hydraulic quadruped SCalf: trajectories, live monitoring, bags, studies.",
    license="Apache-2.0",
    # fleet analysis (analyze --workers/--scheduler, fleet.parquet): no rosdep keys exist for
    # these (rosdistro's python.yaml, Aug 2026), so they are an extra, pinned in requirements.lock
    # the energy seeker's search (tune, energy_optimizer): optuna, likewise without a rosdep key
    # the dashboard's Foxglove WebSocket protocol (energy_dashboard foxglove_port): no rosdep key
    extras_require={"fleet": ["dask[distributed]", "pandas", "pyarrow"], "seek": ["optuna"],
                    "foxglove": ["foxglove-sdk"]},
    tests_require=["pytest", "hypothesis", "mcap-ros2-support", "pin"],
    entry_points={
        "console_scripts": [
            "scalf-energy = scalf_energy_ros.cli.entry:main",
            "trajectory_publisher = scalf_energy_ros.nodes.trajectory_publisher:main",
            "scalf_sim = scalf_energy_ros.nodes.scalf_sim:main",
            "scalf_physics_sim = scalf_energy_ros.nodes.physics_sim:main",
            "energy_monitor = scalf_energy_ros.nodes.energy_monitor:main",
            "bag_recorder = scalf_energy_ros.nodes.bag_recorder:main",
            "energy_optimizer = scalf_energy_ros.nodes.energy_optimizer:main",
            "energy_dashboard = scalf_energy_ros.nodes.energy_dashboard:main",
        ],
    },
)
