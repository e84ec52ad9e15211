"""A finished campaign's results: the fragility fit and the files that hold it.

Intensities in g. Failed runs are left out of the stripes' counts and count
as reaching the limit state in IDA. Entry points: :func:`analyse` (the
fragility document), :func:`write_results` (``results.csv``,
``fragility.json``, ``fragility.png``). See ``docs/campaign.md``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from crane_mj.campaign.definition import Campaign
from crane_mj.campaign.journal import csv_line, header_line, run_key
from crane_mj.campaign.outdir import FRAGILITY_JSON, FRAGILITY_PNG, RESULTS
from crane_mj.campaign.plan import IdaPlan
from crane_mj.campaign.runner import FAILED, OK
from crane_mj.common import outputs
from crane_mj.seismic import fragility


def sorted_rows(campaign: Campaign, rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows in suite order, then by intensity: independent of execution order."""
    order = {r.key: i for i, r in enumerate(campaign.records)}
    return sorted(rows, key=lambda r: (order[r["record_key"]], r["im_g"]))


def _stripes(campaign: Campaign, rows: list[dict[str, Any]], doc: dict[str, Any]
             ) -> fragility.Fit:
    """Count each stripe's finished runs, exceedances and failures into ``doc``; the fit."""
    assert campaign.levels is not None
    levels = list(campaign.levels)
    ok = [r for r in rows if r["status"] == OK]
    n = [sum(1 for r in ok if r["im_g"] == x) for x in levels]
    z = [sum(r["exceeded"] for r in ok if r["im_g"] == x) for x in levels]
    failed = [sum(1 for r in rows if r["im_g"] == x and r["status"] == FAILED) for x in levels]
    doc["stripes"] = [{"im_g": x, "runs": a, "exceeded": b, "failed": c}
                      for x, a, b, c in zip(levels, n, z, failed, strict=True)]
    return fragility.fit_stripes(levels, n, z)


def _ida(campaign: Campaign, rows: list[dict[str, Any]], doc: dict[str, Any]) -> fragility.Fit:
    """Each record's capacity (its hunt replayed from the rows) into ``doc``; the IDA fit."""
    assert campaign.hunt is not None
    plan = IdaPlan(campaign, {run_key(r["record_key"], r["im_g"]): r for r in rows})
    assert plan.done, "IDA rows incomplete"
    names = {r["record_key"]: r["record"] for r in rows}
    caps, censored, per_record = [], [], []
    for rec in campaign.records:
        hunt = plan.hunts[rec.key]
        per_record.append({"record_key": rec.key, "record": names[rec.key],
                           "capacity_g": hunt.capacity,
                           "censored_above_g": hunt.lo if hunt.censored else None,
                           "runs": len(hunt.evaluations),
                           "failed": sum(1 for r in rows if r["record_key"] == rec.key
                                         and r["status"] == FAILED)})
        if hunt.censored:
            censored.append(hunt.lo)
        else:
            caps.append(hunt.capacity)
    doc["resolution_g"] = campaign.hunt.resolution
    doc["records"] = per_record
    return fragility.fit_capacities(caps, censored)


def analyse(campaign: Campaign, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The fragility document: the fit (or why none) and its data points."""
    doc: dict[str, Any] = {
        "method": campaign.method,
        "im": campaign.im,
        "im_unit": "g",
        "limit_state": campaign.limit_state.label,
        "limit_state_description": campaign.limit_state.describe(),
        "suite": campaign.suite,
        "variant": campaign.variant,
        "component": campaign.component,
        "runs": len(rows),
        "failed_runs": sum(1 for r in rows if r["status"] == FAILED),
    }
    try:
        fit = (_stripes if campaign.method == "stripes" else _ida)(campaign, rows, doc)
    except ValueError as exc:
        doc["fit"] = None
        doc["note"] = f"no lognormal fit: {exc}"
        return doc
    doc["fit"] = {"theta_g": fit.theta, "beta": fit.beta, "n": fit.n, "method": fit.method,
                  "censored": fit.censored, "at_bound": fit.at_bound,
                  "log_likelihood": fit.log_likelihood}
    return doc


def empirical_points(doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The empirical fragility points (IM [g], probability) of a fragility document."""
    if doc["method"] == "stripes":
        s = [x for x in doc["stripes"] if x["runs"]]  # a stripe of failed runs has no point
        return fragility.empirical_stripes([x["im_g"] for x in s], [x["runs"] for x in s],
                                           [x["exceeded"] for x in s])
    caps = [r["capacity_g"] for r in doc["records"] if r["capacity_g"] is not None]
    return fragility.empirical_ida(caps, len(doc["records"]))


def plot(doc: dict[str, Any], path: Path) -> None:
    """The fitted curve and the empirical points, P(LS) against IM, as a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, p = empirical_points(doc)
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    label = ("fraction of records reaching it" if doc["method"] == "stripes"
             else "records' capacities (empirical CDF)")
    ax.plot(x, p, "o", color="tab:red", label=label)
    fit = doc.get("fit")
    top = float(np.max(x)) * 1.3 if x.size else 1.0
    if fit is not None:
        top = max(top, fit["theta_g"] * math.exp(2.5 * fit["beta"]))
        grid = np.linspace(top / 400, top, 400)
        ax.plot(grid, fragility.fragility(grid, fit["theta_g"], fit["beta"]), color="tab:blue",
                label=f"lognormal MLE: theta {fit['theta_g']:.3g} g, beta {fit['beta']:.3g}")
    ax.set(xlim=(0, top), ylim=(-0.02, 1.02), xlabel=f"{doc['im']} [g]",
           ylabel=f"P({doc['limit_state']} | IM)",
           title=f"{doc['limit_state_description']}: {doc['suite']}, {doc['method']}, "
           f"{doc['component']}, variant {doc['variant']}")
    ax.legend(loc="lower right")
    outputs.write_atomic(path, lambda handle: fig.savefig(handle, format="png"), mode="wb")
    plt.close(fig)


def write_results(campaign: Campaign, rows: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """Write ``results.csv`` (sorted rows), ``fragility.json``, ``fragility.png``; the document."""
    ordered = sorted_rows(campaign, rows)

    def write_csv(handle: Any) -> None:
        handle.write(header_line())
        for r in ordered:
            handle.write(csv_line(r))

    doc = analyse(campaign, ordered)
    outputs.write_atomic(out / RESULTS, write_csv)
    outputs.write_json(out / FRAGILITY_JSON, doc)
    plot(doc, out / FRAGILITY_PNG)
    return doc
