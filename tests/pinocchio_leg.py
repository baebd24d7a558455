"""SCalf's planar leg in Pinocchio (PyPI ``pin``): an independent reference for Eq. 5-16.

The leg is built from Table 1: two revolute joints about the hip frame's y axis (theta
positive turns the foot backwards, -x, as in Eq. 1), each link's COM at l_m along the link
rotated by epsilon, inertia about the COM (the errata's reading), gravity -z. A foot force
enters as an external force on the shank at the foot point. Pinocchio is a test-only
dependency: import this module only where it is installed.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin


def build_leg(leg, gravity):
    """Pinocchio model, data and the knee joint id of the planar leg."""
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    # Joint axis: rotation about +y maps the downward link -z towards -x: R_y(theta)(0,0,-l) =
    # (-l sin theta, 0, -l cos theta), which is Eq. 1's x = -l1 sin(theta1).
    hip_placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, -leg.hip_length]))
    j1 = model.addJoint(0, pin.JointModelRY(), hip_placement, "hip_pitch")
    com1 = leg.thigh_com_distance * np.array([-np.sin(leg.thigh_com_angle), 0.0,
                                              -np.cos(leg.thigh_com_angle)])
    inertia1 = np.diag([leg.thigh_inertia, leg.thigh_inertia, leg.thigh_inertia])
    model.appendBodyToJoint(j1, pin.Inertia(leg.thigh_mass, com1, inertia1), pin.SE3.Identity())
    knee_placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, -leg.thigh_length]))
    j2 = model.addJoint(j1, pin.JointModelRY(), knee_placement, "knee_pitch")
    com2 = leg.shank_com_distance * np.array([-np.sin(leg.shank_com_angle), 0.0,
                                              -np.cos(leg.shank_com_angle)])
    inertia2 = np.diag([leg.shank_inertia, leg.shank_inertia, leg.shank_inertia])
    model.appendBodyToJoint(j2, pin.Inertia(leg.shank_mass, com2, inertia2), pin.SE3.Identity())
    return model, model.createData(), j2


def rnea(model, data, knee_joint, leg, q, qd, qdd, foot_force=None):
    """Joint torques by RNEA; ``foot_force`` [f_x, f_z] is the ground force on the foot."""
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    if foot_force is not None:
        # force on the foot, expressed in the world; RNEA wants it in the joint's local frame
        pin.forwardKinematics(model, data, q)
        o_m = data.oMi[knee_joint]
        foot_local = np.array([0.0, 0.0, -leg.shank_length])
        f_world = np.array([foot_force[0], 0.0, foot_force[1]])
        f_local = o_m.rotation.T @ f_world
        fext[knee_joint] = pin.Force(f_local, np.cross(foot_local, f_local))
        return pin.rnea(model, data, q, qd, qdd, fext)
    return pin.rnea(model, data, q, qd, qdd)
