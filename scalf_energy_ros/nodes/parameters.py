"""Every node's parameters, stated once: name, type, default, range or choices, meaning, and
whether a change takes effect at run time.

The same table declares the ROS parameters (with descriptors: ranges, read-only), validates
them at start-up and on every set, and generates the parameter tables of docs/nodes.md (a test
keeps the two equal: ``python -m scalf_energy_ros.nodes.parameters --write docs/nodes.md``).
A parameter is either *live* (it takes effect when set: rates, topics, limits of warnings) or
read-only (a set is refused with the reason "read-only: restart the node to change it").
Defaults that the model core also uses come from the core's own dataclasses or from
config/scalf.yaml, never from a copy.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

from ..bag.storage import STORAGES
from ..errors import ScalfError
from ..model.description.params import SUPPORT_MODELS
from ..model.ranges import RANGES, Range
from ..model.sensing.rules import SensorPathConfig
from ..seek.evaluation import OBJECTIVES, EvaluationRule
from ..seek.seeker import DEFAULT_BUDGET
from ..seek.space import DEFAULT_PARAMS
from ..monitor.monitor import MonitorConfig


class ParameterError(ScalfError):
    """A parameter value outside its type, range or choices."""


@dataclass(frozen=True)
class Param:
    """One ROS parameter of a node."""

    name: str
    type: type                    # float, int, bool, str or list (of str)
    default: Any                  # a value, or "config:<name>" for config/scalf.yaml's value
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[Tuple[str, ...]] = None
    live: bool = False            # takes effect when set (else read-only)
    rule: Optional[Range] = None  # the entry of the rule table (model/ranges.py) it follows

    @classmethod
    def ruled(cls, name: str, default: Any, description: Optional[str] = None,
              live: bool = False) -> "Param":
        """A parameter of the rule table: its type and range from there, never restated."""
        rule = RANGES[name]
        if description is None:
            description = f"{rule.meaning}, {rule.unit}" if rule.unit else rule.meaning
        return cls(name, rule.kind, default, description, rule.lo, rule.hi, live=live,
                   rule=rule)

    def default_from(self, config: Mapping[str, Any]) -> Any:
        """The default, with ``config:`` defaults read from the configuration."""
        if isinstance(self.default, str) and self.default.startswith("config:"):
            return self.type(config[self.default[len("config:"):]])
        return self.default

    def check(self, value: Any) -> Optional[str]:
        """Why ``value`` is not valid for this parameter (None if it is)."""
        kind = self.type
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is list:
            ok_type = isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)
        else:
            ok_type = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
        if not ok_type:
            return f"{self.name} must be {_TYPE_WORDS[kind]}, not {value!r}"
        if self.rule is not None:
            return self.rule.why_not(value)
        if kind is float and not math.isfinite(value):
            return f"{self.name} must be a finite number, not {value!r}"
        if self.lo is not None and value < self.lo or self.hi is not None and value > self.hi:
            return f"{self.name}={value!r} is outside [{_num(self.lo)}, {_num(self.hi)}]"
        if self.choices is not None and value not in self.choices:
            return f"{self.name} must be one of {', '.join(self.choices)}, not {value!r}"
        return None

    def range_text(self) -> str:
        """The range column of the docs table."""
        if self.choices:
            return ", ".join(self.choices)
        if self.lo is not None and self.hi is not None:
            return f"{_num(self.lo)}–{_num(self.hi)}"
        if self.lo is not None:
            return f"≥ {_num(self.lo)}"
        return ""


_TYPE_WORDS = {float: "a number", int: "a whole number", bool: "true or false",
               str: "a string", list: "a list of strings"}
_TYPE_NAMES = {float: "double", int: "int", bool: "bool", str: "string", list: "string[]"}


def _num(v) -> str:
    if v is None:
        return ""
    return f"{v:g}" if isinstance(v, float) else str(v)


# what a sensor subscription queues while the executor is busy: 4 s at 500 Hz, 2 s at 1 kHz
SENSOR_QUEUE_DEPTH = 2000
_S = SensorPathConfig()
_E = EvaluationRule()
_M = MonitorConfig()
FRAMES = (
    Param("base_frame", str, "base_link", "frame of the body (REP-105)"),
)

TRAJECTORY_PUBLISHER = (
    Param.ruled("step_length", "config:step_length", "S, step length, m (Fig. 6)", live=True),
    Param.ruled("gait_cycle", "config:gait_cycle", live=True),
    Param.ruled("step_height", "config:step_height", live=True),
    Param.ruled("standing_height", "config:standing_height", live=True),
    Param.ruled("duty_cycle", "config:duty_cycle", live=True),
    Param("support_model", str, "config:support_model",
          "foot-force model of the feed-forward torque", choices=SUPPORT_MODELS, live=True),
    Param("publish_rate", float, 500.0, "setpoint rate, Hz", 1.0, 2000.0, live=True),
    Param("blend_cycles", float, 1.0, "cycles over which a gait change blends", 0.0, 10.0,
          live=True),
    Param.ruled("start_cycles", "config:start_cycles"),
    Param("enable_cmd_vel", bool, False, "follow `cmd_vel` linear.x by the step length",
          live=True),
    Param("hip_frame_format", str, "{leg}_hip",
          "frame id of each leg's hip frame {O_h} in FootTrajectory (`{leg}`: the leg name)"),
) + FRAMES

SCALF_SIM = (
    Param("rate", float, 500.0, "sensor rate, Hz (the paper's rig: 80)", 1.0, 5000.0,
          live=True),
    Param("odom_rate", float, 50.0, "odometry rate, Hz", 1.0, 1000.0, live=True),
    Param("length_noise", float, 0.0, "std of Gaussian noise on lengths, m", 0.0, 0.01,
          live=True),
    Param("force_noise", float, 0.0, "std of Gaussian noise on forces, N", 0.0, 1000.0,
          live=True),
    Param("drop_rate", float, 0.0, "probability of dropping a sample", 0.0, 1.0, live=True),
    Param("seed", int, 0, "random seed (0: from the clock)", 0, 2 ** 31 - 1),
    Param("odom_frame", str, "odom", "frame of the odometry (REP-105)"),
) + FRAMES

SCALF_PHYSICS_SIM = (
    Param("state_rate", float, 100.0, "rate of `scalf/odom`, `joint_states` and "
          "`scalf/foot_contacts`, Hz (a divisor of `physics.control_rate`)", 1.0, 1000.0),
    Param("real_time_factor", float, 1.0, "simulated seconds per wall second", 0.01, 100.0,
          live=True),
    Param.ruled("standing_height", "config:standing_height",
                "H0 the twin starts standing at, m"),
    Param.ruled("start_cycles", "config:start_cycles",
                "the publisher's start ramp, cycles: the twin stands on its first pose"),
    Param("length_noise", float, 0.0, "std of Gaussian noise on lengths, m", 0.0, 0.01,
          live=True),
    Param("force_noise", float, 0.0, "std of Gaussian noise on forces, N", 0.0, 1000.0,
          live=True),
    Param("seals", bool, False, "the cylinders have the config's seals (Eq. 35), and the "
          "chambers' pressures and the supply's flow are published on `scalf/hydraulic_state` "
          "every control tick (docs/physics.md)"),
    Param("pressure_noise", float, 0.0, "std of Gaussian noise on the chamber pressures, Pa "
          "(with `seals`)", 0.0, 5e6, live=True),
    Param("seed", int, 0, "random seed (0: from the clock)", 0, 2 ** 31 - 1),
    Param("odom_frame", str, "odom", "frame of the odometry (REP-105)"),
    Param("publish_clock", bool, True, "publish `/clock` from the physics clock and stamp "
          "everything with it (a busy machine slows the clock; nodes follow it with "
          "`use_sim_time`); false: stamps on the wall clock, time a busy machine cannot "
          "simulate is skipped"),
    Param("wait_for_setpoints", float, 0.5, "on `/clock`, once setpoints flow, the clock "
          "waits at most this long (wall s) for the setpoints of the last /clock: a late controller "
          "slows the simulation instead of being extrapolated (0: never waits)", 0.0, 10.0),
    Param("clock_rate", float, 100.0, "rate of `/clock`, Hz of simulation time (a divisor of "
          "`physics.control_rate`; every node on simulation time wakes on each)", 1.0, 1000.0),
    Param("publish_robot_description", bool, True, "publish the URDF on `robot_description` "
          "(latched; false where robot_state_publisher does)"),
) + FRAMES

ENERGY_MONITOR = (
    Param("publish_rate", float, 50.0, "rate of `scalf/energy`, Hz", 0.1, 1000.0, live=True),
    Param("diagnostics_rate", float, 1.0,
          "rate of `/diagnostics`, Hz (a whole number of `scalf/energy` periods)",
          0.1, 100.0, live=True),
    Param.ruled("max_gap", _S.max_gap),
    Param.ruled("max_future", _S.max_future),
    Param.ruled("clock_jump_samples", _S.clock_jump_samples),
    Param.ruled("derivative_half_window", _S.derivative_half_window),
    Param.ruled("torque_half_window", _S.torque_half_window),
    Param.ruled("fit_half_width", _S.fit_half_width),
    Param.ruled("torque_half_width", _S.torque_half_width),
    Param("cost_window_cycles", int, _M.cost_window_cycles, "whole cycles in `energy_cost`", 1, 1000),
    Param("sensor_queue_depth", int, SENSOR_QUEUE_DEPTH, "samples the cylinder subscription "
          "queues while "
          "the executor is busy (2000: 4 s at 500 Hz; a shallower queue drops a burst as a gap)",
          10, 100_000),
    Param("use_odometry", bool, _M.use_odometry, "distance from `scalf/odom` when it covers the interval",
          live=True),
    Param("odometry_wait", float, _M.odometry_wait, "s of samples past a cycle's end that the cycle waits "
          "for odometry to reach it (then it takes the gait's velocity, counted)", 0.0, 30.0),
    Param("stale_timeout", float, 0.5, "no sample for this long is a stale sensor, s",
          0.01, 60.0, live=True),
    Param("cost_tolerance", float, 0.1,
          "\\|measured/predicted − 1\\| above which a warning is raised", 0.0, 10.0, live=True),
    Param("joint_state_topic", str, "",
          "also monitor this sensor_msgs/JointState topic (velocity and effort; '' off)",
          live=True),
) + FRAMES

BAG_RECORDER = (
    Param("out", str, "", "bag directory to create (must not exist; '': `scalf_<date>_<time>`)"),
    Param("queue_depth", int, SENSOR_QUEUE_DEPTH, "messages each subscription queues while the "
          "executor is busy (the monitor's `sensor_queue_depth`: a burst that overflows one "
          "queue and not the other is a gap in the bag only)", 10, 100_000),
    Param("topics", list, [], "topics to record, relative ones in the node's namespace ([]: the "
          "package's own, `topics.RECORDED`; ['']: every topic of a known type); requested "
          "topics not seen after `report_missing_after` are warned about, the defaults are not"),
    Param("storage", str, "mcap", "storage plugin", choices=STORAGES),
    Param.ruled("flush_interval", 0.5, live=True),
    Param("discovery_period", float, 0.5, "s between looks for new topics", 0.05, 60.0,
          live=True),
    Param("report_missing_after", float, 3.0,
          "s after start to report requested topics not seen", 0.1, 600.0),
)

ENERGY_OPTIMIZER = (
    Param("target_velocity", float, 1.0, "commanded speed the search holds, m/s (0: follow "
          "`cmd_vel` linear.x); a change restarts the search", 0.0, 5.0, live=True),
    Param("budget", int, DEFAULT_BUDGET, "gaits measured at most", 1, 10_000),
    Param("seed", int, 1, "seed of the search", 0, 2 ** 31 - 1),
    Param("search_params", str, DEFAULT_PARAMS, "searched parameters, of T, beta, H, H0 (the "
          "others stay at the gait in force when the search began)"),
    Param("support_model", str, "trunk", "velocity law that turns the speed into S, and the "
          "feed-forward the publisher is set to", choices=SUPPORT_MODELS),
    Param("objective", str, _E.objective, "what is minimised: `joint`, the paper's energy at "
          "the joints, or `supply`, what the pump paid for the same cycles (the monitor's "
          "`cycle_supply_energy`)", choices=OBJECTIVES),
    Param("settle_cycles", int, _E.settle_cycles, "whole cycles skipped after a candidate's blend", 0, 100),
    Param("eval_cycles", int, _E.eval_cycles, "whole cycles measured per candidate", 1, 1000),
    Param("speed_band", float, _E.speed_band, "\\|measured/commanded speed − 1\\| a measurement may "
          "have to count", 0.001, 0.5),
    Param("monitor_timeout", float, 2.0, "no `scalf/energy` for this long pauses the search "
          "on the best gait, s", 0.1, 60.0, live=True),
    Param("model_prior", bool, True, "start from the model's optimum too (besides the gait in "
          "force)"),
    Param("publisher", str, "trajectory_publisher", "the trajectory publisher node whose gait "
          "parameters are set (relative: in this node's namespace)"),
    Param("paused", bool, False, "hold the best gait and stop searching while true",
          live=True),
    Param("restart", bool, False, "set true to restart the search (reads back false)",
          live=True),
    Param("state_rate", float, 2.0, "rate of `scalf/optimizer_state` and `/diagnostics`, Hz",
          0.1, 50.0),
) + FRAMES

ENERGY_DASHBOARD = (
    Param("port", int, 8080, "TCP port of the page (0: any free port, logged)", 0, 65535),
    Param("bind", str, "127.0.0.1", "address to listen on: 127.0.0.1 (this machine only, the "
          "default), or e.g. 0.0.0.0 for a tablet on the robot's network (warned about)"),
    Param("update_rate", float, 10.0, "updates a second sent to each browser", 1.0, 60.0),
    Param("foxglove_port", int, -1, "TCP port of the Foxglove WebSocket protocol beside the "
          "page, on the same bind address (-1: off, the default; 0: any free port, logged)",
          -1, 65535),
)

SCHEMAS: Dict[str, Sequence[Param]] = {
    "trajectory_publisher": TRAJECTORY_PUBLISHER, "scalf_sim": SCALF_SIM,
    "scalf_physics_sim": SCALF_PHYSICS_SIM,
    "energy_monitor": ENERGY_MONITOR, "bag_recorder": BAG_RECORDER,
    "energy_optimizer": ENERGY_OPTIMIZER, "energy_dashboard": ENERGY_DASHBOARD,
}


def by_name(schema: Sequence[Param]) -> Dict[str, Param]:
    """The schema as a dict."""
    return {p.name: p for p in schema}


def validate(schema: Sequence[Param], values: Mapping[str, Any]) -> None:
    """Raise :class:`ParameterError` for the first invalid value of ``values``."""
    table = by_name(schema)
    for name, value in values.items():
        param = table.get(name)
        if param is None:
            continue
        why = param.check(value)
        if why is not None:
            raise ParameterError(why)


# -- the docs tables ---------------------------------------------------------------------------

BEGIN, END = "<!-- parameters:{} -->", "<!-- /parameters -->"


def table(node: str) -> str:
    """The markdown parameter table of a node (defaults as config/scalf.yaml ships them)."""
    rows = ["| parameter | type | default | range | live | meaning |",
            "|---|---|---|---|---|---|"]
    for p in SCHEMAS[node]:
        default = p.default
        if isinstance(default, str) and default.startswith("config:"):
            default = f"config (`{default[7:]}`)"
        elif isinstance(default, bool):
            default = str(default).lower()
        elif isinstance(default, str):
            default = f'"{default}"'
        else:
            default = _num(default) if not isinstance(default, list) else "[]"
        rows.append(f"| `{p.name}` | {_TYPE_NAMES[p.type]} | {default} | {p.range_text()} | "
                    f"{'yes' if p.live else 'read-only'} | {p.description} |")
    rows.append("| `robot.*` | (config) | config/scalf.yaml | | read-only | robot constants "
                "(trajectory_publisher, scalf_sim, scalf_physics_sim, energy_monitor; the physics "
                "node also `physics.*`) |"
                if node not in ("bag_recorder", "energy_dashboard") else "")
    return "\n".join(r for r in rows if r)


def render(text: str) -> str:
    """``text`` (docs/nodes.md) with every generated table replaced by the current one."""
    for node in SCHEMAS:
        begin = BEGIN.format(node)
        a = text.index(begin) + len(begin)
        b = text.index(END, a)
        text = text[:a] + "\n" + table(node) + "\n" + text[b:]
    return text


if __name__ == "__main__":      # regenerate the tables: --write docs/nodes.md
    if len(sys.argv) == 3 and sys.argv[1] == "--write":
        import pathlib
        path = pathlib.Path(sys.argv[2])
        path.write_text(render(path.read_text()))
    else:
        for node in SCHEMAS:
            print(f"## {node}\n\n{table(node)}\n")
