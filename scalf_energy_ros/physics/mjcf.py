"""The MJCF model of SCalf, generated from the robot config (one source of the constants).

Frames follow the model core: each leg's hip frame {O_h} sits at (±hip_offset_x, ±hip_offset_y,
hip_offset_z) in the trunk frame {O_b}; the hip pitch axis is l0 below it; both pitch joints
turn about +y, so a positive angle swings the foot backwards (-x), as in Eq. 1. Each link's COM
is l_m from its joint along the link turned by epsilon; its inertia is about the COM (Table 1,
errata reading), the same diagonal value on all three axes (only I_yy acts while the leg stays in
its plane). The trunk carries ``body_mass``; the hip links l0 are part of it (the model gives
them no mass).

Each cylinder is a spatial tendon between a mount on the parent body at distance a_i from the
joint and one on the child at b_i, placed so that the angle between them at the joint is Eq. 36's
alpha_i (alpha_1 = pi/2 - theta1 - (e1 + e2), alpha_2 = pi - theta2 - (e3 - e4)). A ``general``
actuator on each tendon with unit gain applies the commanded force along it: MuJoCo's
``actuator_length`` is then the cylinder length c, its velocity c', its force f (MuJoCo's sign:
positive pushes, i.e. lengthens; the package's sign is the opposite, see ``twin``), and the
joint torque comes from MuJoCo's own tendon geometry. The stroke is a tendon limit; the force
limit the actuator's force range: the supply's limits (which the controller's hydraulic force
keeps) widened by the most the seals' friction adds to the rod's force at twice the valve's
``max_velocity`` (``twin``: the rod passes F_h - f_f).

A 3-DoF leg (SCalf's) has its rolling hip at the hip frame: a hinge about the trunk's x axis,
turned so that a positive angle abducts the leg on either side (+x on the left legs, -x on the
right), carrying the hip link l0 (``hip_link_mass``, taken from the trunk) down to the pitch
axis, with the hip pitch cylinder's base on it. The rolling hip's cylinder runs from the trunk,
at a_0 towards the midline, to the hip link at b_0 below the roll axis: the angle between them
is alpha0 + theta0 (:attr:`.LegKind.mirror`).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Tuple

import numpy as np

from ..model.description.params import LegKind, RobotParameters
from .params import PhysicsParameters, check_against

# Direction of angle phi in the sagittal plane: R_y(phi) (0, 0, -1) = (-sin phi, 0, -cos phi).


def direction(phi: float) -> np.ndarray:
    """Unit vector at angle ``phi`` from straight down, turned about +y (as the joints turn)."""
    return np.array([-math.sin(phi), 0.0, -math.cos(phi)])


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def mount_directions(kind: LegKind) -> Tuple[Tuple[float, float], Tuple[float, float]]:
    """(parent, child) mount angles of the hip and knee cylinders of a kind of leg, rad.

    The angle between the two mounts seen from the joint is parent - child - theta, which is
    Eq. 36's alpha when parent - child = pi/2 - (e1 + e2) (hip) and pi - (e3 - e4) (knee). The
    hip cylinder's rod end is on the thigh along the link (child 0); the knee cylinder's base is
    on the thigh along the link towards the hip (parent pi). A leg whose knee bends backward is
    the mirror image: every mount angle negated, so the angle is Eq. 36's alpha of -theta.
    """
    k_hip, k_knee = (float(v) for v in kind.actuator.angle_offsets)
    s = kind.knee
    return (s * (math.pi / 2 - k_hip), 0.0), (s * math.pi, s * k_knee)


def roll_direction(phi: float, side: float) -> np.ndarray:
    """Unit vector in a hip's y-z plane at angle ``phi`` from straight down, positive away from
    the trunk's midline on the leg's ``side`` (+1 left, -1 right): as the rolling hip turns."""
    return np.array([0.0, side * math.sin(phi), -math.cos(phi)])


def roll_mounts(kind: LegKind) -> Tuple[float, float]:
    """(parent, child) mount angles of the rolling hip's cylinder in :func:`roll_direction`'s
    measure, rad: the rod end straight down the hip link (0), the base at -alpha0 (towards the
    midline), so the angle between them is alpha0 + theta0."""
    return -float(kind.actuator.mount_angle_zero[0]), 0.0


def leg_side(physics: PhysicsParameters, leg: str) -> float:
    """+1 for a left leg (+y, REP-103), -1 for a right one."""
    return 1.0 if leg in physics.left_legs else -1.0


def trunk_inertia(robot: RobotParameters, physics: PhysicsParameters) -> np.ndarray:
    """Principal inertia of a uniform box of ``body_mass`` with ``body_size``, kg m^2."""
    x, y, z = physics.body_size
    m = robot.body_mass
    return m / 12.0 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])


def com_offset(distance: float, angle: float) -> np.ndarray:
    """A link's COM in its joint frame: ``distance`` along the link turned by ``angle``."""
    return distance * direction(angle)


