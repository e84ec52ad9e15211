"""The four comparison criteria on synthetic signals with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crane_mj.paper import criteria
from crane_mj.rig import params as P
from crane_mj.rig import registry

RATE_HZ = 10_000.0


def _time(duration_s: float = 1.0, rate_hz: float = RATE_HZ) -> np.ndarray:
    return np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz


def _damped_trough_start(t: np.ndarray, amp: float, omega: float, sigma: float) -> np.ndarray:
    """x(t) = -amp exp(-sigma t) cos(omega t): starts at its trough, at rest-ish."""
    return -amp * np.exp(-sigma * t) * np.cos(omega * t)


def _first_crest(amp: float, omega: float, sigma: float) -> float:
    """Exact first maximum of :func:`_damped_trough_start`: x' = 0 at
    tan(omega t) = -sigma/omega, i.e. omega t = pi - atan(sigma/omega)."""
    t_star = (math.pi - math.atan(sigma / omega)) / omega
    return -amp * math.exp(-sigma * t_star) * math.cos(omega * t_star)


def test_bridge_amplitude_of_damped_sine() -> None:
    """Crest of the first wave minus x0, for a damped cosine from its trough.
    Sampling error of a maximum: amp (omega dt)^2 / 2 ~ 1e-7 relative."""
    t = _time(3.0)
    amp, omega, sigma = 0.04, 2 * math.pi * 2.0, 1.5
    x = -0.0693 + _damped_trough_start(t, amp, omega, sigma)
    expected_mm = (_first_crest(amp, omega, sigma) + amp) * 1e3
    got = criteria.bridge_first_wave_amplitude_mm(t, x)
    assert got == pytest.approx(expected_mm, rel=1e-6)


def test_bridge_amplitude_takes_first_wave_not_largest() -> None:
    """A growing oscillation: the later crests are higher, the first one counts."""
    t = _time(3.0)
    amp, omega = 0.01, 2 * math.pi * 2.0
    x = -amp * (1.0 + t) * np.cos(omega * t)
    first = np.max(x[t < 0.5]) - x[0]
    assert np.max(x) - x[0] > 2 * first
    assert criteria.bridge_first_wave_amplitude_mm(t, x) == pytest.approx(first * 1e3, rel=1e-12)


def test_bridge_amplitude_robust_to_ripple_and_initial_sag() -> None:
    """A first sag of 2 mm (as the linear-cord models show) and 1 kHz ripple of
    5 um at release neither end the wave early nor move the crest by more than
    the ripple."""
    t = _time(2.0)
    amp, omega, sigma = 0.04, 2 * math.pi * 2.0, 1.5
    sag = np.where(t < 0.05, -0.002 * np.sin(math.pi * t / 0.05), 0.0)
    ripple = 5e-6 * np.sin(2 * math.pi * 1000.0 * t) * np.exp(-t / 0.1)
    x = _damped_trough_start(t, amp, omega, sigma) + sag + ripple
    expected_mm = (_first_crest(amp, omega, sigma) + amp) * 1e3
    assert criteria.bridge_first_wave_amplitude_mm(t, x) == pytest.approx(expected_mm, abs=6e-3)


def test_bridge_amplitude_zero_without_rise() -> None:
    t = _time(1.0)
    assert criteria.bridge_first_wave_amplitude_mm(t, -0.01 * t) == 0.0


def test_accelerometer_passband_stopband_and_zero_phase() -> None:
    """4th-order Butterworth applied forward and backward: |H|^2 = 1/(1 + (f/fc)^8).
    5 Hz passes with gain 1 - 5e-9 and no lag; 500 Hz is cut by 1e-8."""
    t = _time(2.0)
    low = np.sin(2 * math.pi * 5.0 * t)
    high = np.sin(2 * math.pi * 500.0 * t)
    inner = (t > 0.5) & (t < 1.5)  # away from the start and the record's end
    filtered_low = criteria.accelerometer(t, low)
    assert np.max(np.abs(filtered_low[inner] - low[inner])) < 1e-4
    assert np.max(np.abs(criteria.accelerometer(t, high)[inner])) < 1e-6


def test_accelerometer_sees_rest_before_release() -> None:
    """A step at release (rest before, 1 after): the zero-phase filter of the
    zero-extended record reads half the step at t = 0 and the full step later."""
    t = _time(1.0)
    filtered = criteria.accelerometer(t, np.ones_like(t))
    assert filtered[0] == pytest.approx(0.5, abs=0.01)
    assert filtered[t > 0.2] == pytest.approx(1.0, abs=1e-6)


def test_accelerometer_rejects_aliasing_rate() -> None:
    """At 1 kHz the rig's 1.08 kHz contact mode aliases into the passband."""
    t = _time(1.0, rate_hz=1000.0)
    with pytest.raises(ValueError, match="aliases|alias"):
        criteria.accelerometer(t, np.sin(t))


def _half_waves(t: np.ndarray) -> np.ndarray:
    """+30 m/s^2 half-sine over [0, 0.1) s, then a 5 Hz sine of amplitude 12
    starting negative; peaks fall on samples."""
    first = 30.0 * np.sin(2 * math.pi * 5.0 * t)
    rest = -12.0 * np.sin(2 * math.pi * 5.0 * (t - 0.1))
    return np.where(t < 0.1, first, rest)


def test_amplitude_excludes_first_half_wave() -> None:
    t = _time(1.0)
    assert criteria.amplitude_after_first_half_wave(_half_waves(t)) == pytest.approx(12.0, 1e-12)


def test_amplitude_ignores_insignificant_lead_in() -> None:
    """A -0.2 m/s^2 lead-in of 6 ms (below 10 % of the peak) is no half-wave."""
    t = _time(1.0)
    lead = 0.006
    a = np.where(t < lead, -0.2, _half_waves(t - lead))
    assert criteria.amplitude_after_first_half_wave(a) == pytest.approx(12.0, 1e-12)


