"""rosbag2 files (MCAP and sqlite3) without a ROS install: reading, the log-time merge, CDR
decoding, writing and recovery (the energy analysis is :mod:`..analysis`).

Reading needs only numpy and rosbags (for the type store): the package's message types are
registered at run time from the ``.msg`` files in ``msg_defs/``.
"""
