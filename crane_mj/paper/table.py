"""The paper's Table from this project's own runs, and the solvers' cross-validation.

``crane-mj table`` runs every variant on the MuJoCo replica and on the lumped
reference (and, for the one-sided variants, the reference with sharp switches),
applies the four criteria (:mod:`crane_mj.paper.criteria`) and compares them with
the published values; nothing is fitted to them (docs/identification.md). Entry
points: :func:`build`, :func:`format_table`, :func:`plot`. The runs are
independent jobs in worker processes (MuJoCo's Python callback is global per
process); the results do not depend on their number.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any

import numpy as np

from crane_mj.common import outputs
from crane_mj.paper import criteria
from crane_mj.rig import params as P
from crane_mj.rig import registry, variants
from crane_mj.rig.rigfile import RigFile
from crane_mj.rig.rigparams import PAPER, RigParams

DURATION_S = 3.0
"""Record length after the release [s]: the criteria are taken over it."""
CROSS_CHECK_S = 1.0
"""Window of the midspan-history comparison, from the release [s]."""
SOURCES: tuple[str, ...] = ("replica", "reference")
"""The solvers of the table's rows."""
SHARP = "reference-sharp"
"""The reference with sharp one-sided switches (cross-validation only)."""
LABELS = {
    "bridge_displacement_amplitude_mm": "bridge first wave [mm]",
    "trolley_acceleration_amplitude_m_s2": "trolley acc. amplitude [m/s2]",
    "weight_acceleration_amplitude_m_s2": "weight acc. amplitude [m/s2]",
    "bounce_duration_s": "bounce duration [s]",
}
PAPER_MODEL = {"nonlinear": P.PUBLISHED_NONLINEAR_MODEL}
"""The paper's own model values, by variant (the spec gives model 4's only)."""


@dataclass(frozen=True)
class SolverRun:
    """One solver's run of one variant: the channels the criteria read (SI).

    ``trolley_acc_m_s2``, ``weight_acc_m_s2`` are the accelerometer channels
    (:func:`crane_mj.paper.criteria.accelerometer`: zeroed, 50 Hz low-pass);
    ``bridge_m`` the midspan displacement from the unloaded bridge, up positive;
    ``bounce`` true while the trolley is off the bridge; ``cord_tension_n`` [N];
    ``weight_impact_n``: the contact force on the weight [N] (None: the
    reference has no hanger). The last two are for the recording's events.
    """

    source: str
    variant: str
    time_s: np.ndarray
    bridge_m: np.ndarray
    trolley_acc_m_s2: np.ndarray
    weight_acc_m_s2: np.ndarray
    bounce: np.ndarray
    criteria: dict[str, float]
    wall_time_s: float
    cord_tension_n: np.ndarray
    weight_impact_n: np.ndarray | None


def _record(source: str, variant: str, t: np.ndarray, bridge: np.ndarray, trolley: np.ndarray,
            weight: np.ndarray, bounce: np.ndarray, wall: float, cord: np.ndarray,
            impact: np.ndarray | None) -> SolverRun:
    crit = criteria.criteria(t, bridge, trolley, weight, bounce)
    return SolverRun(source, variant, t, bridge, criteria.accelerometer(t, trolley),
                  criteria.accelerometer(t, weight), bounce, crit, wall, cord, impact)


def run_job(job: tuple[str, str, float, RigParams]) -> SolverRun:
    """Run ``(source, variant, duration_s, rig)``: the replica's drop or the reference."""
    source, variant, duration_s, rig = job
    start = time.perf_counter()
    if source == "replica":
        from crane_mj.common import runs
        from crane_mj.rig import compiled, scenes

        run = runs.drop(compiled.make_rig(scenes.scene(rig), variant), duration_s)
        return _record(source, variant, run.time, run.bridge, run.trolley_acc, run.weight_acc,
                       run.bounce > 0, time.perf_counter() - start, run.cord_tension,
                       run.weight_impact)
    if source in ("reference", SHARP):
        from crane_mj.paper import reference

        switch = "sharp" if source == SHARP else "arctan"
        ref = reference.simulate(variant, duration_s, switch=switch, rig=rig)
        return _record(source, variant, ref.time_s, ref.bridge_m, ref.trolley_acc_m_s2,
                       ref.weight_acc_m_s2, ref.bounce, time.perf_counter() - start,
                       ref.cord_tension_n, None)
    raise ValueError(f"unknown source {source!r}; allowed: {', '.join((*SOURCES, SHARP))}")


