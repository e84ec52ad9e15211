"""A finished campaign's results: the fragility fit, its uncertainty, the curves, the files.

Intensities in g. Failed runs are left out of the stripes' counts and count
as reaching the limit state in IDA. Entry points: :func:`analyse` (the
fragility document, with its bootstrap), :func:`write_results`
(``results.csv``, ``fragility.json``, ``fragility.png`` and ``ida.json``,
``ida.png`` or ``stripes.json``, ``stripes.png``). See ``docs/campaign.md``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from crane_mj.campaign import bootstrap, curves, figures
from crane_mj.campaign.definition import Campaign
from crane_mj.campaign.journal import csv_line, header_line, run_key
from crane_mj.campaign.outdir import (
    FRAGILITY_JSON,
    FRAGILITY_PNG,
    IDA_JSON,
    IDA_PNG,
    RESULTS,
    STRIPES_JSON,
    STRIPES_PNG,
)
from crane_mj.campaign.plan import IdaPlan
from crane_mj.campaign.runner import FAILED, OK
from crane_mj.common import outputs
from crane_mj.seismic import fragility


@dataclass(frozen=True)
class Analysis:
    """How the results are analysed (none of it changes a run).

    ``edp``: the EDP of the curves (None: the limit state's own,
    :func:`~crane_mj.campaign.curves.default_edp`); ``resamples`` (0: no
    bootstrap) and ``seed`` of the bootstrap.
    """

    edp: str | None = None
    resamples: int = bootstrap.RESAMPLES
    seed: int = bootstrap.SEED

    def edp_for(self, campaign: Campaign) -> str:
        """The EDP name used for ``campaign``."""
        return self.edp or curves.default_edp(campaign.limit_state)


def sorted_rows(campaign: Campaign, rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows in suite order, then by intensity: independent of execution order."""
    order = {r.key: i for i, r in enumerate(campaign.records)}
    return sorted(rows, key=lambda r: (order[r["record_key"]], r["im_g"]))


def _stripes(campaign: Campaign, rows: list[dict[str, Any]], doc: dict[str, Any],
             analysis: Analysis) -> fragility.Fit:
    """Count each stripe's finished runs, exceedances and failures into ``doc``; the fit."""
    assert campaign.levels is not None
    levels = list(campaign.levels)
    keys = [r.key for r in campaign.records]
    cell = {(r["record_key"], r["im_g"]): r for r in rows}
    finished = np.array([[cell[k, x]["status"] == OK for x in levels] for k in keys])
    exceeded = np.array([[finished[i, j] and bool(cell[k, x]["exceeded"])
                          for j, x in enumerate(levels)] for i, k in enumerate(keys)])
    n, z = finished.sum(axis=0).tolist(), exceeded.sum(axis=0).tolist()
    failed = (~finished).sum(axis=0).tolist()
    doc["stripes"] = [{"im_g": x, "runs": a, "exceeded": b, "failed": c}
                      for x, a, b, c in zip(levels, n, z, failed, strict=True)]
    fit = fragility.fit_stripes(levels, n, z)
    if analysis.resamples:
        fits = bootstrap.stripes(levels, finished, exceeded, fit, analysis.resamples,
                                 analysis.seed)
        doc["bootstrap"] = bootstrap.summary(fits, fit, bootstrap.band_grid(fit, levels[-1]),
                                             analysis.resamples, analysis.seed)
    return fit


