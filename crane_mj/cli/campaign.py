"""``crane-mj campaign``: IDA or multiple stripes over a record suite, and the fragility.

Writes the fragility with its bootstrap intervals, the IDA curves or stripes,
and (``--rrd-dir``) each record's run at its capacity as a recording.
Exit codes: 0 done, 2 bad input, 3 every run failed, 130 interrupted (``docs/campaign.md``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from crane_mj.campaign import (
    bootstrap,
    curves,
    definition,
    executors,
    outdir,
    preflight,
    recordings,
)
from crane_mj.campaign.execute import execute
from crane_mj.campaign.results import Analysis, write_results
from crane_mj.cli import argtypes, rigoption
from crane_mj.common.errors import CraneError, SimulationError
from crane_mj.rig import variants
from crane_mj.rig.compiled import make_rig
from crane_mj.rig.rigparams import PAPER
from crane_mj.seismic import excitation, huntfill


def workers_count(text: str) -> int:
    """``--workers``: a positive integer, or 0 for one per core."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: '{text}'") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer (1, 2, ...) or 0 for one "
                                         f"per core, got {text}")
    return value


def out_dir(text: str) -> Path:
    """``--out``: a directory's path, not empty (an empty one would be the working directory)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must name a directory, got '{text}'")
    return Path(text)


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj campaign``."""
    hp = huntfill.HuntParams()
    p = sub.add_parser(
        "campaign", help="IDA or multiple-stripe campaign over a record suite, and its fragility",
        description="Shake every record of a suite at many intensities (in parallel, resumable) "
        "and fit a lognormal fragility curve for a limit state. See docs/campaign.md.",
    )
    p.add_argument("--suite", required=True, help="fema-farfield (44 components) or synthetic:N")
    p.add_argument("--im", required=True, choices=definition.IMS,
                   help="intensity measure (both in g)")
    p.add_argument("--limit-state", required=True, metavar="LS",
                   help="uplift:MM (trolley lifts off >= MM mm), slack (the cord slackens), "
                   "strain:UE (peak strain >= UE microstrain), impact (the weight strikes the "
                   "hanger or the foundation), impact:N (with a contact force >= N newtons)")
    p.add_argument("--method", choices=definition.METHODS, default="ida",
                   help="ida (hunt-and-fill, default) or stripes")
    p.add_argument("--levels", type=argtypes.positive_list, nargs="+", action=argtypes.Flatten,
                   metavar="G", help="stripes: increasing intensities [g], e.g. 0.2 0.4 or "
                   "0.2,0.4")
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear")
    rigoption.add(p, model=False)
    p.add_argument("--component", choices=excitation.COMPONENTS, default="vertical")
    p.add_argument("--duration", type=argtypes.positive, default=None, metavar="S",
                   help="simulated seconds per run (records cut, synthetics this long); default "
                   "as crane-mj shake")
    p.add_argument("--im-start", type=argtypes.positive, metavar="G", default=hp.start,
                   help=f"IDA: first intensity [g] (default {hp.start:g})")
    p.add_argument("--im-step", type=argtypes.positive, metavar="G", default=hp.step,
                   help=f"IDA: first increment [g] (default {hp.step:g})")
    p.add_argument("--im-growth", type=argtypes.non_negative, metavar="G", default=hp.growth,
                   help=f"IDA: each increment this much larger [g] (default {hp.growth:g})")
    p.add_argument("--resolution", type=argtypes.positive, metavar="G", default=hp.resolution,
                   help=f"IDA: capacity resolution [g] (default {hp.resolution:g})")
    p.add_argument("--im-max", type=argtypes.positive, metavar="G", default=hp.maximum,
                   help=f"IDA: highest intensity tried [g] (default {hp.maximum:g})")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=workers_count, default=None, metavar="N",
                       help="local worker processes (default or 0: one per core)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask distributed scheduler, e.g. tcp://HOST:8786")
    p.add_argument("--out", type=out_dir, required=True, metavar="DIR",
                   help="campaign directory (one campaign at a time uses it)")
    p.add_argument("--edp", choices=tuple(curves.EDPS), default=None,
                   help="demand parameter of the IDA curves or stripes (default: the limit "
                   "state's own quantity; bridge: peak bridge displacement)")
    p.add_argument("--bootstrap", type=argtypes.non_negative_int, default=bootstrap.RESAMPLES,
                   metavar="N", help=f"bootstrap resamples of the records for the fragility's "
                   f"intervals (default {bootstrap.RESAMPLES}; 0: none)")
    p.add_argument("--bootstrap-seed", type=argtypes.non_negative_int, default=bootstrap.SEED,
                   metavar="S", help=f"seed of the bootstrap (default {bootstrap.SEED})")
    p.add_argument("--rrd-dir", type=out_dir, default=None, metavar="DIR",
                   help="write each record's run at its capacity (the first to reach the limit "
                   "state) as DIR/<record>.rrd, shaken again after the campaign")
    p.set_defaults(func=run)


