"""The weight at the extremes: the 44 FEMA P695 far-field records at 2 g and 4 g.

For each record, design PGA (2 g, 4 g) and component (vertical, both), the
nonlinear rig is shaken over the record's full length and the runs in which
the weight strikes something are counted, with their impacts, the guard's
failures and the largest taut swing. ``--without-impacts`` runs the rig as it
was before the weight's contacts existed: the weight's pairs are listed but
never active and the guard is off, and a run counts when the weight reaches
the trolley (``gap_weight_trolley`` <= 0; it then passes through).

Run: python benchmarks/extremes_fema.py [--without-impacts] [--workers N]
"""

from __future__ import annotations

import argparse
import time
from multiprocessing import get_context
from typing import Any

import numpy as np

from crane_mj.common import runs
from crane_mj.common.errors import CraneError
from crane_mj.rig import params as P
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation, response, sources

LEVELS_G = (2.0, 4.0)
COMPONENTS = ("vertical", "both")
RECORDS = 44
WEIGHT_PAIRS = ("weight_hanger", "weight_trolley_frame", "weight_foundation")


def one(job: tuple[int, float, str, bool]) -> dict[str, Any]:
    """Shake record ``index`` at ``level_g`` in ``component``; what the weight did."""
    index, level_g, component, without = job
    rig = make_rig(variant="nonlinear")
    loaded = sources.load_motion(sources.Source(fema=str(index)), P.TIMESTEP_S)
    base = excitation.base_motion(loaded.motion, component, loaded.duration_s, P.TIMESTEP_S,
                                  level_g, loaded.vertical_ratio, loaded.baseline)
    row: dict[str, Any] = {"index": index, "level_g": level_g, "component": component}
    if without:
        for pair in WEIGHT_PAIRS:  # listed, never active: the rig before the contacts
            rig.model.pair_margin[rig.model.pair(pair).id] = -1e10
            rig.model.pair_gap[rig.model.pair(pair).id] = 1e10
        rig.reset_hanging()
        ground = base.acceleration_m_s2()
        run = runs.run(rig, base.duration_s, 1.0 / base.dt_s, ground, guard=False)
        row["struck"] = bool(np.min(run.gaps["gap_weight_trolley"]) <= 0.0)
        return row
    try:
        doc = response.summary(rig, response.shake(rig, base))
    except CraneError as exc:
        row.update(failed=str(exc), struck=True)
        return row
    row.update(struck=doc["weight_impact_count"] > 0, impacts=doc["weight_impact_count"],
               peak_n=doc["peak_weight_impact_n"], swing=doc["max_taut_swing_deg"],
               clearance_mm=doc["min_weight_clearance_mm"], uplift_count=doc["uplift_count"])
    return row


def main() -> None:
    """Print, per level and component, how many runs the weight struck something in."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--without-impacts", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    jobs = [(i, lv, c, args.without_impacts) for lv in LEVELS_G for c in COMPONENTS
            for i in range(RECORDS)]
    start = time.perf_counter()
    with get_context("spawn").Pool(args.workers) as pool:
        rows = pool.map(one, jobs, chunksize=1)
    what = "reach the trolley" if args.without_impacts else "strike the hanger, frame or foundation"
    for lv in LEVELS_G:
        for c in COMPONENTS:
            sel = [r for r in rows if r["level_g"] == lv and r["component"] == c]
            line = (f"{lv:g} g {c:8s}: the weight and trolley {what} in "
                    f"{sum(r['struck'] for r in sel)} of {len(sel)} runs")
            if not args.without_impacts:
                ok = [r for r in sel if "failed" not in r]
                failed = len(sel) - len(ok)
                impacts = [r["impacts"] for r in ok]
                line += (f"; impacts per run median {np.median(impacts):.0f}, max {max(impacts)}; "
                         f"peak force median {np.median([r['peak_n'] for r in ok]):.0f} N, max "
                         f"{max(r['peak_n'] for r in ok):.0f} N; deepest "
                         f"{min(r['clearance_mm'] for r in ok):.2f} mm; taut swing over 90 deg "
                         f"in {sum(r['swing'] > 90 for r in ok)}; guard failures {failed}")
            print(line)
    for r in rows:
        if "failed" in r:
            print(f"  failed: record {r['index']} at {r['level_g']:g} g {r['component']}: "
                  f"{r['failed']}")
    print(f"wall {time.perf_counter() - start:.0f} s with {args.workers} workers")


if __name__ == "__main__":
    main()
