"""``crane-mj drop``: the hook-release test, recorded to rerun, CSV and JSON."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from crane_mj.cli import argtypes, rigoption
from crane_mj.common import outputs, recording
from crane_mj.common.errors import CraneError
from crane_mj.paper import criteria
from crane_mj.paper.table import DURATION_S
from crane_mj.rig import mjcf_text, variants
from crane_mj.rig import params as P

DEFAULT_DROP_RRD = Path("recordings") / "drop.rrd"


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj drop``."""
    p = sub.add_parser("drop", help="hook-release test: release the held rig, record the channels")
    rigoption.add(p)
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear")
    p.add_argument("--duration", type=argtypes.positive, default=3.0, help="simulated seconds")
    p.add_argument("--rate", type=argtypes.positive, default=P.SAMPLE_RATE_HZ,
                   help="sample rate of the outputs, Hz (the criteria use every step)")
    p.add_argument("--rrd", type=Path, default=None,
                   help=f"recording file (default {DEFAULT_DROP_RRD})")
    p.add_argument("--rrd-rate", type=argtypes.positive, default=recording.CHANNEL_RATE_HZ,
                   metavar="HZ", help="sample rate of the recording's channels, a divisor of the "
                   f"step rate (default {recording.CHANNEL_RATE_HZ:g}; {P.SAMPLE_RATE_HZ:g}: every "
                   f"step); its 3D scene is at {recording.SCENE_RATE_HZ:g} Hz")
    p.add_argument("--csv", type=Path, default=None, help="write the channels as CSV")
    p.add_argument("--json", type=Path, default=None, help="write a JSON summary")
    p.add_argument("--spawn", action="store_true",
                   help="also stream to a new rerun viewer (needs a display)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Release the held rig, write the recording and the files asked for, print the summary."""
    from crane_mj.common import events, runs, stepping
    from crane_mj.rig import compiled

    rrd = DEFAULT_DROP_RRD if args.rrd is None else args.rrd
    files = outputs.Outputs({"--rrd": (rrd, (".rrd",)), "--csv": (args.csv, (".csv",)),
                             "--json": (args.json, (".json",))}, make_dir=DEFAULT_DROP_RRD.parent)
    viewer = recording.rerun_viewer() if args.spawn else None
    if args.duration < 1.0 / args.rate:
        raise CraneError(f"--duration {args.duration:g} s is shorter than one sample at --rate "
                         f"{args.rate:g} Hz ({1.0 / args.rate:g} s)")
    rig = rigoption.loaded(args)
    path = rigoption.scene(args, rig)
    the_rig = compiled.make_rig(path, args.variant)
    step_rate = 1.0 / the_rig.model.opt.timestep
    if step_rate < criteria.MIN_SAMPLE_RATE_HZ:
        raise CraneError(
            f"{args.rig or path}: timestep {1 / step_rate:g} s: the paper's criteria need samples "
            f"at {criteria.MIN_SAMPLE_RATE_HZ:g} Hz or faster (a timestep of at most "
            f"{1 / criteria.MIN_SAMPLE_RATE_HZ:g} s)")
    every = stepping.steps_per_sample(the_rig.model.opt.timestep, args.rate)
    recording.channel_every(the_rig.model.opt.timestep, args.rrd_rate)
    full = runs.drop(the_rig, args.duration, step_rate)
    four = criteria.criteria(full.time, full.bridge, full.trolley_acc, full.weight_acc,
                             full.bounce > 0) if args.duration >= DURATION_S else None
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
    summary["min_weight_clearance_mm"] = float(np.min(full.gaps["gap_weight_trolley"])) * 1e3
    summary["peak_weight_impact_n"] = float(np.max(full.weight_impact))
    summary["metrics"] = four
    summary["rig"] = rigoption.document(the_rig.params, rig)
    with files:
        recording.write_run(the_rig, full, files.staged("--rrd"), viewer,
                            events=events.of_run(full, release=True),
                            channel_rate_hz=args.rrd_rate)
        if args.csv:
            outputs.write_csv(files.staged("--csv"), columns)
        if args.json:
            outputs.write_json(files.staged("--json"), summary)
        files.publish()
    _print_drop(summary, rrd, mjcf_text.DISTANCE_CUTOFF_M * 1e3)


def _print_drop(summary: dict, rrd: Path, range_mm: float) -> None:
    """Print the summary; ``range_mm``: the gaps' range (a wider gap reads it)."""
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
    near = s["min_weight_clearance_mm"]
    near_text = f"more than {near:.0f}" if near >= range_mm else f"{near:.0f}"
    print(f"  weight: closest to the trolley {near_text} mm, "
          f"peak impact force {s['peak_weight_impact_n']:.0f} N")
    m = s["metrics"]
    if m is None:
        print(f"  criteria: not evaluated; they are defined on {DURATION_S:g} s of record "
              f"(--duration {DURATION_S:g} or more)")
    else:
        print(f"  criteria: bridge first wave {m['bridge_displacement_amplitude_mm']:.1f} mm, "
              f"trolley acc {m['trolley_acceleration_amplitude_m_s2']:.2f} m/s2, weight acc "
              f"{m['weight_acceleration_amplitude_m_s2']:.2f} m/s2, bounce "
              f"{m['bounce_duration_s']:.4f} s (experiment "
              + ", ".join(f"{v:g}" for v in P.PUBLISHED_EXPERIMENT.values()) + ")")
    print(f"  recording: {rrd}")
