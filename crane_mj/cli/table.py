"""``crane-mj table``: the paper's Table from the replica and the reference solver."""

from __future__ import annotations

import argparse
from pathlib import Path

from crane_mj.cli import argtypes, rigoption
from crane_mj.common import outputs
from crane_mj.paper import table as T


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj table``."""
    p = sub.add_parser(
        "table", help="the paper's Table: every variant on the replica and the reference",
        description="Run the four variants on the MuJoCo replica and on the reference "
        "solver, apply the four criteria, compare with the published values.",
    )
    p.add_argument("--json", type=Path, default=None, help="write the table as JSON")
    p.add_argument("--plot", type=Path, default=None,
                   help="write the time histories (.png, .pdf, .svg)")
    p.add_argument("--rrd", type=Path, default=None, metavar="PATH",
                   help="write a rerun recording: the variants side by side on both solvers, "
                   "their events and the published values")
    rigoption.add(p, model=False)
    p.add_argument("--workers", type=argtypes.positive_int, default=None,
                   help="worker processes (default: the number of cores)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Build the table, print it, write the JSON, the plot and the recording if asked."""
    files = outputs.Outputs({"--json": (args.json, (".json",)),
                             "--plot": (args.plot, outputs.FIGURE_SUFFIXES),
                             "--rrd": (args.rrd, (".rrd",))})
    table = T.build(workers=args.workers, rig=rigoption.loaded(args))
    with files:
        if args.plot is not None:
            T.plot(table, files.staged("--plot"))
        if args.json is not None:
            outputs.write_json(files.staged("--json"), table.document())
        if args.rrd is not None:
            from crane_mj.paper import table_recording

            table_recording.write(table, files.staged("--rrd"))
        files.publish()
    print(T.format_table(table))


