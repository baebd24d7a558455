"""The robot description's views checked by parsers we did not write: the URDF through
Pinocchio's URDF loader and MuJoCo's, against the model (Eq. 1) and the config; and the shipped
Foxglove and PlotJuggler layouts against the message definitions."""
import json
import math
import pathlib
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from scalf_energy_ros.model.description.config import load_params, robot_from_params
from scalf_energy_ros.model.equations.kinematics import forward_kinematics
from scalf_energy_ros.physics.params import physics_from_params
from scalf_energy_ros.physics.twin import joint_limits
from scalf_energy_ros.physics.urdf import build_urdf

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAYOUTS = ROOT / "config" / "layouts"


# every view is checked on SCalf and on the variant of config/variant.yaml (fl/fr/hl/hr, hind
# legs shorter, lighter and with their knees bent backward)
@pytest.fixture(scope="module", params=["scalf", "variant"])
def described(request):
    params = load_params(ROOT / "config" / f"{request.param}.yaml")
    robot = robot_from_params(params)
    return robot, build_urdf(robot, physics_from_params(params))


def test_pinocchio_gives_the_models_feet_masses_and_inertias(described):
    robot, urdf = described
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    names = [model.names[i] for i in range(1, model.njoints)]
    assert sorted(names) == sorted(robot.joint_names_full)     # the names of joint_states
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(-1.5, 1.5, model.nq)
        pin.framesForwardKinematics(model, data, q)
        for leg, kind in zip(robot.leg_names, robot.leg_kinds):
            angle = {j: q[model.joints[model.getJointId(f"{leg}_{j}")].idx_q]
                     for j in robot.joint_names}
            t1, t2 = (angle[j] for j in robot.joint_names[robot.sagittal])
            hip = data.oMf[model.getFrameId(f"{leg}_hip")].translation
            foot = data.oMf[model.getFrameId(f"{leg}_foot")].translation
            x, z = (float(np.ravel(v)[0]) for v in forward_kinematics(kind.leg, t1, t2))
            # a rolling hip turns the leg's plane about x, abduction positive on either side
            side = 1.0 if hip[1] > 0 else -1.0
            roll = side * angle[robot.joint_names[0]] if robot.rolling_hip else 0.0
            want = np.array([x, -math.sin(roll) * z, math.cos(roll) * z])
            worst = max(worst, float(np.abs(foot - hip - want).max()))
    assert worst < 1e-9
    for name, kind in zip(robot.leg_names, robot.leg_kinds):
        leg = kind.leg
        hip_pitch, knee_pitch = robot.joint_names[robot.sagittal]
        thigh = model.inertias[model.getJointId(f"{name}_{hip_pitch}")]
        shank = model.inertias[model.getJointId(f"{name}_{knee_pitch}")]
        assert thigh.mass == pytest.approx(leg.thigh_mass, rel=1e-12)
        assert shank.mass == pytest.approx(leg.shank_mass, rel=1e-12)
        assert np.allclose(np.diag(thigh.inertia), leg.thigh_inertia, rtol=1e-12)
        assert np.allclose(np.diag(shank.inertia), leg.shank_inertia, rtol=1e-12)
        assert np.linalg.norm(thigh.lever) == pytest.approx(leg.thigh_com_distance, rel=1e-12)
    total = sum(i.mass for i in model.inertias)
    assert total == pytest.approx(robot.body_mass + sum(k.leg.thigh_mass + k.leg.shank_mass
                                                        for k in robot.leg_kinds))


def test_the_cylinder_mount_frames_are_eq36_apart(described):
    """The distance between a cylinder's two mount frames is its length c(theta) of Eq. 36."""
    robot, urdf = described
    pin = pytest.importorskip("pinocchio")
    from scalf_energy_ros.model.equations import legs
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    rng = np.random.default_rng(3)
    lim = joint_limits(robot)
    for _ in range(50):
        q = np.zeros(model.nq)
        theta = {}
        for i, leg in enumerate(robot.leg_names):
            for j, joint in enumerate(robot.joint_names):
                value = rng.uniform(lim[i, j, 0], lim[i, j, 1])
                q[model.joints[model.getJointId(f"{leg}_{joint}")].idx_q] = value
                theta[leg, j] = value
        pin.framesForwardKinematics(model, data, q)
        every = np.array([[theta[leg, j] for j in range(robot.n_joints)]
                          for leg in robot.leg_names])
        lengths = legs.cylinder_lengths(robot, every)
        for i, leg in enumerate(robot.leg_names):
            c = lengths[i]
            for j, suffix in enumerate(robot.actuator_suffixes):
                base = data.oMf[model.getFrameId(f"{leg}_{suffix}_base")].translation
                rod = data.oMf[model.getFrameId(f"{leg}_{suffix}_rod")].translation
                assert np.linalg.norm(rod - base) == pytest.approx(float(c[j]), abs=1e-9)


