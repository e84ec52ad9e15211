"""The paper's argument at scale: the response-spectrum method against the time histories.

For every record of a suite at one PGA: the CQC estimate of the linear lumped
model (method ``rsa``), the linear replica's time history (``linear``) and the
nonlinear rig's (``nonlinear``). Peaks: midspan displacement from the hanging
equilibrium [mm], strain [microstrain], trolley acceleration [m/s^2]; their
ratios to the nonlinear rig's; the nonlinear runs' uplifts and slacks.
Entry points: :func:`jobs`, :func:`execute` (a process pool of
:func:`run_job`, one time history each), :func:`rows`, :func:`summarise`.
See ``docs/compare-methods.md``.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import multiprocessing
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_mj.campaign.definition import RecordRef
from crane_mj.common import runs
from crane_mj.common.errors import SimulationError
from crane_mj.rig.compiled import Rig, make_rig
from crane_mj.seismic import excitation, modal, response, sources

METHODS: tuple[str, ...] = ("rsa", "linear", "nonlinear")
"""The three methods: CQC of the linear lumped model, linear and nonlinear time histories."""

VARIANTS: tuple[str, ...] = ("linear", "nonlinear")
"""The model variants run as time histories (the CQC estimate comes with the linear one)."""

QUANTITIES: dict[str, str] = {
    "bridge_mm": "peak_bridge_dynamic_mm",
    "strain_ue": "peak_strain_ue",
    "trolley_acc_m_s2": "peak_trolley_acc_m_s2",
}
"""The compared peaks -> the shake summary's key each comes from (``docs/shake.md``)."""

COUNTS: tuple[str, ...] = ("uplift_count", "max_uplift_mm", "slack_count",
                           "weight_impact_count")
"""The nonlinear runs' one-sided events kept per record (shake summary keys)."""

RATIOS: tuple[tuple[str, str], ...] = (("rsa", "nonlinear"), ("linear", "nonlinear"),
                                       ("rsa", "linear"))
"""The ratios reported: each method over the rig, and the CQC check on the linear model."""

FRACTILES: tuple[float, ...] = (16.0, 50.0, 84.0)
"""Percentiles of each ratio over the records (median and one-sigma-like band)."""

OK, FAILED = "ok", "failed"
"""A record's status: both time histories finished, or one failed its guard."""


@dataclass(frozen=True)
class Job:
    """One time history: ``record`` on ``variant`` at design PGA ``pga_g`` [g]."""

    record: RecordRef
    variant: str
    pga_g: float
    component: str
    duration_s: float | None


_local = threading.local()


def _rig(variant: str) -> Rig:
    """This process's rig of ``variant`` (built once; each shake resets it)."""
    rigs = _local.__dict__.setdefault("rigs", {})
    if variant not in rigs:
        rigs[variant] = make_rig(variant=variant)
    return rigs[variant]


@functools.lru_cache(maxsize=64)
def load(source: sources.Source, dt_s: float, duration_s: float | None) -> sources.Loaded:
    """The record as ``crane-mj shake`` loads it, cached (the preflight, the jobs, the variants)."""
    return sources.load_motion(source, dt_s, duration_s)


def base_of(job: Job, dt_s: float) -> excitation.BaseMotion:
    """The base motion of ``job`` on the step grid ``dt_s`` [s], as ``crane-mj shake`` makes it."""
    loaded = load(job.record.source, dt_s, job.duration_s)
    return excitation.base_motion(loaded.motion, job.component, loaded.duration_s, dt_s,
                                  job.pga_g, loaded.vertical_ratio, loaded.baseline)


def rsa_peaks(base: excitation.BaseMotion, run: runs.Run) -> dict[str, float]:
    """The response-spectrum (CQC) estimates of the three peaks.

    Midspan: the lumped model's CQC of X1 relative to the base and to the
    static (hanging) equilibrium, as ``peak_bridge_dynamic_mm``. Trolley: the
    CQC of X2's absolute acceleration. Strain: a gauge's static strain plus
    its static ratio of strain to midspan deflection times the CQC midspan
    peak, the larger gauge (from the linear rig's hanging state ``run``
    at t = 0, measured from the unloaded configuration), static part
    included as in ``peak_strain_ue``.
    """
    est = modal.modal_estimate(base.vertical_m_s2, base.dt_s)
    deflection = float(run.bridge[0])
    strain = max(abs(float(g[0])) * (1.0 + est.cqc_m / abs(deflection))
                 for g in (run.strain_gauge_1, run.strain_gauge_2))
    return {"bridge_mm": est.cqc_m * 1e3, "strain_ue": strain * 1e6,
            "trolley_acc_m_s2": float(est.acceleration_cqc_m_s2[1])}


