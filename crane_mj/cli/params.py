"""``crane-mj params``: every parameter of the rig with its unit and source."""

from __future__ import annotations

import argparse
import json

from crane_mj.rig import registry


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj params``."""
    p = sub.add_parser("params", help="every parameter of the rig with its unit and source")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Print the registry, as a table or as JSON."""
    rows = registry.registry()
    if args.json:
        print(json.dumps({r.key: {"value": r.value, "unit": r.unit, "source": r.source,
                                  "note": r.note} for r in rows}, indent=2))
        return
    for r in rows:
        print(f"{r.key:32s} {r.value:<14.6g} {r.unit:8s} {r.source:11s} {r.note}")
