"""``python -m scalf_energy_ros.cli``."""
try:
    from .entry import main
except KeyboardInterrupt:              # a Ctrl-C in the import itself: one line, no traceback
    import sys
    print("scalf-energy: interrupted: nothing finished to report", file=sys.stderr)
    raise SystemExit(130) from None

raise SystemExit(main())
