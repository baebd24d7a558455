"""``python -m scalf_energy_ros.cli``."""
from .entry import main

raise SystemExit(main())