def midspan_rms_fraction(replica: SolverRun, reference: SolverRun, window_s: float = CROSS_CHECK_S
                         ) -> float:
    """Midspan RMS difference over the first ``window_s`` [s], as a fraction of its range.

    RMS of (replica - reference) midspan displacement, divided by the
    reference's range (max - min) over that window [-].
    """
    if not np.allclose(replica.time_s, reference.time_s, rtol=0.0, atol=1e-9):
        raise ValueError("replica and reference are not sampled at the same times")
    window = replica.time_s <= window_s + 1e-12
    diff = replica.bridge_m[window] - reference.bridge_m[window]
    span = float(np.ptp(reference.bridge_m[window]))
    return float(np.sqrt(np.mean(diff**2))) / span


def deviation_percent(value: float, published: float) -> float:
    """(value / published - 1) in percent."""
    return (value / published - 1.0) * 100.0


@dataclass(frozen=True)
class Table:
    """Every variant on both solvers, with the wall time of the whole table [s]."""

    runs: list[SolverRun]
    duration_s: float
    wall_time_s: float
    workers: int
    rig: RigFile | None = None
    """The rig file every run's parameters came from (None: the paper's rig)."""

    def get(self, source: str, variant: str) -> SolverRun:
        """The run of ``variant`` on ``source``."""
        return next(r for r in self.runs if r.source == source and r.variant == variant)

    def cross_validation(self, variant: str, against: str = "reference") -> dict[str, float]:
        """Replica against ``against`` (a reference source) for ``variant``.

        Each criterion's relative difference (replica / reference - 1) and the
        midspan RMS fraction.
        """
        rep, ref = self.get("replica", variant), self.get(against, variant)
        out = {f"{k}_relative_difference": rep.criteria[k] / ref.criteria[k] - 1.0
               for k in P.CRITERIA}
        out["midspan_rms_fraction_first_s"] = midspan_rms_fraction(rep, ref)
        return out

    def _cross_entry(self, variant: str) -> dict[str, Any]:
        entry: dict[str, Any] = {"variant": variant, **self.cross_validation(variant)}
        if variants.get(variant).one_sided_contact:
            entry[SHARP] = self.cross_validation(variant, SHARP)
        return entry

    def document(self) -> dict[str, Any]:
        """The JSON document of ``crane-mj table``."""
        table_rows = [r for r in self.runs if r.source in SOURCES]
        rows = [{"source": r.source, "variant": r.variant, **r.criteria} for r in table_rows]
        deviations = [
            {"source": r.source, "variant": r.variant,
             **{k: deviation_percent(r.criteria[k], P.PUBLISHED_EXPERIMENT[k])
                for k in P.CRITERIA}}
            for r in table_rows
        ]
        return {
            "rows": rows,
            "published": {"experiment": P.PUBLISHED_EXPERIMENT,
                          "paper_model": {v: dict(c) for v, c in PAPER_MODEL.items()}},
            "deviation_from_experiment_percent": deviations,
            "cross_validation": [self._cross_entry(v) for v in variants.VARIANTS],
            "duration_s": self.duration_s,
            "wall_time_s": self.wall_time_s,
            "workers": self.workers,
            "rig": (registry.document() if self.rig is None else
                    registry.document(self.rig.params, self.rig.path, self.rig.keys)),
        }


def build(duration_s: float = DURATION_S, workers: int | None = None,
          rig: RigFile | None = None) -> Table:
    """Run every variant of ``rig`` (default the paper's) on both solvers in ``workers`` processes.

    ``workers`` defaults to the number of cores, at most the number of jobs;
    the runs come back in a fixed order.
    """
    params = PAPER if rig is None else rig.params
    jobs = [(s, v, duration_s, params) for v in variants.VARIANTS for s in SOURCES]
    jobs += [(SHARP, v, duration_s, params) for v in variants.VARIANTS
             if variants.get(v).one_sided_contact]
    jobs.sort(key=lambda j: j[0] == "replica")  # the long reference jobs first
    workers = min(workers or os.cpu_count() or 1, len(jobs))
    start = time.perf_counter()
    if workers == 1:
        runs = [run_job(j) for j in jobs]
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            runs = list(pool.map(run_job, jobs))
    return Table(runs, duration_s, time.perf_counter() - start, workers, rig)