def _ida(campaign: Campaign, rows: list[dict[str, Any]], doc: dict[str, Any],
         analysis: Analysis) -> fragility.Fit:
    """Each record's capacity (its hunt replayed from the rows) into ``doc``; the IDA fit."""
    assert campaign.hunt is not None
    plan = IdaPlan(campaign, {run_key(r["record_key"], r["im_g"]): r for r in rows})
    assert plan.done, "IDA rows incomplete"
    names = {r["record_key"]: r["record"] for r in rows}
    per_record = []
    for rec in campaign.records:
        hunt = plan.hunts[rec.key]
        per_record.append({"record_key": rec.key, "record": names[rec.key],
                           "capacity_g": hunt.capacity,
                           "censored_above_g": hunt.lo if hunt.censored else None,
                           "runs": len(hunt.evaluations),
                           "failed": sum(1 for r in rows if r["record_key"] == rec.key
                                         and r["status"] == FAILED)})
    doc["resolution_g"] = campaign.hunt.resolution
    doc["records"] = per_record
    caps = [r["capacity_g"] for r in per_record]
    cens = [r["censored_above_g"] for r in per_record]
    fit = fragility.fit_capacities([c for c in caps if c is not None],
                                   [m for m in cens if m is not None])
    if analysis.resamples:
        fits = bootstrap.ida(caps, cens, fit, analysis.resamples, analysis.seed)
        top = max(c if c is not None else m for c, m in zip(caps, cens, strict=True))
        doc["bootstrap"] = bootstrap.summary(fits, fit, bootstrap.band_grid(fit, top),
                                             analysis.resamples, analysis.seed)
    return fit


def analyse(campaign: Campaign, rows: list[dict[str, Any]],
            analysis: Analysis = Analysis()) -> dict[str, Any]:
    """The fragility document: the fit (or why none), its bootstrap and its data points."""
    doc: dict[str, Any] = {
        "method": campaign.method,
        "im": campaign.im,
        "im_unit": "g",
        "limit_state": campaign.limit_state.label,
        "limit_state_description": campaign.limit_state.describe(),
        "suite": campaign.suite,
        "variant": campaign.variant,
        "component": campaign.component,
        "rig": campaign.rig.as_dict(),
        "runs": len(rows),
        "failed_runs": sum(1 for r in rows if r["status"] == FAILED),
    }
    try:
        fit = (_stripes if campaign.method == "stripes" else _ida)(campaign, rows, doc, analysis)
    except ValueError as exc:
        doc["fit"] = None
        doc["bootstrap"] = None
        doc["note"] = f"no lognormal fit: {exc}"
        return doc
    doc["fit"] = {"theta_g": fit.theta, "beta": fit.beta, "n": fit.n, "method": fit.method,
                  "censored": fit.censored, "at_bound": fit.at_bound,
                  "log_likelihood": fit.log_likelihood}
    doc.setdefault("bootstrap", None)
    return doc


def empirical_points(doc: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The empirical fragility points (IM [g], probability) of a fragility document."""
    if doc["method"] == "stripes":
        s = [x for x in doc["stripes"] if x["runs"]]  # a stripe of failed runs has no point
        return fragility.empirical_stripes([x["im_g"] for x in s], [x["runs"] for x in s],
                                           [x["exceeded"] for x in s])
    caps = [r["capacity_g"] for r in doc["records"] if r["capacity_g"] is not None]
    return fragility.empirical_ida(caps, len(doc["records"]))


def curves_document(campaign: Campaign, rows: list[dict[str, Any]],
                    analysis: Analysis = Analysis()) -> dict[str, Any]:
    """The IDA curves (``ida.json``) or the stripes' EDPs (``stripes.json``) of the rows."""
    make = curves.stripes_document if campaign.method == "stripes" else curves.ida_document
    return make(campaign, rows, analysis.edp_for(campaign))


def write_results(campaign: Campaign, rows: list[dict[str, Any]], out: Path,
                  analysis: Analysis = Analysis()) -> dict[str, Any]:
    """Write the results, the fragility and the curves into ``out``; the fragility document."""
    ordered = sorted_rows(campaign, rows)

    def write_csv(handle: Any) -> None:
        handle.write(header_line())
        for r in ordered:
            handle.write(csv_line(r))

    doc = analyse(campaign, ordered, analysis)
    shape = curves_document(campaign, ordered, analysis)
    stripes = campaign.method == "stripes"
    outputs.write_atomic(out / RESULTS, write_csv)
    outputs.write_json(out / FRAGILITY_JSON, doc)
    outputs.write_json(out / (STRIPES_JSON if stripes else IDA_JSON), shape)
    figures.save(figures.fragility_figure(doc, empirical_points(doc)), out / FRAGILITY_PNG)
    figures.save((figures.stripes_figure if stripes else figures.ida_figure)(shape),
                 out / (STRIPES_PNG if stripes else IDA_PNG))
    return doc