def test_mujoco_loads_it_with_the_joints_and_limits(described):
    robot, urdf = described
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(urdf)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
    assert sorted(names) == sorted(robot.joint_names_full)
    lim = joint_limits(robot)
    for i, name in enumerate(names):
        leg, joint = name.split("_", 1)
        j = robot.joint_names.index(joint)
        assert model.jnt_range[i] == pytest.approx(lim[robot.leg_names.index(leg), j],
                                                   abs=1e-12)
    thighs = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{leg}_thigh")
              for leg in robot.leg_names]
    assert model.body_mass[thighs] == pytest.approx([k.leg.thigh_mass for k in robot.leg_kinds])


# -- layouts ------------------------------------------------------------------------------------
def _fields(msg: str) -> dict:
    """field -> (type, is_array) of a .msg file of the package, the Header as std_msgs'."""
    out = {}
    for line in (ROOT / "msg_defs" / "msg" / f"{msg}.msg").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or "=" in line:
            continue
        kind, name = line.split()[:2]
        out[name] = (kind.rstrip("[]"), kind.endswith("[]"))
    return out


MESSAGES = {"/scalf/energy": "EnergyEstimate", "/scalf/cylinder_states": "CylinderState"}


def _check(path: str, robot) -> None:
    topic, field = re.match(r"^(/[^.\s]+)\.(.+)$", path).groups()
    assert topic in MESSAGES, path
    fields = _fields(MESSAGES[topic])
    m = re.match(r"^([a-z_]+)(?:\[(\d+)\])?$", field)
    assert m, path
    name, index = m.group(1), m.group(2)
    assert name in fields, f"{path}: no field {name} in {MESSAGES[topic]}"
    kind, is_array = fields[name]
    assert kind in ("float64", "uint64", "uint32"), path
    assert is_array == (index is not None), path
    if index is not None:
        size = (len(robot.leg_names) if name.startswith("leg_")
                else len(robot.actuator_names))
        assert int(index) < size, path


def test_the_foxglove_layout_names_only_real_fields(robot):
    layout = json.loads((LAYOUTS / "scalf_energy.foxglove.json").read_text())
    paths = [p["value"] for panel in layout["configById"].values() for p in panel["paths"]]
    assert len(paths) >= 20
    for path in paths:
        _check(path, robot)
    wanted = {"leg_total_power", "energy", "energy_cost", "predicted_energy_cost",
              "supply_power", "supply_energy_cost", "length", "force"}
    assert wanted <= {re.sub(r"\[\d+\]$", "", p.split(".", 1)[1]) for p in paths}
    panels = set(layout["configById"])                     # the layout tree names them all

    def leaves(node):
        return {node} if isinstance(node, str) else leaves(node["first"]) | leaves(node["second"])
    assert leaves(layout["layout"]) == panels


def test_the_plotjuggler_layout_names_only_real_fields(robot):
    root = ET.parse(LAYOUTS / "scalf_energy.plotjuggler.xml").getroot()
    curves = [c.get("name") for c in root.iter("curve")]
    assert len(curves) >= 20
    for curve in curves:
        topic = next(t for t in MESSAGES if curve.startswith(t + "/"))
        _check(topic + "." + curve[len(topic) + 1:], robot)
    # as PlotJuggler's ROS 2 plugins read their state (RosParserConfig::xmlLoadState): the
    # plugin ID is the plugin's name(), the topics one ';'-separated value attribute, and each
    # setting an element with a value (a missing one reads as false / 0)
    plugins = {p.get("ID"): p for p in root.iter("plugin")}
    assert set(plugins) == {"ROS2 Topic Subscriber", "DataLoad ROS2 bags"}
    for plugin in plugins.values():
        topics = plugin.find("selected_topics")
        assert topics is not None and topics.find("topic") is None
        assert set(topics.get("value").split(";")) == set(MESSAGES)
        assert plugin.find("use_header_stamp").get("value") == "true"
        assert plugin.find("discard_large_arrays").get("value") in ("true", "false")
        assert int(plugin.find("max_array_size").get("value")) >= 16   # the arrays plotted


def test_the_foxglove_panels_have_titles_foxglove_reads():
    """A Plot panel's title is `foxglovePanelTitle` (a panel setting of Foxglove's own, not a
    Plot field: `title` is ignored and the panel shows as plain "Plot")."""
    layout = json.loads((LAYOUTS / "scalf_energy.foxglove.json").read_text())
    for key, panel in layout["configById"].items():
        assert "title" not in panel, key
        assert panel.get("foxglovePanelTitle"), key
