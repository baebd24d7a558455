"""``python -m scalf_energy_ros.cli``."""
from .main import main

raise SystemExit(main())
