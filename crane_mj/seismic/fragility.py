"""Lognormal fragility functions and incremental dynamic analysis by hunt-and-fill.

P(LS | IM = x) = Phi(ln(x / theta) / beta): the median capacity theta in the
IM's units (g for PGA and Sa(T1)), beta [-]. Entry points: the maximum-likelihood
fits :func:`fit_capacities` (IDA capacities, with right-censoring) and
:func:`fit_stripes` (binomial, multiple stripes), and hunt-and-fill
(:class:`HuntFill`, :func:`hunt_and_fill`) on any callable ``exceeds(im) ->
bool``; its sequence of intensities is a deterministic function of the
verdicts, so a replayed hunt asks for the same floats again. The method and
its references: ``docs/campaign.md`` (Methods).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize
from scipy.stats import norm

BETA_BOUNDS: tuple[float, float] = (1e-3, 10.0)
"""Search bounds of beta [-] in the numerical fits: perfectly separated stripes
(every record below some level survives, every record above fails) drive the
binomial MLE to beta -> 0; the fit then stops at the lower bound and says so
(:attr:`Fit.at_bound`)."""


@dataclass(frozen=True)
class Fit:
    """A fitted lognormal fragility: median ``theta`` [IM units], ``beta`` [-].

    ``n``: records (IDA) or runs (stripes) behind it; ``method``: how it was
    fitted; ``censored``: IDA records that never reached the limit state;
    ``at_bound``: beta is not identified: the maximum lies on a search bound
    of beta (:data:`BETA_BOUNDS`) or the stripes are perfectly separated
    (all-or-nothing, the supremum at beta -> 0);
    ``log_likelihood``: the maximised log-likelihood.
    """

    theta: float
    beta: float
    n: int
    method: str
    censored: int = 0
    at_bound: bool = False
    log_likelihood: float = float("nan")

    def probability(self, im: np.ndarray | float) -> np.ndarray:
        """P(LS | IM = im) = Phi(ln(im / theta) / beta); 0 at im <= 0."""
        x = np.asarray(im, dtype=float)
        with np.errstate(divide="ignore"):
            return norm.cdf(np.log(np.where(x > 0, x, 0.0) / self.theta) / self.beta)


def fragility(im: np.ndarray | float, theta: float, beta: float) -> np.ndarray:
    """P(LS | IM = im) of the lognormal fragility (theta [IM units], beta [-])."""
    return Fit(theta, beta, 0, "given").probability(im)


def _maximise(negll: Callable[[np.ndarray], float], start: np.ndarray) -> tuple[np.ndarray, bool]:
    """Minimise a negative log-likelihood over (ln theta, ln beta), beta bounded."""
    lo, hi = math.log(BETA_BOUNDS[0]), math.log(BETA_BOUNDS[1])
    start = np.array([start[0], min(max(start[1], lo), hi)])
    res = minimize(negll, start, method="L-BFGS-B", bounds=[(None, None), (lo, hi)])
    # polish with Nelder-Mead inside the bounds (L-BFGS-B's finite differences
    # can stop early on the flat likelihood of small samples)
    res2 = minimize(lambda p: negll(np.array([p[0], min(max(p[1], lo), hi)])), res.x,
                    method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-12,
                                                    "maxiter": 4000})
    x = np.array([res2.x[0], min(max(res2.x[1], lo), hi)])
    if negll(x) > negll(res.x):
        x = res.x
    at_bound = bool(np.isclose(x[1], lo, atol=1e-6) or np.isclose(x[1], hi, atol=1e-6))
    return x, at_bound


def fit_capacities(capacities: Sequence[float], censored_at: Sequence[float] = ()) -> Fit:
    """Lognormal fragility from IDA capacities by maximum likelihood (Baker 2015).

    Args:
        capacities: each record's capacity, the lowest intensity at which it
            reaches the limit state [IM units, > 0].
        censored_at: for each record that did not reach it, the largest
            intensity tried (its capacity is above that) [IM units, > 0].

    Without censoring: theta = exp(mean ln c), beta = std(ln c) with ddof = 0,
    the exact MLE. With censoring: the censored likelihood, numerically,
    started from the uncensored estimate. Raises ValueError with fewer than two
    capacities or a non-positive value.
    """
    c = np.asarray(capacities, dtype=float)
    m = np.asarray(censored_at, dtype=float)
    if c.size < 2:
        raise ValueError(f"need at least 2 records that reach the limit state, got {c.size}")
    if np.any(~np.isfinite(c)) or np.any(c <= 0) or np.any(~np.isfinite(m)) or np.any(m <= 0):
        raise ValueError("capacities and censoring intensities must be positive and finite")
    ln_c, ln_m = np.log(c), np.log(m)
    mu, sigma = float(np.mean(ln_c)), float(np.std(ln_c, ddof=0))

    def negll(p: np.ndarray) -> float:
        b = math.exp(p[1])
        z = (ln_c - p[0]) / b
        ll = float(np.sum(norm.logpdf(z) - p[1] - ln_c))
        if ln_m.size:
            ll += float(np.sum(norm.logsf((ln_m - p[0]) / b)))
        return -ll

    if ln_m.size == 0:
        if sigma == 0.0:
            raise ValueError("all capacities are equal: beta = 0, no lognormal fit")
        return Fit(math.exp(mu), sigma, int(c.size), "ida-mle", 0, False,
                   -negll(np.array([mu, math.log(sigma)])))
    x, at_bound = _maximise(negll, np.array([mu, math.log(max(sigma, 0.1))]))
    return Fit(math.exp(x[0]), math.exp(x[1]), int(c.size + m.size), "ida-mle-censored",
               int(m.size), at_bound, -negll(x))


def fit_stripes(levels: Sequence[float], n_runs: Sequence[int], n_exceed: Sequence[int]) -> Fit:
    """Lognormal fragility from multiple-stripe counts by binomial MLE (Baker 2015).

    Args:
        levels: intensities x_j [IM units, > 0].
        n_runs: records run at each level, n_j.
        n_exceed: of them, those that reached the limit state, z_j.

    Maximises sum_j z_j ln p_j + (n_j - z_j) ln(1 - p_j) over (ln theta, ln
    beta), p_j = Phi(ln(x_j/theta)/beta). Raises ValueError if no run or
    every run reaches the limit state (no finite median), or inputs mismatch.
    """
    x = np.asarray(levels, dtype=float)
    n = np.asarray(n_runs, dtype=float)
    z = np.asarray(n_exceed, dtype=float)
    if not (x.shape == n.shape == z.shape) or x.ndim != 1 or x.size == 0:
        raise ValueError("levels, run counts and exceedance counts must be equal-length lists")
    if np.any(x <= 0) or np.any(~np.isfinite(x)) or np.any(z < 0) or np.any(z > n):
        raise ValueError("levels must be positive and 0 <= exceedances <= runs")
    if z.sum() == 0:
        raise ValueError("no run reached the limit state: the median is above every level")
    if z.sum() == n.sum():
        raise ValueError("every run reached the limit state: the median is below every level")
    ln_x = np.log(x)

    def negll(p: np.ndarray) -> float:
        s = (ln_x - p[0]) / math.exp(p[1])
        return -float(np.sum(z * norm.logcdf(s) + (n - z) * norm.logsf(s)))

    frac = z / np.where(n > 0, n, 1)
    # start: the level where the empirical fraction crosses one half, beta 0.4
    mid = float(np.interp(0.5, np.maximum.accumulate(frac), ln_x)) if frac.max() >= 0.5 \
        else float(ln_x[-1])
    best, at_bound = _maximise(negll, np.array([mid, math.log(0.4)]))
    # perfectly separated data (every stripe all-or-nothing, the failures above
    # the survivals): the supremum is at beta -> 0, the optimizer stops anywhere
    # once the likelihood is 1 to rounding
    ones, zeros = x[(n > 0) & (z == n)], x[(n > 0) & (z == 0)]
    if ones.size + zeros.size == np.count_nonzero(n) and ones.min() > zeros.max(initial=0.0):
        at_bound = True
    return Fit(math.exp(best[0]), math.exp(best[1]), int(n.sum()), "stripes-binomial-mle",
               0, at_bound, -negll(best))


def empirical_ida(capacities: Sequence[float], n_records: int) -> tuple[np.ndarray, np.ndarray]:
    """Empirical fragility points of IDA capacities: (sorted c_i, i / n_records).

    ``n_records`` counts the censored records too, so the fractions stay below 1
    when some record never reached the limit state.
    """
    c = np.sort(np.asarray(capacities, dtype=float))
    return c, np.arange(1, c.size + 1) / n_records


def empirical_stripes(
    levels: Sequence[float], n_runs: Sequence[int], n_exceed: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Empirical fragility points of stripes: (x_j, z_j / n_j)."""
    return np.asarray(levels, dtype=float), np.asarray(n_exceed, float) / np.asarray(n_runs, float)