def _fmt(value: float, key: str) -> str:
    return f"{value:.3f}" if key == "bounce_duration_s" else f"{value:.1f}"


def format_table(table: Table) -> str:
    """The table as text.

    Per variant and criterion: the published values, the replica's and the
    reference's with their deviation from the experiment, and the
    replica-reference difference.
    """
    lines = [f"The paper's Table from {table.duration_s:g} s records (deviation from the "
             "experiment in brackets; nothing fitted to it)"]
    if table.rig is not None:
        lines.append(f"rig: {table.rig.path} ({', '.join(sorted(table.rig.keys)) or 'no keys'}; "
                     "the rest the paper's)")
    head = (f"  {'criterion':31s} {'experiment':>10s} {'paper':>7s} {'replica':>17s} "
            f"{'reference':>17s} {'rep/ref':>8s}")
    for v in variants.VARIANTS:
        rep, ref = table.get("replica", v), table.get("reference", v)
        lines += ["", f"{v}", head]
        for k in P.CRITERIA:
            exp = P.PUBLISHED_EXPERIMENT[k]
            paper = PAPER_MODEL.get(v, {}).get(k)
            cells = [
                f"{_fmt(r.criteria[k], k):>7s} ({deviation_percent(r.criteria[k], exp):+6.1f}%)"
                for r in (rep, ref)
            ]
            lines.append(f"  {LABELS[k]:31s} {_fmt(exp, k):>10s} "
                         f"{_fmt(paper, k) if paper is not None else '-':>7s} {cells[0]:>17s} "
                         f"{cells[1]:>17s} {rep.criteria[k] / ref.criteria[k] - 1:+8.1%}")
        frac = table.cross_validation(v)["midspan_rms_fraction_first_s"]
        lines.append(f"  midspan history, first {CROSS_CHECK_S:g} s: RMS(replica - reference) = "
                     f"{frac:.1%} of its range")
        if variants.get(v).one_sided_contact:
            sharp = table.cross_validation(v, SHARP)
            diffs = ", ".join(f"{sharp[f'{k}_relative_difference']:+.1%}" for k in P.CRITERIA)
            lines.append(f"  against the reference with sharp one-sided switches (the replica's "
                         f"law): {diffs}; midspan {sharp['midspan_rms_fraction_first_s']:.1%}")
    lines.append("")
    lines.append(f"wall time {table.wall_time_s:.1f} s ({table.workers} worker processes)")
    return "\n".join(lines)


def plot(table: Table, path: Path) -> None:
    """A figure in the manner of the paper's Figs. 4-6.

    Bridge displacement, trolley and weight accelerometer channels against
    time, one column per variant, replica (solid) and reference (dashed).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(variants.VARIANTS)
    fig, axes = plt.subplots(3, n, figsize=(4.2 * n, 9), sharex=True, sharey="row",
                             constrained_layout=True)
    channels = (("bridge_m", 1e3, "midspan displacement [mm]"),
                ("trolley_acc_m_s2", 1.0, "trolley acceleration [m/s$^2$]"),
                ("weight_acc_m_s2", 1.0, "weight acceleration [m/s$^2$]"))
    for col, v in enumerate(variants.VARIANTS):
        for row, (name, scale, label) in enumerate(channels):
            ax = axes[row, col]
            for source, style, color in (("replica", "-", "tab:blue"),
                                         ("reference", "--", "tab:orange")):
                r = table.get(source, v)
                ax.plot(r.time_s, getattr(r, name) * scale, style, color=color, lw=0.8,
                        label=source)
            if row == 0:
                ax.set_title(v)
            if col == 0:
                ax.set_ylabel(label)
            if row == 2:
                ax.set_xlabel("time after release [s]")
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="lower right")
    fig.suptitle("Hook release: MuJoCo replica and the three-mass reference "
                 f"(accelerometers {P.ACCELEROMETER_CUTOFF_HZ:g} Hz low-pass)")
    outputs.save_figure(fig, path)
    plt.close(fig)
