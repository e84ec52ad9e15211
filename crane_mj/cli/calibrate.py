"""``crane-mj calibrate``: fit rig parameters to a rig's measurements (docs/calibration.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from crane_mj.cli import argtypes, rigoption
from crane_mj.common import outputs
from crane_mj.paper import calibration, measured
from crane_mj.paper.table import LABELS
from crane_mj.rig import rigfile, variants
from crane_mj.rig.rigparams import PAPER, specs

DEFAULT_OUT = Path("calibrated.toml")


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``crane-mj calibrate``."""
    p = sub.add_parser(
        "calibrate", help="fit rig parameters to measured criteria and a midspan history",
        description="Fit free rig parameters to a rig's measurements (the paper's criteria, a "
        "midspan history) by least squares on the reference solver corrected to the replica, "
        "verified on the replica; print the fit with its standard errors, correlations and "
        "residuals and write the fitted rig file. The paper's rig stays the default "
        "everywhere: a fitted file is used only when given as --rig.")
    p.add_argument("--measured", type=Path, required=True, metavar="FILE",
                   help="the measurements (TOML): any of the criteria "
                   f"{', '.join(LABELS)}, an [uncertainty] table, history = \"midspan.csv\" "
                   "(columns time_s, bridge_mm, as `crane-mj drop --csv` writes)")
    p.add_argument("--free", default=",".join(calibration.DEFAULT_FREE), metavar="NAMES",
                   help="comma-separated rig parameters to fit (default "
                   f"{','.join(calibration.DEFAULT_FREE)})")
    rigoption.add(p, model=False)
    p.add_argument("--variant", choices=variants.VARIANTS, default="nonlinear",
                   help="the model variant (default nonlinear, the rig's physical model)")
    p.add_argument("--out", type=Path, default=None, metavar="PATH",
                   help=f"the fitted rig file (default {DEFAULT_OUT} in the working directory)")
    p.add_argument("--json", type=Path, default=None, metavar="PATH",
                   help="also write the whole report as JSON")
    p.add_argument("--workers", type=argtypes.positive_int, default=None,
                   help="worker processes for the runs (default: the number of cores)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> None:
    """Check the inputs, calibrate, print the report, write the rig file and the JSON."""
    out = DEFAULT_OUT if args.out is None else args.out
    files = outputs.Outputs({"--out": (out, (".toml",)), "--json": (args.json, (".json",))})
    rig = rigoption.loaded(args)
    start = PAPER if rig is None else rig.params
    free = calibration.free_names(args.free)
    calibration.start_values(start, free)
    data = measured.load(args.measured)
    cal = calibration.calibrate(data, start, free, args.variant, args.workers)
    print(report(cal, rig))
    with files:
        files.staged("--out").write_text(header(cal, rig) + rigfile.to_toml(cal.fitted))
        if args.json is not None:
            doc = cal.document()
            doc["rig"] = None if rig is None else str(rig.path)
            outputs.write_json(files.staged("--json"), doc)
        files.publish()
    for path in (out, args.json):
        if path is not None:
            print(f"wrote {path}")


def _start(rig: rigfile.RigFile | None) -> str:
    return "the paper's rig" if rig is None else f"the rig file {rig.path}"


def header(cal: calibration.Calibration, rig: rigfile.RigFile | None) -> str:
    """The comment lines a fitted rig file opens with: what it was fitted to, and how."""
    fitted = ", ".join(f"{k} = {v['fitted']:.6g}"
                       + ("" if v["std_error"] is None else f" +- {v['std_error']:.2g}")
                       for k, v in cal.values.items())
    lines = [
        "# FITTED by `crane-mj calibrate` (docs/calibration.md): NOT the paper's rig, which",
        "# stays the default of every command; this file is used only when given as --rig.",
        f"# Fitted to the measurements in {cal.measured.path}",
        f"# ({', '.join(cal.measured.criteria) or 'no criteria'}"
        + ("" if cal.measured.history is None else f"; history {cal.measured.history.path}")
        + ").",
        f"# Free: {', '.join(cal.free)}; variant {cal.variant}; start: {_start(rig)}.",
        f"# Fitted: {fitted}.",
    ]
    if cal.held:
        lines.append(f"# Not identifiable, left at the start: {', '.join(cal.held)}.")
    lines.append(f"# Outer fits: {len(cal.iterations)}, "
                 + ("converged" if cal.converged else "not converged to 0.1 %")
                 + f"; this is {_which(cal.best)}, the least replica SSR "
                 f"({cal.residuals['replica_ssr']:.4g}).")
    return "\n".join(lines) + "\n#\n"


def _which(fit: int) -> str:
    return f"fit {fit}" if fit else "the start (no fit lowered the replica's SSR)"


def _value(x: float | None, unit: str) -> str:
    return "-" if x is None else f"{x:.5g} {'' if unit == '-' else unit}".rstrip()


def report(cal: calibration.Calibration, rig: rigfile.RigFile | None) -> str:
    """The calibration as text: values, correlations, residuals, what was not identifiable."""
    m = cal.measured
    hist = "" if m.history is None else f", history {m.history.path}"
    lines = [f"calibration of the {cal.variant} variant to {m.path} ({len(m.criteria)} "
             f"criteria{hist}); start: {_start(rig)}", "",
             f"  {'parameter':26s} {'start':>14s} {'fitted':>14s} {'std. error':>18s}"]
    unit = {k: s.unit for k, s in specs().items()}
    for key, v in cal.values.items():
        se = v["std_error"]
        pct = None if se is None else 100 * se / v["fitted"]
        rel = "" if pct is None else f" ({pct:.2g} %)" if pct < 10 else f" ({pct:.0f} %)"
        bound = "  at its bound" if v["at_bound"] else ""
        lines.append(f"  {key:26s} {_value(v['start'], unit[key]):>14s} "
                     f"{_value(v['fitted'], unit[key]):>14s} {_value(se, '') + rel:>18s}{bound}")
    lines.append(f"  standard errors: {cal.covariance}")
    names = list(cal.values)
    if len(names) > 1:
        lines += ["", "  correlations:" + "".join(f" {n[:12]:>12s}" for n in names)]
        for name, row in zip(names, cal.correlations, strict=True):
            lines.append(f"  {name[:13]:>13s}" + "".join(f" {c:12.3f}" for c in row))
    for a, b, r in cal.poorly_separable:
        lines.append(f"  poorly separable: {a} and {b} (correlation {r:+.3f})")
    for key, norm in cal.held.items():
        lines.append(f"  not identifiable by these measurements: {key} (the model does not "
                     f"change with it, Jacobian column {norm:.2g}); left at its start value")
    lines += ["", f"  {'criterion':31s} {'measured':>9s} {'sigma':>14s} {'ref. x c':>9s} "
              f"{'replica':>9s} {'residual':>9s}"]
    for key, r in cal.residuals["criteria"].items():
        sigma = f"{r['sigma']:.3g}" + ("" if r["sigma_stated"] else " (rel.)")
        pct = "-" if r["residual_percent"] is None else f"{r['residual_percent']:+.2f} %"
        lines.append(f"  {LABELS[key]:31s} {r['measured']:9.4g} {sigma:>14s} {r['model']:9.4g} "
                     f"{r['replica']:9.4g} {pct:>9s}")
    h = cal.residuals.get("history")
    if h is not None:
        lines.append(f"  midspan history, {h['samples']} samples (sigma {h['sigma_mm']:.3g} mm): "
                     f"RMS {h['model_rms_mm']:.3g} mm (ref. x c), replica {h['replica_rms_mm']:.3g}"
                     f" mm, largest {h['replica_max_mm']:.3g} mm")
    lines.append("  replica at the fit: sum of squared residuals "
                 f"{cal.residuals['replica_ssr']:.4g} (at the start "
                 f"{cal.residuals['start_replica_ssr']:.4g})")
    lines.append("")
    for it in cal.iterations:
        verified = ("not verified: " + it["message"] if it["replica_ssr"] is None
                    else f"replica SSR {it['replica_ssr']:.4g}, "
                    + ("accepted" if it["accepted"] else "rejected"))
        lines.append(f"  fit {it['fit']}: parameters moved {it['moved_percent']:.3g} %, "
                     f"{it['nfev']} evaluations, {it['njev']} Jacobians; model SSR "
                     f"{it['model_ssr']:.4g}, {verified}")
    lines.append(f"  {'converged' if cal.converged else 'NOT converged'} (parameters moving "
                 f"< {100 * calibration.MOVE_TOL:g} %) after {len(cal.iterations)} fits; "
                 f"reported: {_which(cal.best)}, the least replica SSR; {cal.runs} runs in "
                 f"{cal.wall_time_s:.1f} s")
    return "\n".join(lines)
