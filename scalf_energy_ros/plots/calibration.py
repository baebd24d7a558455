"""The calibration's figures: the fit per cycle, its residuals, and the mass per cycle."""
from __future__ import annotations

import pathlib

import numpy as np


def plot_calibration(cal, out: pathlib.Path) -> dict:
    """``calibration_fit.png`` (energy per cycle, measured against the model before and after,
    and the residuals) and ``calibration_mass.png`` (the trunk's mass each cycle's foot forces
    give, with the fit); returns {name: path}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = cal.rows
    x = np.arange(len(rows))
    edges = np.flatnonzero([i > 0 and rows[i].bag != rows[i - 1].bag for i in range(len(rows))])
    measured = np.array([r.measured_calibrated_j for r in rows])
    measured_start = np.array([r.energy_j for r in rows])
    before = np.array([r.predicted_start_j for r in rows])
    after = np.array([r.predicted_j for r in rows])

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.6), dpi=110, sharex=True,
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(x, measured, "o", ms=3, label="measured")
    top.plot(x, before, "-", lw=1.0, label="model, starting config")
    top.plot(x, after, "--", lw=1.2, label="model, calibrated")
    top.set_ylabel("energy per cycle (J)")
    top.set_title(f"{len(rows)} whole cycles of {len(cal.bags)} bag(s)", fontsize=10)
    top.legend(fontsize=8, loc="best")
    with np.errstate(invalid="ignore", divide="ignore"):
        bottom.plot(x, 100 * (measured / after - 1), "o", ms=3, color="C2",
                    label="measured / calibrated - 1")
        bottom.plot(x, 100 * (measured_start / before - 1), ".", ms=2, color="C1",
                    label="measured / starting - 1")
    bottom.axhline(0.0, color="k", lw=0.6)
    bottom.set_ylabel("residual (%)")
    bottom.set_xlabel("cycle (bags in the order given)")
    bottom.legend(fontsize=8, loc="best")
    for ax in (top, bottom):
        for e in edges:
            ax.axvline(e - 0.5, color="0.6", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fit_png = out / "calibration_fit.png"
    fig.savefig(fit_png)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(9, 3.4), dpi=110)
    ax.plot(x, [r.mass_kg for r in rows], "o", ms=3, label="per cycle (foot forces)")
    ax.axhline(cal.start_value, color="C1", lw=1.0, label=f"starting {cal.start_value:.1f} kg")
    if cal.converged:
        se = cal.standard_error if np.isfinite(cal.standard_error) else 0.0
        ax.axhspan(cal.value - 2 * se, cal.value + 2 * se, color="C2", alpha=0.25)
        ax.axhline(cal.value, color="C2", lw=1.2,
                   label=f"fitted {cal.value:.2f} +- {se:.2f} kg")
    for e in edges:
        ax.axvline(e - 0.5, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("cycle (bags in the order given)")
    ax.set_ylabel("trunk mass (kg)")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    mass_png = out / "calibration_mass.png"
    fig.savefig(mass_png)
    plt.close(fig)
    return {"fit": fit_png, "mass": mass_png}
