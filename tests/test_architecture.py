"""The model core is pure numpy: importable and usable where rclpy cannot be imported."""
import pathlib
import subprocess
import sys

import pytest

MODEL = pathlib.Path(__file__).resolve().parents[1] / "scalf_energy_ros" / "model"

BLOCK_ROS = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('rclpy', 'rosidl_runtime_py', 'scalf_energy_msgs', 'std_msgs'):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
"""


def test_no_ros_import_in_model_sources():
    for path in MODEL.glob("*.py"):
        text = path.read_text()
        assert "rclpy" not in text.replace("no rclpy import", ""), path


def test_model_and_cli_run_without_rclpy():
    code = BLOCK_ROS + """
from scalf_energy_ros.model import load_config, predict_energy
robot, gait, support = load_config()
print(round(float(predict_energy(robot, gait, support).energy_cost), 1))
from scalf_energy_ros.cli.main import main
raise SystemExit(main(['predict', '--json']))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=MODEL.parents[1])
    assert r.returncode == 0, r.stderr
    # Table 4's gait: the paper publishes 656.17 J/m (Tables 5-7); our corrected model is
    # within 1 % of it (docs/errata.md: about 1 % on average over Tables 5-7)
    assert float(r.stdout.splitlines()[0]) == pytest.approx(656.17, rel=0.01)


def test_the_energy_seeker_has_no_ros():
    """seek/ is the ROS-free layer the node and 'tune' share: it imports where rclpy cannot."""
    seek = MODEL.parent / "seek"
    for path in seek.glob("*.py"):
        assert "rclpy" not in path.read_text(), path
    code = BLOCK_ROS + """
import scalf_energy_ros.seek.loop, scalf_energy_ros.seek.seeker, scalf_energy_ros.seek.twin
import scalf_energy_ros.seek.report, scalf_energy_ros.seek.validity
print('ok')
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=MODEL.parents[1])
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
