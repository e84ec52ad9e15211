"""One campaign run: the shake of one record scaled to one intensity, as a CSV row.

Intensities in g (:func:`intensity_g`); the row's columns are :data:`COLUMNS`,
in the shake summary's units. Entry points: :func:`run_one`, a pure function of
its :class:`~crane_mj.campaign.definition.RunSpec`, executed in worker processes,
and :func:`shake` (the same run with its rig and result, to record it), both
:func:`prepare` then :func:`finish` around the shake (as
:mod:`crane_mj.campaign.batch` runs many on threads); a shake that fails (the
guard, a divergence) gives a row of status "failed".
"""

from __future__ import annotations

import functools
import math
import threading
from typing import Any, NamedTuple

import numpy as np

from crane_mj.campaign.definition import RecordRef, RunSpec
from crane_mj.common.errors import CraneError
from crane_mj.paper import reference
from crane_mj.rig import scenes
from crane_mj.rig.compiled import Rig, make_rig
from crane_mj.rig.rigparams import PAPER, RigParams
from crane_mj.seismic import excitation, response, sources, spectra
from crane_mj.seismic.motion import STANDARD_GRAVITY_M_S2, GroundMotion

OK, FAILED = "ok", "failed"
"""A row's status: the shake finished, or it raised (its message in ``error``)."""

SA_DAMPING = 0.05
"""Damping ratio of the Sa(T1) intensity measure."""

PEAK_KEYS: tuple[str, ...] = (
    "pga_g",
    "vertical_pga_g",
    "horizontal_pga_g",
    "duration_s",
    "peak_bridge_mm",
    "peak_bridge_dynamic_mm",
    "peak_strain_ue",
    "peak_trolley_acc_m_s2",
    "peak_weight_acc_m_s2",
    "peak_trolley_acc_unfiltered_m_s2",
    "peak_weight_acc_unfiltered_m_s2",
    "uplift_count",
    "uplift_total_s",
    "max_uplift_mm",
    "slack_count",
    "peak_cord_tension_n",
    *response.WEIGHT_KEYS,
)
"""The shake summary's peaks and counts kept per run (:func:`crane_mj.seismic.response.summary`)."""

COLUMNS: tuple[str, ...] = (
    "record_key", "record", "im_g", "im_applied_g", "scale_factor", *PEAK_KEYS,
    "exceeded", "status", "error", "wall_time_s",
)
"""A run's row: the journal's and the results' columns (``docs/campaign.md``)."""

_local = threading.local()


def _rig(variant: str, params: RigParams) -> Rig:
    """This thread's rig of ``variant`` of ``params`` (built once; each shake resets it).

    Its callbacks are native where available.
    """
    rigs = _local.__dict__.setdefault("rigs", {})
    if (variant, params) not in rigs:
        rigs[variant, params] = make_rig(scenes.scene(params), variant, native=None)
    return rigs[variant, params]


class Record(NamedTuple):
    """A record as loaded, and on the step grid, baseline-corrected.

    The grid motion (:func:`crane_mj.seismic.excitation.on_grid`) is what each
    intensity scales.
    """

    loaded: sources.Loaded
    grid: GroundMotion


@functools.lru_cache(maxsize=8)
def load(source: sources.Source, dt_s: float, duration_s: float | None) -> Record:
    """The record at the rig's timestep ``dt_s`` [s], cached for its next intensities."""
    loaded = sources.load_motion(source, dt_s, duration_s)
    return Record(loaded, excitation.on_grid(loaded.motion, loaded.duration_s, dt_s,
                                             loaded.baseline))


@functools.cache
def first_period_s(rig: RigParams = PAPER) -> float:
    """T1 of ``rig``'s linear lumped model [s], the period of the sa-t1 intensity measure."""
    return 1.0 / float(reference.natural_frequencies_hz(rig)[0])


def intensity_g(base: excitation.BaseMotion, im: str, rig: RigParams = PAPER) -> float:
    """The intensity measure ``im`` of an applied base motion [g] (sa-t1: at ``rig``'s T1)."""
    if im == "pga":
        return base.pga_g
    acc = base.horizontal_m_s2 if base.component == "horizontal" else base.vertical_m_s2
    period = np.array([first_period_s(rig)])
    psa = spectra.response_spectrum(acc, base.dt_s, period, SA_DAMPING)
    return float(psa[0]) / STANDARD_GRAVITY_M_S2


