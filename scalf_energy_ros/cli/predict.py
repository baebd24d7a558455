"""``scalf-energy predict``: energy per cycle and energy cost of one gait."""
from __future__ import annotations

import argparse

from ..model.prediction.energy import predict_energy
from ..model.prediction.feasibility import check_feasible
from .common import add_config_option, add_gait_options, add_supply_option, dump_json, integer, load


def register(sub) -> None:
    """Add the sub-command."""
    p = sub.add_parser("predict", help="energy per cycle and energy cost of a gait",
                       description="Model prediction (Eq. 34, 37) for one trot gait.")
    add_gait_options(p)
    add_config_option(p)
    add_supply_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--samples", type=integer(100, 100_000), default=2000,
                   help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args) -> int:
    """Predict and print."""
    robot, gait, support = load(args)
    check_feasible(robot, gait, support)
    pred = predict_energy(robot, gait, support, samples_per_cycle=args.samples,
                          supply=True)
    out = pred.as_dict()
    out["supply"] = pred.supply.as_dict()
    if args.json:
        dump_json(out)
        return 0
    print(f"gait: S={gait.step_length:g} m  T={gait.gait_cycle:g} s  H={gait.step_height:g} m  "
          f"H0={gait.standing_height:g} m  beta={gait.duty_cycle:g}  support={support}")
    print(f"  stance energy per cycle   {out['stance_energy_j']:10.2f} J   (robot)")
    print(f"  swing energy per cycle    {out['swing_energy_j']:10.2f} J")
    print(f"  total energy per cycle    {out['total_energy_j']:10.2f} J")
    ref = out["reference_leg"]
    print(f"  {ref.upper() + ' leg per cycle':<25} {out[f'{ref}_total_energy_j']:10.2f} J   "
          f"(stance {out[f'{ref}_stance_energy_j']:.2f}, "
          f"swing {out[f'{ref}_swing_energy_j']:.2f}; share {100 * out[f'{ref}_share']:.1f} %)")
    print(f"  mean power                {out['mean_power_w']:10.2f} W")
    print(f"  velocity                  {out['velocity_m_s']:10.3f} m/s")
    print(f"  energy cost               {out['energy_cost_j_per_m']:10.2f} J/m")
    print(f"  cost of transport         {out['cost_of_transport']:10.4f}")
    sup = out["supply"]
    print(f"at the pump ({sup['supply_mode']}, robot.hydraulics; docs/hydraulics.md):")
    print(f"  supply energy per cycle   {sup['supply_energy_j']:10.2f} J")
    print(f"    valve loss              {sup['valve_loss_j']:10.2f} J")
    print(f"    leakage                 {sup['leakage_energy_j']:10.2f} J")
    if sup["relief_loss_j"]:
        print(f"    relief valve            {sup['relief_loss_j']:10.2f} J")
    print(f"  supply energy cost        {sup['supply_energy_cost_j_per_m']:10.2f} J/m")
    print(f"  shaft energy cost         {sup['shaft_energy_cost_j_per_m']:10.2f} J/m   "
          "(/ pump efficiency)")
    print(f"  hydraulic efficiency      {100 * sup['hydraulic_efficiency']:10.2f} %   "
          "(joint energy / supply energy)")
    if sup["beyond_supply_fraction"]:
        print(f"  force beyond supply       {100 * sup['beyond_supply_fraction']:10.2f} % of the "
              "cycle")
    return 0
