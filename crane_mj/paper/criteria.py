"""The paper's four comparison criteria, one exact algorithm each (docs/criteria.md).

Inputs are SI channels sampled uniformly from the release: time [s], midspan
displacement [m], zeroed accelerations [m/s^2], the bounce flag. Outputs in the
units their names say (mm, m/s^2, s). Entry point: :func:`criteria`; the
accelerometer model: :func:`accelerometer`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import butter, sosfiltfilt

from crane_mj.rig import params as P

RISE_FRACTION = 0.1
"""Fraction of the record's total rise the bridge's running maximum must reach
before the first wave may end (criterion 1)."""
HALF_WAVE_FRACTION = 0.1
"""Fraction of max |a| a sample must reach to start the first half-wave
(criteria 2, 3)."""
MIN_SAMPLE_RATE_HZ = 5000.0
"""Slowest sample rate of an acceleration record [Hz]: above twice the contact
mode's 1.08 kHz (criteria 2, 3 agree to 0.01 % at 5, 10 and 20 kHz; see
tests/test_reference.py::test_criteria_converged_in_sample_rate)."""
MIN_SEPARATION_S = 0.005
"""Shortest separation counted as the trolley's flight (criterion 4) [s]:
about five periods of the contact mode, a twelfth of the measured 0.060 s."""
FILTER_ORDER = 4
"""Order of the accelerometer's Butterworth low-pass (criteria 2, 3)."""
PRE_RELEASE_PERIODS = 10.0
"""Length of the zero (at rest) extension before release, in periods of the
accelerometer's cutoff: long enough for the filter's transient to die out."""
_UNIFORM_RTOL = 1e-6


def _time_step(time_s: np.ndarray) -> float:
    """Sample interval [s] of a uniformly sampled, increasing time vector."""
    if time_s.ndim != 1 or time_s.size < 2:
        raise ValueError("time_s must be a 1-D array of at least 2 samples")
    if not np.all(np.isfinite(time_s)):
        raise ValueError("time_s contains non-finite values")
    steps = np.diff(time_s)
    dt = float(np.mean(steps))
    if dt <= 0.0 or np.max(np.abs(steps - dt)) > _UNIFORM_RTOL * dt:
        raise ValueError("time_s must be strictly increasing and uniformly sampled")
    return dt


def _channel(name: str, values: np.ndarray, size: int) -> np.ndarray:
    """``values`` as a finite float array of ``size`` samples."""
    a = np.asarray(values, dtype=float)
    if a.shape != (size,):
        raise ValueError(f"{name} has shape {a.shape}; expected ({size},) like time_s")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains non-finite values")
    return a


def _bounce(values: np.ndarray, size: int) -> np.ndarray:
    """``values`` as a boolean array of ``size`` samples."""
    b = np.asarray(values)
    if b.dtype != bool:
        raise ValueError(f"bounce must be a boolean array, got dtype {b.dtype}")
    if b.shape != (size,):
        raise ValueError(f"bounce has shape {b.shape}; expected ({size},) like time_s")
    return b


def bridge_first_wave_amplitude_mm(time_s: np.ndarray, bridge_m: np.ndarray) -> float:
    """Criterion 1: crest of the bridge's first wave above its held position [mm]."""
    t = np.asarray(time_s, dtype=float)
    _time_step(t)
    x = _channel("bridge_m", bridge_m, t.size)
    x0 = x[0]
    total_rise = float(np.max(x) - x0)
    if total_rise <= 0.0:
        return 0.0
    running_max = np.maximum.accumulate(x)
    risen = running_max - x0 >= RISE_FRACTION * total_rise
    fallen = np.flatnonzero(risen & (x < 0.5 * (x0 + running_max)))
    end = fallen[0] if fallen.size else x.size
    return float(np.max(x[:end]) - x0) * 1e3


