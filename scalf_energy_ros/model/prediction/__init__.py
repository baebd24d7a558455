"""The model's prediction of a gait: the robot's state along it, its energy per cycle and cost
(Eq. 34, 37), and whether it is feasible."""
