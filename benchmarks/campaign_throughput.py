"""Campaign throughput: simulated seconds per wall second with 1 and 2 local workers.

A stripes campaign of Kanai-Tajimi synthetics (``RECORDS`` seeds, ``LEVELS``,
``DURATION_S`` each, vertical, nonlinear variant) is run through the
campaign driver (:func:`crane_mj.campaign.execute.execute`: process pool,
journal fsynced per run) into a fresh directory, once per worker count. The
pool is started and warmed (each worker has imported the package and built
its rig) before the clock starts, so the figure is the steady-state rate; the
pool's start-up is printed beside it. The same campaign must give the same
rows with either count (checked, wall time excepted).

Target: 2 workers at least 1.8x one. On a 2-core machine anything else
running (a test suite) takes a core and shows up directly in the ratio: the
script prints the load average before and after. To tell the campaign's own
overhead from the machine's, the same runs are also timed as bare
``run_one`` calls mapped over a plain process pool (no journal, no progress,
no scheduling): that ratio is the most any driver can get on this machine.

Run: python benchmarks/campaign_throughput.py
"""

from __future__ import annotations

import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from crane_mj.campaign.definition import Campaign, LimitState, RecordRef
from crane_mj.campaign.execute import execute
from crane_mj.campaign.executors import LocalPool
from crane_mj.campaign.runner import run_one
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import sources

RECORDS = 4
LEVELS = (0.3, 0.6, 0.9)
DURATION_S = 4.0


def _campaign() -> Campaign:
    """The benchmark's campaign definition."""
    records = tuple(RecordRef(f"synthetic:{s}", sources.Source(synthetic=s))
                    for s in range(RECORDS))
    timestep = float(make_rig().model.opt.timestep)
    return Campaign(f"synthetic:{RECORDS}", records, "pga", LimitState("strain", 800.0),
                    "stripes", LEVELS, None, "nonlinear", "vertical", DURATION_S, timestep)


def measure(workers: int) -> tuple[float, float, dict]:
    """(simulated s per wall s, pool start-up [s], rows) for ``workers`` processes."""
    campaign = _campaign()
    start = time.perf_counter()
    pool = LocalPool(workers)
    warm = [pool.submit(campaign.spec(campaign.records[0], 0.1)) for _ in range(2 * workers)]
    for fut in warm:
        fut.result()
    startup = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        rows = execute(campaign, Path(tmp) / "out", lambda: pool, stream=open(os.devnull, "w"))
        wall = time.perf_counter() - start
    simulated = sum(r["duration_s"] for r in rows.values())
    return simulated / wall, startup, rows


def machine_limit(workers: int) -> float:
    """Simulated s per wall s of the same runs as bare ``run_one`` calls.

    Mapped over a plain pool of ``workers`` processes, warmed before the clock starts.
    """
    campaign = _campaign()
    specs = [campaign.spec(r, level) for r in campaign.records for level in LEVELS]
    with ProcessPoolExecutor(workers, mp_context=get_context("forkserver")) as pool:
        list(pool.map(run_one, specs[:workers]))
        start = time.perf_counter()
        rows = list(pool.map(run_one, specs))
        wall = time.perf_counter() - start
    return sum(r["duration_s"] for r in rows) / wall


def main() -> None:
    """Measure with 1 and 2 workers, then the bare runs; print the rates and ratios."""
    print(f"{RECORDS} synthetics x {len(LEVELS)} levels = {RECORDS * len(LEVELS)} runs of "
          f"{DURATION_S:g} s; {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    rates = {}
    results = {}
    for workers in (1, 2):
        rate, startup, rows = measure(workers)
        rates[workers], results[workers] = rate, rows
        print(f"{workers} worker(s): {rate:6.2f} simulated s per wall s "
              f"(pool start-up {startup:.2f} s, not counted)")
    same = all({k: v for k, v in results[1][key].items() if k != "wall_time_s"}
               == {k: v for k, v in results[2][key].items() if k != "wall_time_s"}
               for key in results[1])
    print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (target >= 1.8x); "
          f"same rows: {same}; load average after {os.getloadavg()[0]:.2f}")
    bare = {workers: machine_limit(workers) for workers in (1, 2)}
    print(f"the machine's limit, bare runs on a plain pool: {bare[1]:.2f} and {bare[2]:.2f} "
          f"simulated s per wall s, {bare[2] / bare[1]:.2f}x; the campaign reaches "
          f"{rates[2] / bare[2]:.0%} of it with 2 workers")


if __name__ == "__main__":
    main()
