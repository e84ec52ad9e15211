"""Drop-test speed on one core: wall time, steps per second, real-time factor.

Run: OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/drop_speed.py
"""

from __future__ import annotations

import time

import mujoco

from crane_mj.common import runs
from crane_mj.rig import compiled
from crane_mj.rig.variants import VARIANTS


def main(repeats: int = 5) -> None:
    """Print the best of ``repeats`` drop timings per variant."""
    for variant in VARIANTS:
        r = compiled.make_rig(variant=variant)
        best = min(runs.drop(r, 3.0).wall_time_s for _ in range(repeats))
        steps = round(3.0 / r.model.opt.timestep)
        print(f"{variant:17s} 3 s drop: {best * 1e3:7.1f} ms wall, {steps / best:9.0f} steps/s, "
              f"{3.0 / best:5.1f}x real time")
    r = compiled.make_rig()
    r.reset_held()
    r.release()
    n = 6000
    start = time.perf_counter()
    mujoco.mj_step(r.model, r.data, n)
    bare = time.perf_counter() - start
    print(f"bare mj_step loop in C (nonlinear, callback on): {bare / n * 1e6:.1f} us/step")


if __name__ == "__main__":
    main()
