"""``crane-mj shake``: a shake-table test of the rig from its hanging equilibrium."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from crane_mj.cli import argtypes, rigoption
from crane_mj.common import memory, outputs, recording
from crane_mj.rig import params as P
from crane_mj.rig import variants
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation, response, shake_outputs, sources
from crane_mj.seismic.motion import SNIP_INTENSITY_PGA_G, VERTICAL_TO_HORIZONTAL


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj shake``."""
    p = sub.add_parser(
        "shake", help="shake-table test: move the rig's base with a ground motion",
        description="Shake the rig from its hanging equilibrium with a ground acceleration "
        "record, a FEMA P695 component, a Kanai-Tajimi synthetic or a sine.",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--record", type=Path, metavar="PATH",
                     help="PEER NGA .AT2 or two-column CSV record")
    src.add_argument("--fema", metavar="NAME_OR_INDEX",
                     help="FEMA P695 component (far-field index 0-43, or a far- or near-field "
                     "name such as NORTHR/MUL009); needs crane_mj[records]")
    src.add_argument("--synthetic", type=argtypes.non_negative_int, metavar="SEED",
                     help="Kanai-Tajimi synthetic with this seed")
    src.add_argument("--sine", type=argtypes.positive, metavar="HZ",
                     help="sine of this frequency [Hz]")
    scale = p.add_mutually_exclusive_group()
    scale.add_argument("--pga", type=argtypes.positive, metavar="G",
                       help="scale to this peak ground acceleration [g] (records driving the "
                       f"vertical get {VERTICAL_TO_HORIZONTAL:g} of it); default: records "
                       f"as recorded, sine and synthetic {sources.DEFAULT_GENERATED_PGA_G:g} g")
    scale.add_argument("--intensity", type=argtypes.positive_int,
                       choices=sorted(SNIP_INTENSITY_PGA_G),
                       help="SNiP II-7-81* intensity: PGA " + ", ".join(
                           f"{i}: {g:g} g" for i, g in sorted(SNIP_INTENSITY_PGA_G.items())))
    p.add_argument("--component", choices=excitation.COMPONENTS, default="vertical",
                   help="direction(s) the base moves in (default vertical)")
    rigoption.add(p)
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear",
                   help="model variant (default nonlinear)")
    p.add_argument("--duration", type=argtypes.positive, default=None, metavar="S",
                   help=f"simulated seconds (default: the motion's length + "
                   f"{sources.FREE_VIBRATION_S:g} s of free vibration); a sine or synthetic "
                   f"lasts --duration, else {sources.SINE_DURATION_S:g} s or "
                   f"{sources.SYNTHETIC_DURATION_S:g} s")
    p.add_argument("--rrd", type=Path, default=None, metavar="PATH",
                   help="write a rerun recording")
    p.add_argument("--rrd-rate", type=argtypes.positive, default=recording.CHANNEL_RATE_HZ,
                   metavar="HZ", help="sample rate of the recording's channels, a divisor of the "
                   f"step rate (default {recording.CHANNEL_RATE_HZ:g}; {P.SAMPLE_RATE_HZ:g}: every "
                   f"step); its 3D scene is at {recording.SCENE_RATE_HZ:g} Hz")
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="write the JSON summary")
    p.add_argument("--plot", type=Path, default=None, metavar="PATH",
                   help="write a figure (.png, .pdf, .svg)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Shake the rig as ``args`` say; write the outputs asked for and print the summary."""
    files = outputs.Outputs({"--rrd": (args.rrd, (".rrd",)), "--json": (args.json, (".json",)),
                             "--plot": (args.plot, outputs.FIGURE_SUFFIXES)})
    rig = rigoption.loaded(args)
    the_rig = make_rig(rigoption.scene(args, rig), variant=args.variant)
    dt = float(the_rig.model.opt.timestep)
    recording.channel_every(dt, args.rrd_rate)
    if args.duration is not None:
        memory.check_fits(args.duration / dt, excitation.BYTES_PER_STEP,
                          f"--duration {args.duration:g} s")
    source = sources.Source(args.record, args.fema, args.synthetic, args.sine)
    loaded = sources.load_motion(source, dt, args.duration)
    pga = args.pga if args.intensity is None else SNIP_INTENSITY_PGA_G[args.intensity]
    base = excitation.base_motion(loaded.motion, args.component, loaded.duration_s, dt,
                                  loaded.pga_g if pga is None else pga, loaded.vertical_ratio,
                                  loaded.baseline)
    result = response.shake(the_rig, base)
    doc = response.summary(the_rig, result)
    doc["rig"] = rigoption.document(the_rig.params, rig)
    with files:
        if args.rrd is not None:
            shake_outputs.write_recording(the_rig, result, files.staged("--rrd"), args.rrd_rate)
        if args.plot is not None:
            shake_outputs.plot(result, files.staged("--plot"))
        if args.json is not None:
            outputs.write_json(files.staged("--json"), doc)
        files.publish()
    _print(doc, args)


def _print(d: dict[str, Any], args: argparse.Namespace) -> None:
    """Print the summary ``d`` in a few lines, and the files written."""
    print(f"shake {d['record']} ({d['component']}, PGA {d['pga_g']:.3f} g), variant "
          f"{d['variant']}: {d['duration_s']:.2f} s simulated in {d['wall_time_s']:.2f} s")
    print(f"  bridge {d['peak_bridge_mm']:.1f} mm from unloaded ({d['peak_bridge_dynamic_mm']:.2f} "
          f"mm dynamic), strain {d['peak_strain_ue']:.0f} ue, trolley acc "
          f"{d['peak_trolley_acc_m_s2']:.2f} m/s2, weight acc {d['peak_weight_acc_m_s2']:.2f} m/s2")
    print(f"  uplift {d['uplift_count']}x, {d['uplift_total_s']:.3f} s, max "
          f"{d['max_uplift_mm']:.2f} mm; cord slack {d['slack_count']}x, peak "
          f"{d['peak_cord_tension_n']:.1f} N")
    print(f"  weight: taut swing {d['max_taut_swing_deg']:.2f} deg, rise "
          f"{d['max_weight_rise_mm']:.1f} mm, closest to the trolley "
          f"{d['min_weight_clearance_mm']:.1f} mm, impacts {d['weight_impact_count']}x "
          f"(peak {d['peak_weight_impact_n']:.0f} N)")
    if d.get("rsa_peak_bridge_mm") is not None:
        print(f"  response spectrum (CQC) {d['rsa_peak_bridge_mm']:.2f} mm vs time history "
              f"{d['peak_bridge_dynamic_mm']:.2f} mm")
    for path in (args.json, args.plot, args.rrd):
        if path is not None:
            print(f"  wrote {path}")
