"""The paper's equations: the leg's kinematics (Eq. 1-4), the foot trajectory (Eq. 38-41),
the dynamics (Eq. 5-33), the support forces, the actuators (Eq. 35, 36, 42, 44), per-leg kinds and
the limits of a feasible trot."""
