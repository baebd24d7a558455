"""The live web page of the robot's energy: its state (state.py) and its server (server.py)."""