def hip_link_inertial(leg, physics: PhysicsParameters):
    """(mass, COM, diagonal inertia) of a rolling hip's link l0 in its joint frame: a rod of
    ``hip_link_mass`` from the roll axis down to the pitch axis (the MJCF's and the URDF's)."""
    m, length = physics.hip_link_mass, leg.hip_length
    return m, np.array([0.0, 0.0, -length / 2]), np.full(3, m * length ** 2 / 12)


def trunk_mass(robot: RobotParameters, physics: PhysicsParameters) -> float:
    """The trunk's own mass: ``body_mass`` less the rolling hips' links that move apart from it."""
    return robot.body_mass - (len(robot.leg_names) * physics.hip_link_mass
                              if robot.rolling_hip else 0.0)


def standing_height(robot: RobotParameters, physics: PhysicsParameters, h0: float) -> float:
    """Trunk-centre height when the stance feet stand at z = -H0 in the hip frames, m."""
    return h0 - robot.hip_offset_z + robot.foot_radius


def _link(parent, name: str, pos, joint: str, mass: float, com_distance: float,
          com_angle: float, inertia: float, length: float, radius: float):
    """A leg link: a body hinged about +y at ``pos`` with its COM, inertia and a capsule."""
    body = ET.SubElement(parent, "body", name=name, pos=_fmt(pos))
    ET.SubElement(body, "joint", name=joint, type="hinge", axis="0 1 0")
    ET.SubElement(body, "inertial", mass=repr(mass), pos=_fmt(com_offset(com_distance, com_angle)),
                  diaginertia=_fmt([inertia] * 3))
    ET.SubElement(body, "geom", type="capsule", size=repr(radius),
                  fromto=_fmt([0, 0, 0, 0, 0, -length]))
    return body


def friction_margin(robot: RobotParameters, max_velocity: float) -> float:
    """The most the seals' friction (Eq. 35) adds to a cylinder's rod force, N: at twice its
    valve's largest piston speed, either way."""
    v = 2.0 * float(max_velocity)
    f = robot.friction.force_of_velocity(np.array([-v, v]))
    return float(np.abs(f).max()) + robot.friction.static_extend + robot.friction.static_retract