def run_job(job: Job) -> dict[str, Any]:
    """Shake ``job.record`` on ``job.variant``; its peaks (and the CQC estimate with "linear").

    A shake that fails its guard (:class:`SimulationError`) is the job's
    result, status "failed" with the message in one line; bad input raises.
    """
    rig = _rig(job.variant)
    base = base_of(job, float(rig.model.opt.timestep))
    out: dict[str, Any] = {"key": job.record.key, "variant": job.variant, "record": base.name,
                           "dt_s": load(job.record.source, base.dt_s, job.duration_s).motion.dt_s,
                           "vertical_pga_g": base.vertical_pga_g}
    try:
        result = response.shake(rig, base)
    except SimulationError as exc:
        return {**out, "status": FAILED, "error": " ".join(str(exc).split())}
    doc = response.summary(rig, result)
    out.update(status=OK, error="", wall_time_s=doc["wall_time_s"],
               peaks={q: doc[k] for q, k in QUANTITIES.items()},
               counts={k: doc[k] for k in COUNTS})
    if job.variant == "linear":
        out["rsa"] = rsa_peaks(base, result.run)
    return out


def jobs(records: list[RecordRef], pga_g: float, component: str,
         duration_s: float | None) -> list[Job]:
    """Both variants' time histories of every record, the longest records first.

    The order balances the pool: a long record started last would leave the
    other workers idle at the end.
    """
    dt = float(_rig("linear").model.opt.timestep)
    length = {r.key: load(r.source, dt, duration_s).duration_s for r in records}
    ordered = sorted(records, key=lambda r: -length[r.key])
    return [Job(r, v, pga_g, component, duration_s) for r in ordered for v in VARIANTS]


def execute(todo: list[Job], workers: int,
            done: Callable[[dict[str, Any], int], None] | None = None) -> list[dict[str, Any]]:
    """Run every job, ``workers`` processes at once (in this process for 1); their results.

    ``done(result, finished)`` is called as each finishes. Processes, not
    threads: MuJoCo's Python callbacks are global per process (forkserver
    where available, else spawn). On an error or Ctrl-C the jobs not started
    are cancelled.
    """
    results: list[dict[str, Any]] = []

    def collect(result: dict[str, Any]) -> None:
        results.append(result)
        if done is not None:
            done(result, len(results))

    if workers <= 1:
        for job in todo:
            collect(run_job(job))
        return results
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        for future in cf.as_completed([pool.submit(run_job, job) for job in todo]):
            collect(future.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return results


def rows(results: list[dict[str, Any]], keys: list[str]) -> list[dict[str, Any]]:
    """One row per record from its jobs' results, in the suite's order ``keys``.

    A row holds the three methods' peaks, the nonlinear counts and the
    :data:`RATIOS` (None where a run failed).
    """
    by_key: dict[str, dict[str, dict[str, Any]]] = {}
    for result in results:
        by_key.setdefault(result["key"], {})[result["variant"]] = result
    out = []
    for key in keys:
        jobs = by_key[key]
        linear, nonlinear = jobs["linear"], jobs["nonlinear"]
        ok = linear["status"] == OK and nonlinear["status"] == OK
        peaks = {"rsa": linear.get("rsa"), "linear": linear.get("peaks"),
                 "nonlinear": nonlinear.get("peaks")}
        ratios = {f"{a}/{b}": ({q: peaks[a][q] / peaks[b][q] for q in QUANTITIES}
                               if peaks[a] and peaks[b] else None) for a, b in RATIOS}
        out.append({
            "key": key, "record": linear["record"], "dt_s": linear["dt_s"],
            "vertical_pga_g": linear["vertical_pga_g"], "status": OK if ok else FAILED,
            "error": "; ".join(f"{v}: {jobs[v]['error']}" for v in VARIANTS if jobs[v]["error"]),
            **peaks, "counts": nonlinear.get("counts"), "ratios": ratios,
        })
    return out


def _stats(values: list[float]) -> dict[str, Any]:
    """Percentiles :data:`FRACTILES` (numpy's linear interpolation), extremes and count."""
    if not values:
        return {"n": 0}
    p16, p50, p84 = np.percentile(values, FRACTILES)
    return {"n": len(values), "p16": float(p16), "median": float(p50), "p84": float(p84),
            "min": float(min(values)), "max": float(max(values))}


def summarise(table: list[dict[str, Any]]) -> dict[str, Any]:
    """The ratios' fractiles over the records and the nonlinear runs' event counts."""
    ratios = {}
    for a, b in RATIOS:
        name = f"{a}/{b}"
        ratios[name] = {q: _stats([r["ratios"][name][q] for r in table if r["ratios"][name]])
                        for q in QUANTITIES}
    counted = [r["counts"] for r in table if r["counts"]]
    return {
        "records": len(table),
        "failed": sum(r["status"] != OK for r in table),
        "ratios": ratios,
        "records_with_uplift": sum(c["uplift_count"] > 0 for c in counted),
        "uplifts": sum(c["uplift_count"] for c in counted),
        "max_uplift_mm": max((c["max_uplift_mm"] for c in counted), default=0.0),
        "records_with_slack": sum(c["slack_count"] > 0 for c in counted),
        "slacks": sum(c["slack_count"] for c in counted),
        "records_with_impact": sum(c["weight_impact_count"] > 0 for c in counted),
    }
