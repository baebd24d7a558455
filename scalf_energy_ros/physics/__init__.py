"""The MuJoCo physics twin of SCalf: a robot whose signals no part of the model core computed.

``params`` (the config's ``physics.*`` section), ``mjcf`` (the MJCF model generated from the
config: links, cylinders as spatial tendons, feet with contact), ``controller`` (joint PD plus
feed-forward turned into cylinder force through MuJoCo's moment arms), ``twin`` (the simulated
robot: commands in, sensor readings out) and ``offline`` (trajectory and twin in one process,
faster than real time, into a rosbag2 bag). ``mujoco`` is imported only here, never by the model
core, so the rest of the package works without it.
"""
