"""What the pump pays: the hydraulic chain from the supply to the joint (chain.py), and its
energy over a gait cycle (energy.py)."""
