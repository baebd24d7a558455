"""Closed-loop energy seeking: the gait that is cheapest on the robot, not in the model."""