# --- hunt-and-fill -------------------------------------------------------------


@dataclass(frozen=True)
class HuntParams:
    """Hunt-and-fill settings, all in IM units (g for PGA and Sa(T1)).

    ``start``: first intensity x_0; ``step``: first increment s; ``growth``:
    how much each increment exceeds the previous one, g; ``resolution``: the
    final bracket's width at most; ``maximum``: highest intensity tried (a
    record still below the limit state there is censored at it).
    """

    start: float = 0.1
    step: float = 0.1
    growth: float = 0.05
    resolution: float = 0.02
    maximum: float = 10.0

    def check(self) -> None:
        """Raise ValueError unless every setting is positive, finite and consistent."""
        values = (self.start, self.step, self.growth, self.resolution, self.maximum)
        if not all(math.isfinite(v) for v in values):
            raise ValueError("hunt-and-fill settings must be finite")
        if self.start <= 0 or self.step <= 0 or self.resolution <= 0 or self.growth < 0:
            raise ValueError("hunt-and-fill start, step and resolution must be positive, "
                             "growth >= 0")
        if self.maximum < self.start:
            raise ValueError(f"hunt-and-fill maximum {self.maximum:g} is below its start "
                             f"{self.start:g}")

    def hunt_level(self, k: int) -> float:
        """x_k = x_0 + k s + g k (k - 1) / 2, capped at the maximum."""
        return min(self.start + k * self.step + self.growth * k * (k - 1) / 2, self.maximum)