def build_mjcf(robot: RobotParameters, physics: PhysicsParameters, *,
               standing: float = 0.6) -> str:
    """The MJCF text of the robot on its rig (or free), trunk at the height of ``standing`` =
    H0; every leg by its own kind (links, masses, mounts, knee)."""
    check_against(robot, physics)
    root = ET.Element("mujoco", model="scalf")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    ET.SubElement(root, "option", timestep=repr(physics.timestep), gravity=f"0 0 {-robot.gravity!r}",
                  integrator="implicitfast")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", density="0")
    world = ET.SubElement(root, "worldbody")
    solref = f"{physics.contact_time_constant!r} {physics.contact_damping_ratio!r}"
    ET.SubElement(world, "geom", name="ground", type="plane", size="0 0 1", contype="1",
                  conaffinity="1", friction=f"{physics.foot_friction!r} 0.005 0.0001",
                  solref=solref)
    z0 = standing_height(robot, physics, standing)
    trunk = ET.SubElement(world, "body", name="trunk", pos=f"0 0 {z0!r}")
    if physics.base == "free":
        ET.SubElement(trunk, "freejoint", name="base")
    else:
        ET.SubElement(trunk, "joint", name="rig_x", type="slide", axis="1 0 0")
        ET.SubElement(trunk, "joint", name="rig_z", type="slide", axis="0 0 1")
        ET.SubElement(trunk, "joint", name="rig_pitch", type="hinge", axis="0 1 0")
    ET.SubElement(trunk, "inertial", pos="0 0 0", mass=repr(trunk_mass(robot, physics)),
                  diaginertia=_fmt(trunk_inertia(robot, physics)))
    ET.SubElement(trunk, "geom", name="trunk", type="box",
                  size=_fmt(np.asarray(physics.body_size) / 2), contype="1", conaffinity="0",
                  solref=solref)
    ET.SubElement(trunk, "site", name="imu", pos="0 0 0")
    tendon = ET.SubElement(root, "tendon")
    actuator = ET.SubElement(root, "actuator")
    for name, hip_x, kind in zip(robot.leg_names, robot.hip_x, robot.leg_kinds):
        leg, act = kind.leg, kind.actuator
        (hip_parent, hip_child), (knee_parent, knee_child) = mount_directions(kind)
        side = leg_side(physics, name)
        hip_frame = np.array([hip_x, side * physics.hip_offset_y, robot.hip_offset_z])
        cylinders = [f"{name}_{s}" for s in robot.actuator_suffixes]
        joints = [f"{name}_{j}" for j in robot.joint_names]
        ET.SubElement(trunk, "site", name=f"{name}_hip", pos=_fmt(hip_frame))
        if robot.rolling_hip:               # the hip link turns about x; the pitch joints on it
            roll_parent, roll_child = roll_mounts(kind)
            ET.SubElement(trunk, "site", name=f"{cylinders[0]}_base",
                          pos=_fmt(hip_frame + act.a[0] * roll_direction(roll_parent, side)))
            hip = ET.SubElement(trunk, "body", name=f"{name}_hip", pos=_fmt(hip_frame))
            ET.SubElement(hip, "joint", name=joints[0], type="hinge", axis=_fmt([side, 0, 0]))
            mass, com, inertia = hip_link_inertial(leg, physics)
            ET.SubElement(hip, "inertial", mass=repr(mass), pos=_fmt(com),
                          diaginertia=_fmt(inertia))
            ET.SubElement(hip, "site", name=f"{cylinders[0]}_rod",
                          pos=_fmt(act.b[0] * roll_direction(roll_child, side)))
            hip_body, hip_axis = hip, np.array([0.0, 0.0, -leg.hip_length])
        else:
            hip_body, hip_axis = trunk, hip_frame - [0, 0, leg.hip_length]
        j = robot.sagittal.start            # the hip pitch joint's index
        hip_cyl, knee_cyl = cylinders[j:]
        ET.SubElement(hip_body, "site", name=f"{hip_cyl}_base",
                      pos=_fmt(hip_axis + act.a[j] * direction(hip_parent)))
        thigh = _link(hip_body, f"{name}_thigh", hip_axis, joints[j], leg.thigh_mass,
                      leg.thigh_com_distance, leg.thigh_com_angle, leg.thigh_inertia,
                      leg.thigh_length, 0.025)
        ET.SubElement(thigh, "site", name=f"{hip_cyl}_rod", pos=_fmt(act.b[j] * direction(hip_child)))
        knee_axis = np.array([0.0, 0.0, -leg.thigh_length])
        ET.SubElement(thigh, "site", name=f"{knee_cyl}_base",
                      pos=_fmt(knee_axis + act.a[j + 1] * direction(knee_parent)))
        shank = _link(thigh, f"{name}_shank", knee_axis, joints[j + 1], leg.shank_mass,
                      leg.shank_com_distance, leg.shank_com_angle, leg.shank_inertia,
                      leg.shank_length, 0.02)
        ET.SubElement(shank, "site", name=f"{knee_cyl}_rod",
                      pos=_fmt(act.b[j + 1] * direction(knee_child)))
        foot = _fmt([0, 0, -leg.shank_length])
        ET.SubElement(shank, "geom", name=f"{name}_foot", type="sphere", pos=foot,
                      size=repr(robot.foot_radius), contype="1", conaffinity="0",
                      friction=f"{physics.foot_friction!r} 0.005 0.0001", solref=solref,
                      condim="3")
        ET.SubElement(shank, "site", name=f"{name}_foot", pos=foot,
                      size=repr(robot.foot_radius))
        for i, cyl in enumerate(cylinders):
            spatial = ET.SubElement(tendon, "spatial", name=cyl,
                                    range=_fmt([act.stroke_min[i], act.stroke_max[i]]))
            ET.SubElement(spatial, "site", site=f"{cyl}_base")
            ET.SubElement(spatial, "site", site=f"{cyl}_rod")
            seal = friction_margin(robot, act.max_velocity[i])
            limits = [-robot.pull_force_limit[i] - seal, robot.push_force_limit[i] + seal]
            ET.SubElement(actuator, "general", name=cyl, tendon=cyl, gainprm="1",
                          biasprm="0 0 0", ctrlrange=_fmt(limits), forcerange=_fmt(limits))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")

