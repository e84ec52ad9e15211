"""``crane-mj params``: every parameter of the rig with its unit and source."""

from __future__ import annotations

import argparse
from pathlib import Path

from crane_mj.cli import rigoption
from crane_mj.common import outputs
from crane_mj.rig import registry, rigfile
from crane_mj.rig.rigparams import PAPER


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj params``."""
    p = sub.add_parser("params", help="every parameter of the rig with its unit and source",
                       description="Print every parameter of the rig (the paper's, or merged "
                       "with a rig file) with its unit and source: paper, identified, chosen "
                       "or file.")
    rigoption.add(p, model=False)
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write the parameters as JSON")
    p.add_argument("--toml", type=Path, default=None, metavar="PATH",
                   help="write the parameters as a rig file to start from (the paper's, or "
                   "those of --rig)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Print the registry as a table; write it as JSON and as a rig file if asked."""
    files = outputs.Outputs({"--json": (args.json, (".json",)),
                             "--toml": (args.toml, (".toml",))})
    rig = rigoption.loaded(args)
    params, keys = (PAPER, frozenset()) if rig is None else (rig.params, rig.keys)
    rows = registry.registry(params, keys)
    with files:
        if args.json is not None:
            outputs.write_json(files.staged("--json"), {
                r.key: {"value": r.value, "unit": r.unit, "source": r.source, "note": r.note}
                for r in rows})
        if args.toml is not None:
            files.staged("--toml").write_text(rigfile.to_toml(params))
        files.publish()
    if rig is not None:
        print(f"rig file {rig.path}: {len(keys)} of its values, the rest the paper rig's")
    for r in rows:
        print(f"{r.key:32s} {r.value:<14.6g} {r.unit:8s} {r.source:11s} {r.note}")
    for path in (args.json, args.toml):
        if path is not None:
            print(f"wrote {path}")