def test_amplitude_needs_a_second_half_wave() -> None:
    with pytest.raises(ValueError, match="never changes sign"):
        criteria.amplitude_after_first_half_wave(np.linspace(1.0, 2.0, 50))
    with pytest.raises(ValueError, match="identically zero"):
        criteria.amplitude_after_first_half_wave(np.zeros(50))


def _bounce(t: np.ndarray, intervals: list[tuple[float, float]]) -> np.ndarray:
    b = np.zeros(t.size, dtype=bool)
    for start, end in intervals:
        b |= (t >= start - 1e-9) & (t < end - 1e-9)
    return b


def test_bounce_first_flight_skips_lift_off_chatter() -> None:
    """Hops of 0.3 ms (as the contact mode makes at lift-off), the flight
    [0.2, 0.26) s, then landing hops of 4 ms; sampled at 10 kHz."""
    t = _time(1.0)
    hops = [(0.1990, 0.1993), (0.1996, 0.1999)]
    flight = (0.2000, 0.2600)
    landing = [(0.2610, 0.2650), (0.2660, 0.2700)]
    b = _bounce(t, hops + [flight] + landing)
    found = criteria.separations(t, b)
    assert len(found) == 5
    assert found[2] == pytest.approx(flight, abs=1e-12)
    assert criteria.bounce_duration_s(t, b) == pytest.approx(0.060, abs=1e-12)
    assert criteria.total_separation_s(t, b) == pytest.approx(0.0686, abs=1e-12)


def test_bounce_resolution_one_sample_and_record_end() -> None:
    """At 1 kHz the duration is a whole number of samples; a flight still on at
    the record's end ends one sample past its last sample."""
    t = _time(1.0, rate_hz=1000.0)
    assert criteria.bounce_duration_s(t, _bounce(t, [(0.2003, 0.2651)])) == pytest.approx(0.065)
    b = _bounce(t, [(0.95, 2.0)])
    assert criteria.separations(t, b) == [pytest.approx((0.95, 1.001))]
    assert criteria.bounce_duration_s(t, b) == pytest.approx(0.051)


def test_bounce_none() -> None:
    t = _time(1.0)
    b = np.zeros(t.size, dtype=bool)
    assert criteria.separations(t, b) == []
    assert criteria.bounce_duration_s(t, b) == 0.0
    assert criteria.total_separation_s(t, b) == 0.0


def test_criteria_on_synthetic_record() -> None:
    """All four at once on slow signals (2.5 Hz), which the accelerometer passes
    within 1e-6: the known crest, the known second-half-wave amplitude, the
    known flight."""
    t = _time(2.0)
    amp, omega, sigma = 0.04, 2 * math.pi * 2.0, 1.5
    x = _damped_trough_start(t, amp, omega, sigma)
    trolley = np.where(t < 0.2, 30.0 * np.sin(2 * math.pi * 2.5 * t),
                       -12.0 * np.sin(2 * math.pi * 2.5 * (t - 0.2)) * np.exp(-(t - 0.2)))
    weight = 16.0 * np.cos(2 * math.pi * 2.5 * t) * np.exp(-t)
    c = criteria.criteria(t, x, trolley, weight, _bounce(t, [(0.2, 0.26)]))
    assert set(c) == {
        "bridge_displacement_amplitude_mm",
        "trolley_acceleration_amplitude_m_s2",
        "weight_acceleration_amplitude_m_s2",
        "bounce_duration_s",
    }
    assert c["bridge_displacement_amplitude_mm"] == pytest.approx(
        (_first_crest(amp, omega, sigma) + amp) * 1e3, rel=1e-6)
    expected_trolley = float(np.max(np.abs(trolley[t >= 0.2])))
    assert c["trolley_acceleration_amplitude_m_s2"] == pytest.approx(expected_trolley, rel=2e-3)
    # weight: starts positive, first sign change at t = 0.1 s; the next extreme,
    # the trough, is the crest of -16 exp(-t) cos(omega t)
    expected_weight = _first_crest(16.0, 2 * math.pi * 2.5, 1.0)
    assert c["weight_acceleration_amplitude_m_s2"] == pytest.approx(expected_weight, rel=2e-3)
    assert c["bounce_duration_s"] == pytest.approx(0.060, abs=1e-12)


def test_cutoff_is_the_project_constant() -> None:
    assert P.ACCELEROMETER_CUTOFF_HZ == 50.0
    assert any(p.key == "accelerometer_cutoff_Hz" for p in registry.registry())


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda d: d.update(bridge_m=d["bridge_m"][:-1]), "shape"),
        (lambda d: d["trolley_acc_m_s2"].__setitem__(3, np.nan), "non-finite"),
        (lambda d: d["weight_acc_m_s2"].__setitem__(3, np.inf), "non-finite"),
        (lambda d: d.update(bounce=d["bounce"].astype(float)), "boolean"),
        (lambda d: d.update(bounce=d["bounce"][:-2]), "shape"),
        (lambda d: d["time_s"].__setitem__(5, d["time_s"][5] + 3e-5), "uniformly"),
        (lambda d: d["time_s"].__setitem__(0, np.nan), "non-finite"),
    ],
)
def test_criteria_reject_bad_input(change, message: str) -> None:
    t = _time(0.5)
    data = {
        "time_s": t.copy(),
        "bridge_m": np.sin(5 * t),
        "trolley_acc_m_s2": np.sin(20 * t),
        "weight_acc_m_s2": np.cos(20 * t),
        "bounce": t > 0.2,
    }
    change(data)
    with pytest.raises(ValueError, match=message):
        criteria.criteria(**data)
