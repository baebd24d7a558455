"""``scalf-energy calibrate``: the parameters a robot's own bags identify, fitted, written as a
config (docs/calibration.md)."""
