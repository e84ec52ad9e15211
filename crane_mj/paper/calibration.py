"""Calibration of a rig's parameters to its measurements (``crane-mj calibrate``).

Weighted least squares in log space, x_j = ln(p_j / p0_j), bounded to 1/5..5
times the start within each parameter's range. The model is the lumped
reference corrected to the MuJoCo replica at each outer iterate
(:mod:`crane_mj.paper.surrogate`), fitted by scipy's bounded trust-region
least squares; each fit is verified on the replica and the correction
renewed, at most :data:`OUTER_ITERATIONS` times; the verified point with the
least replica SSR is the result. Standard errors and correlations come from
the replica's forward differences there. Parameters are SI; criteria
in their names' units. Entry points: :func:`free_names`, :func:`calibrate`
(a :class:`Calibration`); the method: docs/calibration.md.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from crane_mj.common.errors import CraneError
from crane_mj.paper import surrogate
from crane_mj.paper.measured import Measured
from crane_mj.rig import buildable, identify
from crane_mj.rig.rigparams import RigParams, specs

DEFAULT_FREE = ("EI_N_m2", "bridge_mass_kg", "damping_kg_s")
"""The bridge's EI and mass (the reference's m1 is 17/35 of it) and the damping mu."""
OUTER_ITERATIONS = 3
"""At most this many fits, each followed by the replica's verification."""
MOVE_TOL = 1e-3
"""The outer iteration stops when no parameter moves more than 0.1 % (log space)."""
TRUST = math.log(2.0)
"""The first fit moves no parameter beyond a factor 2 of the start; a fit whose
replica SSR is not lower is rejected and the next one confined to a quarter of its step."""
XTOL = 1e-2
"""Each fit's step tolerance (trf's, relative to |x|: 1e-3 at 10 % from the start);
the outer iterations refine."""
FTOL = 1e-4
"""Each fit stops when its sum of squares falls by less than this fraction in a step."""
ZERO_COLUMN = (1e-9, 1e-12)
"""A Jacobian column below 1e-9 of the largest, or 1e-12, is zero: not identifiable."""
RANK_RTOL = 1e-8
"""J^T J is singular where a singular value of J is below 1e-8 of the largest."""
SEPARABLE = 0.95
"""Pairs with |correlation| above this are poorly separable."""


def fittable() -> tuple[str, ...]:
    """The RigParams keys a calibration may free: every real-valued field."""
    return tuple(k for k in specs() if k != "segments")


def free_names(text: str) -> tuple[str, ...]:
    """The comma-separated keys of ``--free``, checked; a one-line CraneError if bad."""
    names = tuple(n.strip() for n in text.split(","))
    allowed = fittable()
    for name in names:
        if not name:
            raise CraneError(f"--free {text!r}: an empty name")
        if name == "segments":
            raise CraneError("--free segments: an integer cannot be fitted; "
                             f"allowed: {', '.join(allowed)}")
        if name not in allowed:
            raise CraneError(f"--free {name}: unknown parameter; allowed: {', '.join(allowed)}")
    if len(set(names)) < len(names):
        raise CraneError(f"--free {text!r}: a parameter named twice")
    if {"EI_N_m2", "held_bridge_deflection_m"} <= set(names):
        raise CraneError("--free EI_N_m2 and held_bridge_deflection_m both set the bridge's "
                         "stiffness: free one")
    return names


def start_values(start: RigParams, names: tuple[str, ...]) -> np.ndarray:
    """The free parameters' start values [SI]: the rig's, EI the identified one if not given."""
    values = []
    for name in names:
        value = getattr(start, name)
        if name == "EI_N_m2" and value is None:
            value = identify.identified(start).EI_N_m2
        if value is None or not value > 0.0:
            raise CraneError(f"--free {name}: its start value is {value}; log-space fitting "
                             "needs a positive start: give a positive start in --rig")
        values.append(float(value))
    return np.array(values)