class HuntFill:
    """Hunt-and-fill for one record as a state machine (ask :meth:`next_im`, :meth:`tell`).

    The hunt asks x_0, x_1, ... (:meth:`HuntParams.hunt_level`) until the
    limit state is reached or the maximum was tried without reaching it
    (censored). The fill bisects [lo, hi] (lo: highest intensity not reaching
    it, 0 before the first point, where the rig rests; hi: lowest reaching it)
    at (lo + hi) / 2 until hi - lo <= resolution. Then :attr:`capacity` = hi.
    """

    def __init__(self, params: HuntParams) -> None:
        """Start a hunt with ``params`` (checked)."""
        params.check()
        self.params = params
        self._k = 0
        self.lo = 0.0
        self.hi: float | None = None
        self.censored = False
        self.evaluations: list[tuple[float, bool]] = []

    @property
    def done(self) -> bool:
        """Whether the bracket is no wider than the resolution, or the hunt is censored."""
        if self.censored:
            return True
        return self.hi is not None and self.hi - self.lo <= self.params.resolution

    @property
    def capacity(self) -> float | None:
        """Lowest intensity found to reach the limit state (None while running or censored)."""
        return self.hi if self.done and not self.censored else None

    def next_im(self) -> float | None:
        """The next intensity to run, or None when done."""
        if self.done:
            return None
        if self.hi is None:
            return self.params.hunt_level(self._k)
        return (self.lo + self.hi) / 2

    def tell(self, im: float, exceeded: bool) -> None:
        """The verdict at ``im`` (must be the intensity :meth:`next_im` gave)."""
        expected = self.next_im()
        if expected is None or im != expected:
            raise ValueError(f"hunt-and-fill expected intensity {expected!r}, got {im!r}")
        self.evaluations.append((im, bool(exceeded)))
        if exceeded:
            self.hi = im
        else:
            self.lo = im
            if self.hi is None:
                if im >= self.params.maximum:
                    self.censored = True
                self._k += 1


@dataclass(frozen=True)
class HuntResult:
    """A finished hunt-and-fill.

    ``capacity``: None if censored at ``highest_tried``; ``evaluations``:
    (intensity, verdict) in order.
    """

    capacity: float | None
    highest_tried: float
    evaluations: tuple[tuple[float, bool], ...]


def hunt_and_fill(exceeds: Callable[[float], bool], params: HuntParams) -> HuntResult:
    """Run hunt-and-fill on ``exceeds(im) -> bool`` (see :class:`HuntFill`)."""
    state = HuntFill(params)
    while (im := state.next_im()) is not None:
        state.tell(im, bool(exceeds(im)))
    return HuntResult(state.capacity, max(x for x, _ in state.evaluations),
                      tuple(state.evaluations))
