"""``scalf-energy demo``: the embedded default job (until the live nodes exist: the model)."""
from __future__ import annotations

from . import predict
from .common import add_config_option


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("demo", help="run the simulated SCalf demo")
    add_config_option(p)
    p.add_argument("--duration", type=float, default=20.0, help="seconds (live demo)")
    p.add_argument("--out", metavar="DIR", help="output directory")
    p.set_defaults(func=run)


def run(args) -> int:
    """Print the model's prediction for the default gait."""
    for name in ("step_length", "gait_cycle", "step_height", "standing_height", "duty_cycle",
                 "support"):
        setattr(args, name, None)
    args.json = False
    args.samples = 2000
    return predict.run(args)
