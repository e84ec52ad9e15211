"""The ``crane-mj`` command line.

Bad input (an unknown option value, a non-positive duration or rate, a
missing or malformed model, an unwritable output) prints one line,
``crane-mj: error: ...``, and exits with code 2, before anything is written.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from crane_mj import argtypes, metrics, mjcf, outputs, variants
from crane_mj import params as P
from crane_mj.errors import CraneError

DEFAULT_DROP_RRD = Path("recordings") / "drop.rrd"


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"crane-mj: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _add_drop(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("drop", help="hook-release test: release the held rig, record the channels")
    p.add_argument("--model", type=Path, default=mjcf.MODEL_PATH, help="MJCF file of the rig")
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear")
    p.add_argument("--duration", type=argtypes.positive, default=3.0, help="simulated seconds")
    p.add_argument("--rate", type=argtypes.positive, default=P.SAMPLE_RATE_HZ,
                   help="sample rate of the outputs, Hz (the criteria use every step)")
    p.add_argument("--rrd", type=Path, default=None,
                   help=f"recording file (default {DEFAULT_DROP_RRD})")
    p.add_argument("--csv", type=Path, default=None, help="write the channels as CSV")
    p.add_argument("--json", type=Path, default=None, help="write a JSON summary")
    p.add_argument("--spawn", action="store_true", help="stream live to a rerun viewer")
    p.set_defaults(func=_drop)


def _drop(args: argparse.Namespace) -> None:
    from crane_mj import recording, rig, simulate

    rrd = args.rrd
    if rrd is None:
        DEFAULT_DROP_RRD.parent.mkdir(parents=True, exist_ok=True)
        rrd = DEFAULT_DROP_RRD
    for path, what in ((rrd, "recording"), (args.csv, "CSV"), (args.json, "JSON")):
        outputs.check_writable(path, what)
    the_rig = rig.make_rig(args.model, args.variant)
    step_rate = 1.0 / the_rig.model.opt.timestep
    every = simulate.steps_per_sample(the_rig.model.opt.timestep, args.rate)
    full = simulate.drop(the_rig, args.duration, step_rate)
    criteria = metrics.criteria(full.time, full.bridge, full.trolley_acc, full.weight_acc,
                                full.bounce > 0)
    run = full.every(every)
    columns = run.columns()
    summary = {
        "variant": args.variant,
        "sim_time_s": float(run.time[-1]),
        "wall_time_s": run.wall_time_s,
        "steps": run.steps,
        "timestep_s": run.timestep_s,
        "channels": list(columns),
        "peaks": {n: float(np.max(np.abs(v))) for n, v in columns.items() if n != "time_s"},
    }
    off = full.bounce > 0
    summary["bounce_s"] = float(off.sum() / step_rate)
    summary["first_liftoff_s"] = float(full.time[np.argmax(off)]) if off.any() else float("nan")
    summary["metrics"] = criteria
    recording.record(the_rig, run, rrd, spawn=args.spawn)
    if args.csv:
        outputs.write_csv(args.csv, columns)
    if args.json:
        outputs.write_json(args.json, summary)
    _print_drop(summary, rrd)


def _print_drop(summary: dict, rrd: Path) -> None:
    s = summary
    rtf = s["sim_time_s"] / s["wall_time_s"]
    peaks = s["peaks"]
    print(f"drop test, variant {s['variant']}: {s['sim_time_s']:.3f} s simulated in "
          f"{s['wall_time_s']:.3f} s ({rtf:.0f}x real time, {s['steps']} steps of "
          f"{s['timestep_s'] * 1e3:g} ms)")
    print(f"  peaks of the raw channels: bridge {peaks['bridge_mm']:.1f} mm, strain "
          f"{peaks['strain_gauge_1_ue']:.0f} ue, trolley acc {peaks['trolley_acc_m_s2']:.1f} m/s2, "
          f"weight acc "
          f"{peaks['weight_acc_m_s2']:.1f} m/s2, cord {peaks['cord_tension_n']:.1f} N, "
          f"contact {peaks['contact_force_n']:.1f} N")
    print(f"  bounce: trolley off the bridge for {s['bounce_s']:.3f} s in all; first lift-off "
          f"at {s['first_liftoff_s']:.3f} s")
    m = s["metrics"]
    print(f"  criteria: bridge first wave {m['bridge_displacement_amplitude_mm']:.1f} mm, "
          f"trolley acc {m['trolley_acceleration_amplitude_m_s2']:.2f} m/s2, weight acc "
          f"{m['weight_acceleration_amplitude_m_s2']:.2f} m/s2, bounce "
          f"{m['bounce_duration_s']:.4f} s (experiment "
          + ", ".join(f"{v:g}" for v in P.PUBLISHED_EXPERIMENT.values()) + ")")
    print(f"  recording: {rrd}")


def _add_params(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("params", help="every parameter of the rig with its unit and source")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_params)


def _params(args: argparse.Namespace) -> None:
    rows = P.registry()
    if args.json:
        print(json.dumps({r.key: {"value": r.value, "unit": r.unit, "source": r.source,
                                  "note": r.note} for r in rows}, indent=2))
        return
    for r in rows:
        print(f"{r.key:32s} {r.value:<14.6g} {r.unit:8s} {r.source:11s} {r.note}")


def _commands() -> list:
    from crane_mj import campaign, shake, table

    return [_add_drop, _add_params, shake.add_parser, table.add_parser, campaign.add_parser]


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``crane-mj``."""
    parser = _Parser(prog="crane-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for add in _commands():
        add(sub)
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except CraneError as exc:
        print(f"crane-mj: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
