"""Shake-test speed on one core: a 30 s record, wall time and real-time factor.

The record is a 30 s Kanai-Tajimi synthetic (seed 1, vertical, design PGA
0.2 g, so 0.18 g vertical), run
for each variant at the rig's step (params.TIMESTEP_S, one step per sample). Reported:
the simulation loop's wall time (``Run.wall_time_s``), the whole shake
(motion preparation, simulation, summary with its response-spectrum estimate)
and the real-time factor, simulated seconds per wall second, of each.

Run: OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/shake_speed.py
"""

from __future__ import annotations

import time

from crane_mj.rig import compiled
from crane_mj.rig.variants import VARIANTS
from crane_mj.seismic import excitation, response, sources

DURATION_S = 30.0


def main(repeats: int = 3) -> None:
    """Time a 30 s shake of each variant, best of ``repeats``; print the speeds."""
    dt = compiled.make_rig().model.opt.timestep
    motion = sources.load_motion(sources.Source(synthetic=1), dt, DURATION_S).motion
    print(f"{motion.name}: {DURATION_S:g} s at {dt * 1e3:g} ms steps "
          f"({round(DURATION_S / dt)} steps)")
    for variant in VARIANTS:
        r = compiled.make_rig(variant=variant)
        best_sim = best_total = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            base = excitation.base_motion(motion, "vertical", DURATION_S, dt,
                                          sources.DEFAULT_GENERATED_PGA_G)
            result = response.shake(r, base)
            response.summary(r, result)
            best_total = min(best_total, time.perf_counter() - start)
            best_sim = min(best_sim, result.run.wall_time_s)
        print(f"{variant:17s} simulation {best_sim:6.2f} s wall ({DURATION_S / best_sim:5.1f}x "
              f"real time); whole shake {best_total:6.2f} s ({DURATION_S / best_total:5.1f}x)")


if __name__ == "__main__":
    main()