@dataclass(frozen=True)
class Calibration:
    """A calibration's result: start and fitted rigs, errors, residuals, iterations.

    ``values``: by key, each fitted parameter's start, fit and standard error
    [SI] (None: not estimable) and whether it ends on a bound; ``held``: the
    free parameters not identifiable, with their Jacobian column's norm;
    ``correlations``: among the fitted, in that order; ``residuals``: per
    criterion and for the history (:func:`_residuals`).
    """

    measured: Measured
    variant: str
    free: tuple[str, ...]
    start: RigParams
    fitted: RigParams
    values: dict[str, dict[str, Any]]
    held: dict[str, float]
    correlations: np.ndarray
    poorly_separable: list[tuple[str, str, float]]
    covariance: str
    residuals: dict[str, Any]
    iterations: list[dict[str, Any]]
    best: int
    """The outer fit reported: the verified one with the least replica SSR (0: the start)."""
    converged: bool
    runs: int
    wall_time_s: float

    def document(self) -> dict[str, Any]:
        """The JSON document of ``crane-mj calibrate``."""
        names = list(self.values)
        return {
            "measured": str(self.measured.path), "variant": self.variant, "free": list(self.free),
            "start": self.start.as_dict(), "fitted": self.fitted.as_dict(),
            "parameters": self.values, "non_identifiable": self.held,
            "correlations": {a: dict(zip(names, map(float, row), strict=True))
                             for a, row in zip(names, self.correlations, strict=True)},
            "poorly_separable": [list(p) for p in self.poorly_separable],
            "covariance": self.covariance, "residuals": self.residuals,
            "iterations": self.iterations, "best_fit": self.best, "converged": self.converged,
            "runs": self.runs, "wall_time_s": self.wall_time_s,
        }


def calibrate(measured: Measured, start: RigParams, free: tuple[str, ...] = DEFAULT_FREE,
              variant: str = "nonlinear", workers: int | None = None) -> Calibration:
    """Fit the ``free`` parameters of ``start`` to ``measured`` (docs/calibration.md).

    ``workers``: processes for the runs (default the number of cores, at most
    one per point of a Jacobian's stencil).

    Raises:
        CraneError: no free parameter is identifiable, or fewer measurements than free.
        SimulationError: a run failed (the reference's integration, the replica's guard).
    """
    began = time.perf_counter()
    p0 = start_values(start, free)
    workers = min(workers or os.cpu_count() or 1, len(free) + 1)
    pool = (ProcessPoolExecutor(workers, mp_context=get_context("spawn")) if workers > 1
            else contextlib.nullcontext())
    with pool as executor:
        model = surrogate.Surrogate(start, free, p0, measured, variant, executor, workers)
        if model.y.size < len(free):
            raise CraneError(f"{measured.path}: {len(free)} free parameters but only "
                             f"{model.y.size} measurements: free fewer (--free)")
        return _fit(model, began)


def _fit(model: surrogate.Surrogate, began: float) -> Calibration:
    """The start's identifiability, the outer iterations, their verification."""
    names = model.names
    x = np.zeros(len(names))
    start = model.run("replica", [x])
    model.correct(x, start)  # of order zero: the reference's own columns decide
    norms = np.linalg.norm(model.jacobian(x), axis=0)
    zero = (norms < ZERO_COLUMN[0] * norms.max()) | (norms < ZERO_COLUMN[1])
    held = {names[j]: float(norms[j]) for j in np.flatnonzero(zero)}
    model.fit = np.flatnonzero(~zero)
    if not model.fit.size:
        raise CraneError(f"{model.measured.path}: no free parameter is identifiable by these "
                         f"measurements ({', '.join(names)}: the model does not change with "
                         "them); free others (--free)")
    points, steps = model.stencil(x)
    replica = start + model.run("replica", points[1:])
    # the best verified point: (SSR, fit, x, replica Jacobian, model, replica), its stencil
    start_ssr = _ssr(model, replica[0])
    best = (start_ssr, 0, x, model.differences(replica, steps), replica[0], replica[0])
    iterations: list[dict[str, Any]] = []
    radius, converged = TRUST, False
    for k in range(1, OUTER_ITERATIONS + 1):
        x = best[2]
        model.correct(x, replica)
        low = np.maximum(model.low, x - radius)[model.fit]
        high = np.minimum(model.high, x + radius)[model.fit]
        result = least_squares(model.value, x[model.fit], jac=model.jacobian,
                               bounds=(low, high), method="trf", x_scale=1.0, xtol=XTOL,
                               ftol=FTOL)
        new = model.full(result.x)
        moved = float(np.max(np.abs(new - x)))
        it = {"fit": k, "params": dict(zip(names, map(float, model.p0 * np.exp(new)),
                                           strict=True)),
              "moved_percent": 100.0 * math.expm1(moved), "nfev": int(result.nfev),
              "njev": int(result.njev), "model_ssr": float(2.0 * result.cost),
              "replica_ssr": None, "accepted": False, "message": str(result.message)}
        iterations.append(it)
        try:
            buildable.check(model.rig(new))
        except CraneError as exc:
            it["message"] = "not a rig that can be built: " + "; ".join(str(exc).splitlines())
        else:
            corrected = model.output(new)
            points, steps = model.stencil(new)
            trial = model.run("replica", points)  # the verification, and its Jacobian
            it["replica_ssr"] = _ssr(model, trial[0])
            it["accepted"] = it["replica_ssr"] < best[0]
        if it["accepted"]:
            replica = trial
            best = (it["replica_ssr"], k, new, model.differences(trial, steps), corrected,
                    trial[0])
        converged = moved < MOVE_TOL  # the fit stays where the correction was made
        if not it["accepted"]:
            radius = moved / 4.0
        if converged or radius < MOVE_TOL:
            break
    return _result(model, *best[2:], held, iterations, best[1], start_ssr, converged, began)


