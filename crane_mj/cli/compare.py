"""``crane-mj compare-methods``: response spectrum, linear and nonlinear time histories.

Exit codes: 0 done, 2 bad input, 3 every record's run failed, 130 interrupted
(``docs/compare-methods.md``).
"""

from __future__ import annotations

import argparse
import os
import shutil
import time
from pathlib import Path
from typing import Any

from crane_mj.campaign import definition, executors
from crane_mj.cli import argtypes
from crane_mj.cli.campaign import out_dir, workers_count
from crane_mj.common import memory, outputs, runs
from crane_mj.common.errors import CraneError, SimulationError
from crane_mj.rig import registry
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import compare, compare_outputs, excitation

FILES = ("compare.json", "compare.csv", "compare.png")
"""What ``--out DIR`` holds when the command is done."""


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj compare-methods``."""
    p = sub.add_parser(
        "compare-methods", help="response spectrum (CQC) vs linear vs nonlinear time histories "
        "over a record suite",
        description="For every record of a suite at one PGA: the CQC estimate of the linear "
        "model, the linear and the nonlinear time histories; ratios of their peaks to the "
        "nonlinear rig's and its uplifts and slacks. See docs/compare-methods.md.",
    )
    p.add_argument("--suite", required=True, help="fema-farfield (44 components) or synthetic:N")
    p.add_argument("--pga", type=argtypes.positive, required=True, metavar="G",
                   help="design PGA [g]; records driving the vertical get 0.9 of it, as in "
                   "crane-mj shake")
    p.add_argument("--component", choices=("vertical",), default="vertical",
                   help="vertical only: the lumped model behind the CQC estimate is vertical")
    p.add_argument("--duration", type=argtypes.positive, default=None, metavar="S",
                   help="simulated seconds per run (records cut, synthetics this long); "
                   "default as crane-mj shake")
    p.add_argument("--workers", type=workers_count, default=None, metavar="N",
                   help="worker processes (default or 0: one per core)")
    p.add_argument("--out", type=out_dir, default=None, metavar="DIR",
                   help="a new (or empty) directory for compare.json, compare.csv, compare.png")
    p.set_defaults(func=run)


def check_out(out: Path | None) -> None:
    """CraneError unless ``out`` can become the results' directory (new or empty)."""
    if out is None:
        return
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        what = "is not a directory" if not out.is_dir() else "is not empty"
        raise CraneError(f"{out}: --out {what}; give a new or empty directory")
    parent = out.resolve().parent
    if not parent.is_dir():
        raise CraneError(f"{out}: cannot write --out: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise CraneError(f"{out}: cannot write --out: permission denied in {parent}")


def preflight(records: list[definition.RecordRef], duration_s: float | None,
              workers: int) -> None:
    """Load every record and check that ``workers`` runs of the longest fit in memory."""
    model = make_rig(variant="nonlinear").model
    dt = float(model.opt.timestep)
    longest = max(compare.load(r.source, dt, duration_s).duration_s for r in records)
    per_step = runs.bytes_per_sample(model) + excitation.BYTES_PER_STEP
    memory.check_fits(longest / dt, workers * per_step,
                      f"runs of {longest:g} s, {workers} at once")


def publish(doc: dict[str, Any], out: Path) -> None:
    """Write the three files into a hidden directory beside ``out``, then rename it to ``out``.

    The staging directory ``.NAME.partial`` is this command's own (one left by
    an interrupted run is replaced); it is removed again if anything fails.
    """
    staging = out.resolve().parent / f".{out.name}.partial"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    try:
        outputs.write_json(staging / FILES[0], doc)
        compare_outputs.write_csv(staging / FILES[1], doc["records"])
        compare_outputs.plot(doc, staging / FILES[2])
        if out.is_dir():
            out.rmdir()
        os.rename(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def run(args: argparse.Namespace) -> None:
    """Run the comparison as ``args`` say; print the table, write ``--out``.

    Everything is checked before the first run (suite, directory, records,
    memory). Exit 3 (after writing) if every record's run failed its guard.
    """
    records = definition.parse_suite(args.suite)
    check_out(args.out)
    workers = min(executors.local_workers(args.workers), 2 * len(records))
    preflight(records, args.duration, workers)
    start = time.perf_counter()
    todo = compare.jobs(records, args.pga, args.component, args.duration)

    def progress(result: dict[str, Any], finished: int) -> None:
        note = "" if result["status"] == compare.OK else f" FAILED: {result['error']}"
        print(f"  [{finished}/{len(todo)}] {result['key']} {result['record']} "
              f"{result['variant']}{note}", flush=True)

    results = compare.execute(todo, workers, progress)
    table = compare.rows(results, [r.key for r in records])
    vertical = next(r["vertical_pga_g"] for r in table)
    doc = {"suite": args.suite.strip(), "pga_g": args.pga, "component": args.component,
           "vertical_pga_g": vertical, "duration_s": args.duration,
           "timestep_s": float(make_rig().model.opt.timestep), "rig": registry.document(),
           "summary": compare.summarise(table), "records": table,
           "wall_time_s": time.perf_counter() - start}
    if args.out is not None:
        publish(doc, args.out)
    for line in compare_outputs.table_lines(doc):
        print(line)
    if args.out is not None:
        print(f"  wrote {', '.join(str(args.out / name) for name in FILES)}")
    if doc["summary"]["failed"] == len(table):
        raise SimulationError(f"every record's run failed ({len(table)}); the errors are in "
                              "the table" + (f" and {args.out / FILES[1]}" if args.out else ""))
