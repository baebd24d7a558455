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
    for path in MODEL.rglob("*.py"):
        text = path.read_text()
        assert "rclpy" not in text.replace("no rclpy import", ""), path


def test_model_and_cli_run_without_rclpy():
    code = BLOCK_ROS + """
from scalf_energy_ros.model import load_config, predict_energy
robot, gait, support = load_config()
print(round(float(predict_energy(robot, gait, "paper").energy_cost), 1))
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


# the layers, lowest first: a module may import its own layer and those below, never above
LAYERS = ("model", "monitor", "bag", "analysis", "physics", "studies", "seek", "plots", "fleet",
          "nodes", "cli")


def _imported_layers(path: pathlib.Path, package: pathlib.Path):
    """The package layers ``path`` imports (relative and absolute imports of the package)."""
    import ast
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or not node.module:
            continue
        if node.level >= 2:
            yield node.module.split(".")[0]
        elif node.level == 0 and node.module.startswith(package.name + "."):
            yield node.module.split(".")[1]


def test_no_import_runs_up_the_layers():
    """model -> monitor -> bag -> analysis -> physics -> studies -> seek -> plots -> fleet -> nodes
    -> cli:
    an import from a higher layer (the monitor's bookkeeping needing a node, the model needing a
    plot) fails here, lazy imports inside functions included."""
    package = MODEL.parent
    rank = {name: i for i, name in enumerate(LAYERS)}
    assert {p.name for p in package.iterdir() if p.is_dir() and (p / "__init__.py").exists()
            and p.name in rank} == set(LAYERS)
    upward = []
    for layer in LAYERS:
        for path in sorted((package / layer).glob("*.py")):
            for used in _imported_layers(path, package):
                if used in rank and rank[used] > rank[layer]:
                    upward.append(f"{path.relative_to(package)} imports {used}")
    assert not upward, upward


def _sibling_imports(path: pathlib.Path):
    """The modules of its own folder that ``path`` imports (``from .x import`` and
    ``from . import x``), lazy imports inside functions included."""
    import ast
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                yield node.module.split(".")[0]
            else:
                yield from (alias.name for alias in node.names)


def test_no_import_cycle_inside_a_layer():
    """Inside each folder the imports form no cycle (energy <-> feasibility was one: a failing
    gait set was integrated two or three times through it)."""
    package = MODEL.parent
    cycles = []
    for layer in LAYERS:
        folder = package / layer
        graph = {p.stem: {m for m in _sibling_imports(p) if (folder / f"{m}.py").exists()}
                 for p in folder.glob("*.py")}
        state = {}

        def visit(name, trail):
            state[name] = "open"
            for dep in sorted(graph.get(name, ())):
                if state.get(dep) == "open":
                    cycles.append(f"{layer}: " + " -> ".join(trail[trail.index(dep):] + [dep]))
                elif dep not in state:
                    visit(dep, trail + [dep])
            state[name] = "done"
        for name in sorted(graph):
            if name not in state:
                visit(name, [name])
    assert not cycles, cycles
