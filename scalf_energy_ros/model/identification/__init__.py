"""What a robot's own measurements identify about it (``scalf-energy calibrate``)."""
