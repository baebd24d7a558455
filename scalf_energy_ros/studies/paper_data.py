"""The numbers the paper publishes (Sec. 5; listed in docs/errata.md), robot E_cost in J/m."""
from __future__ import annotations

# table -> (gait parameter varied, values, published E_cost J/m); other parameters at Table 4.
TABLES = {
    "Table 5": ("step_height", (0.04, 0.08, 0.12, 0.16, 0.20),
                (607.44, 656.17, 719.80, 803.52, 907.08)),
    "Table 6": ("standing_height", (0.50, 0.55, 0.60, 0.65, 0.70),
                (787.17, 712.88, 656.17, 612.50, 580.59)),
    "Table 7": ("gait_cycle", (0.5, 0.6, 0.7, 0.8, 0.9, 1.0),
                (656.17, 603.20, 572.72, 555.15, 545.33, 539.83)),
    "Table 8": ("duty_cycle", (0.2, 0.3, 0.4, 0.5, 0.6, 0.7),
                (761.00, 659.62, 639.68, 656.17, 710.71, 842.25)),
}

# Sec. 5.3: the recommended gait (beta = 0.4): robot energies per cycle, J, and E_cost, J/m.
BETA_04 = {"stance_energy_j": 217.45, "swing_energy_j": 102.39, "total_energy_j": 319.84,
           "energy_cost_j_per_m": 639.68}

# Sec. 5.1: the RF leg over 5 cycles of the Table 4 gait.
SEC51 = {"cycles": 5, "simulation_energy_j": 421.80, "simulation_mean_power_w": 168.72,
         "experiment_energy_j": 393.69, "experiment_mean_power_w": 157.48,
         "sensor_rate_hz": 80.0}

# Sec. 5.2.1, Fig. 13: step lengths studied (E and E_cost grow with S, E_cost more slowly).
FIG13_STEP_LENGTHS = (0.15, 0.20, 0.25, 0.30, 0.35, 0.40, 0.45, 0.50)

# Sec. 5.2, Figs. 13-17: each parameter's sweep (the tables' values, and Fig. 13's step lengths).
FIGURE_SWEEPS = (("Fig. 13", "step_length", FIG13_STEP_LENGTHS),
                 *((f"Fig. {n}", TABLES[t][0], TABLES[t][1])
                   for n, t in ((14, "Table 5"), (15, "Table 6"), (16, "Table 7"), (17, "Table 8"))))

# Sec. 5.3 / 6: the recommended gait.
RECOMMENDED_GAIT = {"step_length": 0.25, "gait_cycle": 0.5, "step_height": 0.08,
                    "standing_height": 0.6, "duty_cycle": 0.4}