def _base(record: Record, component: str, pga_g: float | None) -> excitation.BaseMotion:
    """The base motion of a :func:`load`-ed record at design PGA ``pga_g`` [g] (None: unscaled).

    As ``excitation.base_motion`` of the record gives it, bit for bit.
    """
    return excitation.scaled(record.grid, component, pga_g, record.loaded.vertical_ratio)


def unit_motion(record: RecordRef, component: str, duration_s: float | None, dt_s: float,
                im: str, rig: RigParams = PAPER,
                ) -> tuple[Record, excitation.BaseMotion, float]:
    """The record as :func:`load` gives it, its unscaled base motion and that motion's IM [g].

    CraneError if the record cannot be loaded or its IM is not positive and
    finite (it could not be scaled to an intensity).
    """
    loaded = load(record.source, dt_s, duration_s)
    unit = _base(loaded, component, None)
    value = intensity_g(unit, im, rig)
    if not (math.isfinite(value) and value > 0):
        raise CraneError(f"{record.key} ({unit.name}): its {im} is {value:g} g, so it cannot "
                         "be scaled to an intensity")
    return loaded, unit, value


def prepare(spec: RunSpec) -> tuple[Rig, excitation.BaseMotion, dict[str, Any]]:
    """The rig, the applied motion and the first columns of the row of the run ``spec``.

    The record is loaded and baseline-corrected as ``crane-mj shake`` does,
    its IM measured unscaled (:func:`unit_motion`), and the motion scaled by
    level / IM [g / g], to shake the variant's rig at the model's timestep.
    """
    the_rig = _rig(spec.variant, spec.rig)
    dt = float(the_rig.model.opt.timestep)
    loaded, unit, im = unit_motion(spec.record, spec.component, spec.duration_s, dt, spec.im,
                                   spec.rig)
    scale = spec.level_g / im
    applied = _base(loaded, spec.component, scale * unit.pga_g)
    row: dict[str, Any] = {
        "record_key": spec.record.key,
        "record": applied.name,
        "im_g": spec.level_g,
        "im_applied_g": intensity_g(applied, spec.im, spec.rig),
        "scale_factor": applied.pga_g / unit.pga_g,
    }
    return the_rig, applied, row


def finish(spec: RunSpec, the_rig: Rig, row: dict[str, Any],
           outcome: response.ShakeResult | CraneError) -> dict[str, Any]:
    """The whole row of a shake from :func:`prepare`'s ``row`` and its result or error.

    A CraneError raised by the shake (interpenetration, divergence) is the
    run's result: a row of status "failed" with the message in one line and
    no peaks or verdict.
    """
    if isinstance(outcome, CraneError):
        row.update(dict.fromkeys((*PEAK_KEYS, "exceeded", "wall_time_s")))
        row.update(status=FAILED, error=" ".join(str(outcome).split()))
        return row
    doc = response.summary(the_rig, outcome)
    row.update({k: doc[k] for k in PEAK_KEYS})
    row.update(exceeded=int(spec.limit_state.reached(doc)), status=OK, error="",
               wall_time_s=doc["wall_time_s"])
    return row


def shake(spec: RunSpec) -> tuple[Rig, response.ShakeResult | None, dict[str, Any]]:
    """Shake ``spec.record`` scaled to intensity ``spec.level_g`` [g]: the rig, result and row.

    :func:`prepare`, the shake, :func:`finish`; a shake that failed has no result.
    """
    the_rig, applied, row = prepare(spec)
    try:
        result = response.shake(the_rig, applied)
    except CraneError as exc:
        return the_rig, None, finish(spec, the_rig, row, exc)
    return the_rig, result, finish(spec, the_rig, row, result)


def run_one(spec: RunSpec) -> dict[str, Any]:
    """The row of the run ``spec`` (:func:`shake`), as the workers compute it."""
    return shake(spec)[2]
