"""The robot and the gait as data: the parameters (params.py), the config loader (config.py) and
the hydraulic supply (supply.py), each checked where it is read."""
