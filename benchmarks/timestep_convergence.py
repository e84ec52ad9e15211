"""Timestep convergence of the drop test (justifies params.TIMESTEP_S).

For each timestep, the nonlinear and linear variants are dropped for 3 s and
sampled at every step: peak |bridge displacement|, peak cord tension and the
paper's four criteria (the acceleration criteria only where the step rate
reaches criteria.MIN_SAMPLE_RATE_HZ). The last columns give each value's
change against the finest step.
Run: python benchmarks/timestep_convergence.py
"""

from __future__ import annotations

import numpy as np

from crane_mj.common import runs
from crane_mj.paper import criteria
from crane_mj.rig import compiled

TIMESTEPS_S = (1e-3, 5e-4, 4e-4, 2e-4, 1e-4, 5e-5)


def figures(variant: str, timestep: float) -> dict[str, float]:
    """The criteria and peaks of a 3 s drop of ``variant`` at ``timestep`` [s]."""
    r = compiled.make_rig(variant=variant)
    r.model.opt.timestep = timestep
    run = runs.drop(r, 3.0, sample_rate_hz=1.0 / timestep)
    out = {"peak_bridge_mm": float(np.abs(run.bridge).max() * 1e3),
           "peak_cord_n": float(run.cord_tension.max()),
           "first_wave_mm": criteria.bridge_first_wave_amplitude_mm(run.time, run.bridge),
           "bounce_s": criteria.bounce_duration_s(run.time, run.bounce > 0)}
    if 1.0 / timestep >= criteria.MIN_SAMPLE_RATE_HZ * (1 - 1e-9):
        for name, acc in (("trolley_acc", run.trolley_acc), ("weight_acc", run.weight_acc)):
            filtered = criteria.accelerometer(run.time, acc)
            out[name] = criteria.amplitude_after_first_half_wave(filtered)
    out["wall_s"] = run.wall_time_s
    return out


def main() -> None:
    """Print the figures at each timestep against the finest."""
    for variant in ("nonlinear", "linear"):
        rows = {dt: figures(variant, dt) for dt in TIMESTEPS_S}
        finest = rows[TIMESTEPS_S[-1]]
        keys = [k for k in finest if k != "wall_s"]
        print(f"variant {variant}")
        print("timestep_s " + " ".join(f"{k:>15s}" for k in [*keys, "wall_s"]) + "   change vs "
              f"{TIMESTEPS_S[-1]:g} s")
        for dt, row in rows.items():
            values = " ".join(f"{row[k]:15.5g}" if k in row else f"{'-':>15s}"
                              for k in [*keys, "wall_s"])
            change = " ".join(f"{row[k] / finest[k] - 1:+.2%}" for k in keys if k in row)
            print(f"{dt:<10g} {values}   {change}")


if __name__ == "__main__":
    main()