def _ssr(model: surrogate.Surrogate, output: np.ndarray) -> float:
    """The sum of squared residuals of an output."""
    return float(np.sum(model.residual(output) ** 2))


def _result(model: surrogate.Surrogate, x: np.ndarray, J: np.ndarray, corrected: np.ndarray,
            replica: np.ndarray, held: dict[str, float], iterations: list[dict[str, Any]],
            best: int, start_ssr: float, converged: bool, began: float) -> Calibration:
    """Standard errors, correlations and residuals at the fit ``x`` (outer fit ``best``).

    ``J``: the replica's forward differences there; ``corrected``, ``replica``:
    the corrected model's (the fit's prediction) and the replica's outputs.
    """
    fit, low, high = model.fit, model.low, model.high
    names = [model.names[j] for j in fit]
    k = len(names)
    m = model.y.size
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    keep = sv > RANK_RTOL * sv[0]
    singular = not keep.all()
    inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]  # (J^T J)^-1, or its pseudo-inverse
    ssr = _ssr(model, replica)
    if model.measured.stated:
        s2: float | None = 1.0
        how = "from the stated uncertainties"
    elif m > k:
        s2 = ssr / (m - k)
        how = f"scaled by s^2 = SSR/(m - n) = {s2:.4g} (m = {m}, n = {k}; relative residuals)"
    else:
        s2 = None
        how = (f"standard errors not estimable: m = n = {k} measurements and parameters, "
               "no stated uncertainties")
    if singular:
        how += ("; J^T J is singular: its pseudo-inverse, the errors of the determined "
                "combinations only (along the others they are unbounded)")
    diag = np.sqrt(np.maximum(np.diag(inv), 0.0))
    scale = np.where(diag > 0.0, diag, 1.0)
    corr = inv / np.outer(scale, scale)
    values = {}
    for i, j in enumerate(fit):
        p = float(model.p0[j] * math.exp(x[j]))
        values[names[i]] = {
            "start": float(model.p0[j]), "fitted": p,
            "std_error": None if s2 is None else p * math.sqrt(s2) * float(diag[i]),
            "at_bound": bool(x[j] <= low[j] + MOVE_TOL or x[j] >= high[j] - MOVE_TOL)}
    pairs = [(names[a], names[b], float(corr[a, b])) for a in range(k) for b in range(a + 1, k)
             if abs(corr[a, b]) > SEPARABLE]
    fitted_rig = model.start.replace(**{n: v["fitted"] for n, v in values.items()})
    return Calibration(model.measured, model.variant, model.names, model.start, fitted_rig,
                       values, held, corr, pairs, how,
                       _residuals(model, corrected, replica, ssr, start_ssr), iterations, best,
                       converged, model.runs, time.perf_counter() - began)


def _residuals(model: surrogate.Surrogate, corrected: np.ndarray, replica: np.ndarray,
               ssr: float, start_ssr: float) -> dict[str, Any]:
    """Per criterion: measured, sigma, the model (reference x c), the replica, residuals.

    The history: samples, RMS and largest |replica - measured| [mm], and the
    model's RMS [mm]. ``replica_ssr``: the replica's sum of squared residuals
    (``start_replica_ssr``: at the start).
    """
    n = len(model.keys)
    rows = {}
    for i, key in enumerate(model.keys):
        y = float(model.y[i])
        rows[key] = {
            "measured": y, "sigma": float(model.sigma[i]),
            "sigma_stated": key in model.measured.uncertainty,
            "model": float(corrected[i]), "replica": float(replica[i]),
            "residual_percent": None if y == 0.0 else 100.0 * (replica[i] / y - 1.0),
            "residual_sigmas": float((replica[i] - y) / model.sigma[i])}
    out: dict[str, Any] = {"criteria": rows, "replica_ssr": ssr, "start_replica_ssr": start_ssr}
    if model.times is not None:
        rep, sur, y = replica[n:], corrected[n:], model.y[n:]
        out["history"] = {
            "samples": int(y.size), "sigma_mm": float(model.sigma[n]) * 1e3,
            "model_rms_mm": float(np.sqrt(np.mean((sur - y) ** 2))) * 1e3,
            "replica_rms_mm": float(np.sqrt(np.mean((rep - y) ** 2))) * 1e3,
            "replica_max_mm": float(np.max(np.abs(rep - y))) * 1e3}
    return out


