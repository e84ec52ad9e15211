"""The model a calibration fits: the lumped reference, corrected to the replica.

Free parameters are log-space values x_j = ln(p_j / p0_j) within 1/5..5 times
the start (:func:`bounds`). A :class:`Surrogate` runs the reference (cached by
point) and the replica in worker processes (:func:`run_job`), and corrects the
reference to the replica at an outer iterate (output space mapping: the
criteria times replica/reference, the history plus replica - reference, and a
linear term that gives the model the replica's forward differences there);
its residuals are (model - measured)/sigma and its Jacobian a forward
difference of step :data:`STEP`, the columns in parallel. Parameters SI;
criteria in their names' units; the history in metres (docs/calibration.md).
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np

from crane_mj.common.errors import CraneError, SimulationError
from crane_mj.paper import table
from crane_mj.paper.measured import Measured
from crane_mj.rig.rigparams import RigParams, specs

BOUND_FACTOR = 5.0
"""A free parameter stays within 1/5..5 times its start (and its range)."""
STEP = 0.03
"""Forward-difference step in log space (3 %): docs/calibration.md, the Jacobian."""
DURATION_S = table.DURATION_S
"""Each run's length after the release [s]; a history is compared within it."""


def bounds(names: tuple[str, ...], p0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Log-space bounds: p0/5 .. 5 p0 within each parameter's range."""
    spec = [specs()[n] for n in names]
    low = [math.log(max(p / BOUND_FACTOR, s.low) / p) for s, p in zip(spec, p0, strict=True)]
    high = [math.log(min(p * BOUND_FACTOR, s.high) / p) for s, p in zip(spec, p0, strict=True)]
    return np.array(low), np.array(high)


def run_job(job: tuple[str, str, RigParams, tuple[str, ...], np.ndarray | None]) -> np.ndarray:
    """One run ``(source, variant, rig, criteria keys, history times [s])``.

    Returns the criteria (their units) then the midspan [m] at the times.
    """
    source, variant, rig, keys, times = job
    try:
        run = table.run_job((source, variant, DURATION_S, rig))
    except RuntimeError as e:  # the reference's Radau failed
        raise SimulationError(f"the {source} failed at {_changed(rig)}: {e}") from None
    out = [run.criteria[k] for k in keys]
    if times is not None:
        out += list(np.interp(times, run.time_s, run.bridge_m))
    return np.array(out)


def _changed(rig: RigParams) -> str:
    return ", ".join(f"{k} = {v:.6g}" for k, v in rig.differs_from_paper().items()) or "the paper"


@dataclass
class Surrogate:
    """The measured vector, its scales, the runs (cached) and the correction.

    The corrected model at x of the reference's output F(x) is
    c F(x) + d + A (x - xk): at the outer iterate xk, c = replica / reference
    on the criteria (d = 0), d = replica - reference on the history and on a
    criterion the reference gives as 0 (c = 1), and A makes the model's
    forward differences there the replica's (:meth:`correct`). ``fit``: the
    indices of the fitted parameters (the identifiable ones); the rest stay at
    the start.
    """

    start: RigParams
    names: tuple[str, ...]
    p0: np.ndarray
    measured: Measured
    variant: str
    pool: Executor | None
    workers: int

    def __post_init__(self) -> None:
        """The measured vector y, its scales sigma, the history's times, the bounds."""
        m = self.measured
        self.keys = tuple(m.criteria)
        h = m.history
        within = None if h is None else (h.time_s >= 0.0) & (h.time_s <= DURATION_S)
        self.times = None if h is None else h.time_s[within]
        hist = () if h is None else h.bridge_m[within]
        if h is not None and not len(hist):
            raise CraneError(f"{h.path}: no sample between 0 and {DURATION_S:g} s after the "
                             "release (time_s)")
        self.y = np.array([*m.criteria.values(), *hist])
        self.sigma = np.array([m.sigma(k) for k in self.keys]
                              + [h.uncertainty_m if h else 0.0] * len(hist))
        self.low, self.high = bounds(self.names, self.p0)
        self.fit = np.arange(len(self.names))
        self.cache: dict[bytes, np.ndarray] = {}
        self.runs = 0
        self.xk = np.zeros(len(self.names))
        self.c, self.d = np.ones(self.y.size), np.zeros(self.y.size)
        self.A = np.zeros((self.y.size, 0))

    def full(self, xf: np.ndarray) -> np.ndarray:
        """Every free parameter's log-space value: ``xf`` for the fitted, 0 for the rest."""
        x = np.zeros(len(self.names))
        x[self.fit] = xf
        return x

    def rig(self, x: np.ndarray) -> RigParams:
        """The trial rig at log-space ``x``."""
        values = self.p0 * np.exp(x)
        return self.start.replace(**{n: float(v) for n, v in zip(self.names, values, strict=True)})

    def run(self, source: str, xs: list[np.ndarray]) -> list[np.ndarray]:
        """Each point's run on ``source``, in parallel (the reference's cached by point)."""
        todo = [x for x in xs if source == "replica" or x.tobytes() not in self.cache]
        jobs = [(source, self.variant, self.rig(x), self.keys, self.times) for x in todo]
        self.runs += len(jobs)
        done = list(map(run_job, jobs) if self.pool is None or len(jobs) < 2
                    else self.pool.map(run_job, jobs))
        if source == "replica":
            return done
        self.cache.update((x.tobytes(), r) for x, r in zip(todo, done, strict=True))
        return [self.cache[x.tobytes()] for x in xs]

    def stencil(self, x: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """``x`` and the points of its fitted columns' forward differences, and their steps."""
        steps = np.where(x[self.fit] + STEP > self.high[self.fit], -STEP, STEP)
        points = [x]
        for j, h in zip(self.fit, steps, strict=True):
            points.append(x.copy())
            points[-1][j] += h
        return points, steps

    def correct(self, x: np.ndarray, replica: list[np.ndarray]) -> None:
        """Make the model the replica at ``x`` (``replica[0]``) and at its stencil's points.

        ``replica``: the replica's outputs at :meth:`stencil`'s points, or at
        ``x`` alone (then the correction is of order zero, A = 0).
        """
        points, steps = self.stencil(x)
        ref = self.run("reference", points[:len(replica)])
        ratio = np.zeros(self.y.size, dtype=bool)
        ratio[:len(self.keys)] = ref[0][:len(self.keys)] != 0.0
        self.c = np.where(ratio, replica[0] / np.where(ratio, ref[0], 1.0), 1.0)
        self.d = np.where(ratio, 0.0, replica[0] - ref[0])
        self.xk = x.copy()
        self.A = np.zeros((self.y.size, len(self.fit)))
        for j, (r, f, h) in enumerate(zip(replica[1:], ref[1:], steps, strict=False)):
            self.A[:, j] = ((r - replica[0]) - self.c * (f - ref[0])) / h

    def output(self, x: np.ndarray) -> np.ndarray:
        """The corrected model at ``x`` (its reference run cached)."""
        shift = (x - self.xk)[self.fit]
        return self.c * self.run("reference", [x])[0] + self.d + self.A @ shift

    def residual(self, output: np.ndarray) -> np.ndarray:
        """Residuals (model - measured) / sigma of a model's (or the replica's) output."""
        return (output - self.y) / self.sigma

    def differences(self, outputs: list[np.ndarray], steps: np.ndarray) -> np.ndarray:
        """The residuals' forward differences from outputs at a stencil's points."""
        r = self.residual(outputs[0])
        return np.column_stack([(self.residual(out) - r) / h
                                for out, h in zip(outputs[1:], steps, strict=True)])

    def value(self, xf: np.ndarray) -> np.ndarray:
        """The corrected residuals at the fitted values ``xf``.

        The idle workers start the Jacobian's columns at the same point.
        """
        points, _ = self.stencil(self.full(xf))
        self.run("reference", points[:self.workers])
        return self.residual(self.output(points[0]))

    def jacobian(self, xf: np.ndarray) -> np.ndarray:
        """Forward differences of the corrected residuals in the fitted coordinates."""
        points, steps = self.stencil(self.full(xf))
        self.run("reference", points)
        return self.differences([self.output(x) for x in points], steps)
