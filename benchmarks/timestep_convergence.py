"""Timestep convergence of the drop test (justifies params.TIMESTEP_S).

For each timestep: peak |bridge displacement|, peak cord tension and the four
criteria; the change from halving the timestep must stay under 1% for the peaks.
Run: python benchmarks/timestep_convergence.py
"""

from __future__ import annotations

import numpy as np

from crane_mj import metrics, rig, simulate


def peaks(timestep: float) -> dict[str, float]:
    r = rig.make_rig()
    r.model.opt.timestep = timestep
    run = simulate.drop(r, 3.0, sample_rate_hz=500.0)  # a whole number of steps for each
    return {"peak_bridge_mm": float(np.abs(run.bridge).max() * 1e3),
            "peak_cord_n": float(run.cord_tension.max()),
            "first_wave_mm": metrics.bridge_first_wave_amplitude_mm(run.time, run.bridge),
            "first_separation_s": metrics.bounce_duration_s(run.time, run.bounce > 0),
            "wall_s": run.wall_time_s}


def main() -> None:
    rows = {dt: peaks(dt) for dt in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4)}
    keys = list(next(iter(rows.values())))
    print("timestep_s " + " ".join(f"{k[:22]:>22s}" for k in keys))
    for dt, row in rows.items():
        print(f"{dt:<10g} " + " ".join(f"{row[k]:22.5g}" for k in keys))
    dts = list(rows)
    for coarse, fine in zip(dts, dts[1:], strict=False):
        change = {k: abs(rows[coarse][k] / rows[fine][k] - 1) for k in ("peak_bridge_mm",
                                                                         "peak_cord_n")}
        print(f"halving {coarse:g} -> {fine:g}: " + ", ".join(f"{k} {v:.3%}" for k, v in
                                                               change.items()))


if __name__ == "__main__":
    main()