def campaign_from_args(args: argparse.Namespace) -> definition.Campaign:
    """Validate the arguments into a campaign definition (CraneError on bad input)."""
    limit = definition.parse_limit_state(args.limit_state)
    records = definition.parse_suite(args.suite)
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
        hunt = huntfill.HuntParams(args.im_start, args.im_step, args.im_growth,
                                    args.resolution, args.im_max)
        definition.check_hunt(hunt)
    rig = rigoption.loaded(args)
    params = PAPER if rig is None else rig.params
    timestep = float(make_rig(rigoption.scene(args, rig), args.variant).model.opt.timestep)
    return definition.Campaign(args.suite.strip(), tuple(records), args.im, limit, args.method,
                               levels, hunt, args.variant, args.component, args.duration,
                               timestep, params)


def run(args: argparse.Namespace) -> None:
    """Run or resume the campaign, write its results and print the fit.

    Everything is checked before the first run: the definition, the out
    directory, the memory and every record. Exit 130 on Ctrl-C; a
    SimulationError (exit 3) after the results are written when every run failed.
    """
    campaign = campaign_from_args(args)
    if args.bootstrap > bootstrap.MAX_RESAMPLES:
        raise CraneError(f"--bootstrap {args.bootstrap}: at most {bootstrap.MAX_RESAMPLES} "
                         "resamples allowed (0: none)")
    if args.rrd_dir is not None:
        recordings.check_dir(args.rrd_dir)
    analysis = Analysis(args.edp, args.bootstrap, args.bootstrap_seed)
    make_executor = executors.factory(args.workers, args.scheduler)
    at_once = executors.local_workers(args.workers) if args.scheduler is None else 1
    outdir.check_out(args.out, campaign.manifest())
    preflight.check(campaign, at_once)
    try:
        with outdir.locked(args.out):
            rows = list(execute(campaign, args.out, make_executor).values())
            doc = write_results(campaign, rows, args.out, analysis)
        print_table(doc)
        shape = (outdir.STRIPES_JSON, outdir.STRIPES_PNG) if campaign.method == "stripes" \
            else (outdir.IDA_JSON, outdir.IDA_PNG)
        for name in (outdir.RESULTS, outdir.FRAGILITY_JSON, outdir.FRAGILITY_PNG, *shape):
            print(f"  wrote {args.out / name}")
        if args.rrd_dir is not None:
            workers = executors.local_workers(args.workers if args.scheduler is None else None)
            for line in recordings.write(campaign, rows, args.rrd_dir, workers):
                print(f"  {line}")
    except KeyboardInterrupt:
        print(f"\ncrane-mj: interrupted; finished runs are in {args.out / outdir.JOURNAL}: rerun "
              "the same command to resume", file=sys.stderr)
        raise SystemExit(130) from None
    if doc["runs"] and doc["failed_runs"] == doc["runs"]:
        runs = f"{doc['runs']} run" + ("s" if doc["runs"] > 1 else "")
        raise SimulationError(f"every run of the campaign failed ({runs}); their errors are "
                              f"in {args.out / outdir.RESULTS}")


def print_table(doc: dict[str, Any]) -> None:
    """The fragility fit of ``doc`` as a short table (or why there is none)."""
    print(f"fragility of {doc['limit_state_description']} ({doc['method']}, {doc['runs']} runs, "
          f"{doc['failed_runs']} failed, {doc['suite']}, {doc['component']}, "
          f"variant {doc['variant']})")
    if doc["failed_runs"]:
        counted = ("left out of the counts" if doc["method"] == "stripes"
                   else "counted as reaching the limit state")
        print(f"  failed runs: {counted}; their errors are in results.csv")
    fit = doc["fit"]
    if fit is None:
        print(f"  {doc['note']}")
        return
    print(f"  {'im':8s} {'theta [g]':>10s} {'beta':>8s} {'n':>5s} {'censored':>9s}  method")
    print(f"  {doc['im']:8s} {fit['theta_g']:10.4g} {fit['beta']:8.4g} {fit['n']:5d} "
          f"{fit['censored']:9d}  {fit['method']}" + ("  (beta not identified: separated "
                                                      "stripes or a search bound)"
                                                      if fit["at_bound"] else ""))
    boot = doc["bootstrap"]
    if boot is None:
        return
    if boot["theta_g"] is None:
        print(f"  bootstrap: none of {boot['resamples']} resamples has a fit")
        return
    (t0, t1), beta = boot["theta_g"], boot["beta"]
    beta_text = f"[{beta[0]:.4g}, {beta[1]:.4g}]" if beta else "none (not identified)"
    print(f"  {boot['confidence']:.0%} bootstrap intervals: theta [{t0:.4g}, {t1:.4g}] g, beta "
          f"{beta_text} ({boot['resamples']} resamples of the records, seed {boot['seed']}; "
          f"{boot['no_fit']} without a fit, {boot['at_bound']} with beta not identified)")
