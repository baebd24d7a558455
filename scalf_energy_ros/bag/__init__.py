"""rosbag2 recording and offline analysis (MCAP and sqlite3), without a ROS install.

Reading needs only numpy and rosbags (for the type store): the package's message types are
registered at run time from the ``.msg`` files in ``msg_defs/``.
"""
