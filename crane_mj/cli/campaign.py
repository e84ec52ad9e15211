"""``crane-mj campaign``: IDA or multiple stripes over a record suite, and the fragility."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from crane_mj.campaign import core as C
from crane_mj.cli import argtypes
from crane_mj.common.errors import CraneError
from crane_mj.rig import variants
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import fragility, shake


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj campaign``."""
    hp = fragility.HuntParams()
    p = sub.add_parser(
        "campaign", help="IDA or multiple-stripe campaign over a record suite, and its fragility",
        description="Shake every record of a suite at many intensities (in parallel, resumable) "
        "and fit a lognormal fragility curve for a limit state.",
    )
    p.add_argument("--suite", required=True, help="fema-farfield (44 components) or synthetic:N")
    p.add_argument("--im", required=True, help="intensity measure: pga or sa-t1 (both in g)")
    p.add_argument("--limit-state", required=True,
                   help="uplift:MM (trolley lifts off >= MM mm), slack, strain:UE (microstrain)")
    p.add_argument("--method", default="ida", help="ida (hunt-and-fill, default) or stripes")
    p.add_argument("--levels", type=argtypes.positive, nargs="+", metavar="G",
                   help="stripes: increasing intensities [g]")
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear")
    p.add_argument("--component", choices=shake.COMPONENTS, default="vertical")
    p.add_argument("--duration", type=argtypes.positive, default=None,
                   help="simulated seconds per run (records cut, synthetics this long); default "
                   "as crane-mj shake")
    p.add_argument("--im-start", type=argtypes.positive, default=hp.start,
                   help=f"IDA: first intensity [g] (default {hp.start:g})")
    p.add_argument("--im-step", type=argtypes.positive, default=hp.step,
                   help=f"IDA: first increment [g] (default {hp.step:g})")
    p.add_argument("--im-growth", type=float, default=hp.growth,
                   help=f"IDA: each increment this much larger [g] (default {hp.growth:g})")
    p.add_argument("--resolution", type=argtypes.positive, default=hp.resolution,
                   help=f"IDA: capacity resolution [g] (default {hp.resolution:g})")
    p.add_argument("--im-max", type=argtypes.positive, default=hp.maximum,
                   help=f"IDA: highest intensity tried [g] (default {hp.maximum:g})")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                     help="local worker processes (default: the number of cores)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="Dask distributed scheduler, e.g. tcp://HOST:8786")
    p.add_argument("--out", type=Path, required=True, help="campaign directory")
    p.set_defaults(func=run)


def campaign_from_args(args: argparse.Namespace) -> C.Campaign:
    """Validate the arguments into a :class:`Campaign` (CraneError on bad input)."""
    if args.im not in C.IMS:
        raise CraneError(f"unknown intensity measure {args.im!r}; allowed: {', '.join(C.IMS)}")
    if args.method not in C.METHODS:
        raise CraneError(f"unknown method {args.method!r}; allowed: {', '.join(C.METHODS)}")
    limit = C.parse_limit_state(args.limit_state)
    records = C.parse_suite(args.suite)
    levels = hunt = None
    if args.method == "stripes":
        if not args.levels:
            raise CraneError("--method stripes needs --levels")
        if any(b <= a for a, b in zip(args.levels, args.levels[1:], strict=False)):
            raise CraneError(f"--levels must be strictly increasing, got "
                             f"{' '.join(f'{x:g}' for x in args.levels)}")
        levels = tuple(float(x) for x in args.levels)
    else:
        if args.levels:
            raise CraneError("--levels is for --method stripes; IDA uses --im-start, --im-step, "
                             "--im-growth, --resolution, --im-max")
        hunt = fragility.HuntParams(args.im_start, args.im_step, args.im_growth,
                                    args.resolution, args.im_max)
        try:
            hunt.check()
        except ValueError as exc:
            raise CraneError(str(exc)) from None
    if args.workers is not None and args.workers < 1:
        raise CraneError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None and "://" not in args.scheduler:
        raise CraneError(f"bad scheduler address {args.scheduler!r}; expected e.g. "
                         "tcp://HOST:8786")
    timestep = float(make_rig(variant=args.variant).model.opt.timestep)
    return C.Campaign(args.suite.strip(), tuple(records), args.im, limit, args.method, levels,
                    hunt, args.variant, args.component, args.duration, timestep)


def executor_factory(args: argparse.Namespace) -> Callable[[], C._Executor]:
    if args.scheduler is not None:
        return lambda: C._Dask(args.scheduler)
    return lambda: C._Pool(args.workers or os.cpu_count() or 1)


def run(args: argparse.Namespace) -> None:
    campaign = campaign_from_args(args)
    try:
        rows = C.execute(campaign, args.out, executor_factory(args))
    except KeyboardInterrupt:
        print(f"\ncrane-mj: interrupted; finished runs are in {args.out / C.JOURNAL}: rerun the "
              "same command to resume", file=sys.stderr)
        raise SystemExit(130) from None
    doc = C.write_results(campaign, list(rows.values()), args.out)
    print_table(doc)
    for name in (C.RESULTS, C.FRAGILITY_JSON, C.FRAGILITY_PNG):
        print(f"  wrote {args.out / name}")


def print_table(doc: dict[str, Any]) -> None:
    print(f"fragility of {doc['limit_state_description']} ({doc['method']}, {doc['runs']} runs, "
          f"{doc['suite']}, {doc['component']}, variant {doc['variant']})")
    fit = doc["fit"]
    if fit is None:
        print(f"  {doc['note']}")
        return
    print(f"  {'im':8s} {'theta [g]':>10s} {'beta':>8s} {'n':>5s} {'censored':>9s}  method")
    print(f"  {doc['im']:8s} {fit['theta_g']:10.4g} {fit['beta']:8.4g} {fit['n']:5d} "
          f"{fit['censored']:9d}  {fit['method']}" + ("  (beta at a search bound)"
                                                      if fit["at_bound"] else ""))
