"""Offline energy analysis of rosbag2 bags with the live monitor's own code, and its reports
(JSON, CSV, Markdown). The bags themselves are read and written by :mod:`..bag`."""