def accelerometer(
    time_s: np.ndarray, acc: np.ndarray, cutoff_hz: float = P.ACCELEROMETER_CUTOFF_HZ
) -> np.ndarray:
    """The accelerometer channel [m/s^2] of a zeroed acceleration record ``acc`` [m/s^2].

    ``acc`` is 0 at rest; the channel is its zero-phase 4th-order Butterworth
    low-pass at ``cutoff_hz`` [Hz], with the record preceded by the held
    state's rest.
    """
    t = np.asarray(time_s, dtype=float)
    dt = _time_step(t)
    a = _channel("acc", acc, t.size)
    rate = 1.0 / dt
    if rate < MIN_SAMPLE_RATE_HZ * (1.0 - _UNIFORM_RTOL):
        raise ValueError(
            f"acceleration sampled at {rate:g} Hz; at least {MIN_SAMPLE_RATE_HZ:g} Hz is "
            "needed so that the stiff contact mode does not alias into the passband"
        )
    if not 0.0 < cutoff_hz < 0.5 * rate:
        raise ValueError(f"cutoff_hz={cutoff_hz} must lie in (0, {0.5 * rate}) Hz")
    sos = butter(FILTER_ORDER, cutoff_hz, btype="low", fs=1.0 / dt, output="sos")
    pre = math.ceil(PRE_RELEASE_PERIODS / (cutoff_hz * dt))
    padded = np.concatenate([np.zeros(pre), a])
    return sosfiltfilt(sos, padded)[pre:]


def amplitude_after_first_half_wave(acc: np.ndarray) -> float:
    """Criteria 2, 3: max |a| after the first half-wave of ``acc`` (same units).

    The first half-wave starts at the first sample with |a| >=
    HALF_WAVE_FRACTION x max |a| and ends at the first later sample whose sign
    is opposite to it or zero.
    """
    a = np.asarray(acc, dtype=float)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ValueError("acceleration must be a 1-D array of finite values")
    peak = float(np.max(np.abs(a))) if a.size else 0.0
    if peak == 0.0:
        raise ValueError("acceleration record is identically zero")
    start = int(np.flatnonzero(np.abs(a) >= HALF_WAVE_FRACTION * peak)[0])
    changed = np.flatnonzero(math.copysign(1.0, a[start]) * a[start:] <= 0.0)
    if changed.size == 0:
        raise ValueError("acceleration record never changes sign: no second half-wave")
    return float(np.max(np.abs(a[start + changed[0]:])))


def separations(time_s: np.ndarray, bounce: np.ndarray) -> list[tuple[float, float]]:
    """Separation intervals (start [s], end [s]): maximal runs of ``bounce``.

    Each runs from its first true sample to the first false one after it (one
    sample interval past the last sample if the record ends separated).
    """
    t = np.asarray(time_s, dtype=float)
    dt = _time_step(t)
    b = _bounce(bounce, t.size)
    edges = np.diff(np.concatenate([[False], b, [False]]).astype(np.int8))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    end_times = np.append(t, t[-1] + dt)
    return [(float(t[s]), float(end_times[e])) for s, e in zip(starts, ends, strict=True)]


def bounce_duration_s(time_s: np.ndarray, bounce: np.ndarray) -> float:
    """Criterion 4: duration of the first separation lasting at least MIN_SEPARATION_S [s].

    0.0 if there is none.
    """
    for start, end in separations(time_s, bounce):
        if end - start >= MIN_SEPARATION_S:
            return end - start
    return 0.0


def total_separation_s(time_s: np.ndarray, bounce: np.ndarray) -> float:
    """Total time the trolley spends separated, over all intervals [s]."""
    return float(sum(end - start for start, end in separations(time_s, bounce)))


def criteria(
    time_s: np.ndarray,
    bridge_m: np.ndarray,
    trolley_acc_m_s2: np.ndarray,
    weight_acc_m_s2: np.ndarray,
    bounce: np.ndarray,
) -> dict[str, float]:
    """The paper's four criteria of one record.

    Inputs: sample times [s] from the release, the bridge midspan displacement
    [m] (up positive), the zeroed trolley and weight accelerations [m/s^2],
    and the bounce channel (true while the trolley is off the bridge).
    """
    t = np.asarray(time_s, dtype=float)
    _time_step(t)
    trolley = _channel("trolley_acc_m_s2", trolley_acc_m_s2, t.size)
    weight = _channel("weight_acc_m_s2", weight_acc_m_s2, t.size)
    values = (
        bridge_first_wave_amplitude_mm(t, bridge_m),
        amplitude_after_first_half_wave(accelerometer(t, trolley)),
        amplitude_after_first_half_wave(accelerometer(t, weight)),
        bounce_duration_s(t, bounce),
    )
    return dict(zip(P.CRITERIA, values, strict=True))
