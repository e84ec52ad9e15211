"""The reference three-mass solver: statics, an exact linear solution, the
force laws, convergence, and the bounce."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy.linalg import expm, solve
from scipy.optimize import brentq

from crane_mj.paper import criteria, reference
from crane_mj.rig import cordlaw, identify, variants
from crane_mj.rig import params as P

G = P.GRAVITY_M_S2
M1 = identify.identified().m1_kg
C1 = identify.identified().c1_N_m
M2, M3 = P.TROLLEY_MASS_KG, P.WEIGHT_MASS_KG
CRITERIA_RATE_HZ = 10_000.0
"""Sample rate of the criteria checks: above criteria.MIN_SAMPLE_RATE_HZ."""


@cache
def _nonlinear_20khz() -> reference.ReferenceResult:
    """The nonlinear model at default tolerances, sampled at 20 kHz (shared)."""
    return reference.simulate("nonlinear", sample_rate_hz=20_000.0)


def _decimated_criteria(run: reference.ReferenceResult, step: int) -> dict[str, float]:
    s = slice(None, None, step)
    return criteria.criteria(run.time_s[s], run.bridge_m[s], run.trolley_acc_m_s2[s],
                            run.weight_acc_m_s2[s], run.bounce[s])


def test_variant_table() -> None:
    assert variants.VARIANTS == ("nonlinear", "linear-geometry", "linear-stiffness", "linear")
    flags = {n: (variants.get(n).one_sided_contact, variants.get(n).cord_law)
             for n in variants.VARIANTS}
    assert flags == {"nonlinear": (True, True), "linear-geometry": (False, True),
                     "linear-stiffness": (True, False), "linear": (False, False)}
    with pytest.raises(ValueError, match="unknown variant 'rigid'; allowed: nonlinear, "):
        variants.get("rigid")
    with pytest.raises(ValueError, match="unknown variant"):
        reference.simulate("rigid")


@pytest.mark.parametrize(
    "variant, x3_mm, tension_n",
    [("nonlinear", -211.6, 69.0426), ("linear-geometry", -211.6, 69.0426),
     ("linear-stiffness", -188.2, 80.852), ("linear", -188.2, 80.852)],
)
def test_paper_initial_conditions(variant: str, x3_mm: float, tension_n: float) -> None:
    """X1 = X2 = -69.3 mm, X3 as published, at rest; the contact at p = 0 is
    unloaded and the cord carries y(x0) x0 (law) or 680 N/m x 118.9 mm, so the
    first accelerations are (N - T)/m2 - g and T/m3 - g."""
    run = reference.simulate(variant, duration_s=0.002, sample_rate_hz=1000.0)
    assert run.bridge_m[0] == pytest.approx(-0.0693, abs=1e-15)
    assert run.trolley_m[0] == pytest.approx(-0.0693, abs=1e-15)
    assert run.weight_m[0] == pytest.approx(x3_mm * 1e-3, abs=1e-12)
    assert run.contact_force_n[0] == 0.0
    assert run.cord_tension_n[0] == pytest.approx(tension_n, rel=1e-5)
    assert run.trolley_acc_m_s2[0] == pytest.approx(-tension_n / M2 - G, rel=1e-5)
    assert run.weight_acc_m_s2[0] == pytest.approx(tension_n / M3 - G, rel=1e-5)


def test_switched_spring() -> None:
    """c(x) = C/pi atan(k x) + C/2: slope is d(c x)/dx; stiffness C deep in
    contact; the paper's smooth switch leaves an attraction C/(pi k) far apart."""
    c = P.CONTACT_STIFFNESS_N_M
    for x in (-3e-6, -1e-7, 0.0, 2e-7, 5e-6):
        h = 1e-12
        numeric = (reference.switched_spring(x + h, c)[0]
                   - reference.switched_spring(x - h, c)[0]) / (2 * h)
        assert reference.switched_spring(x, c)[1] == pytest.approx(numeric, rel=1e-5)
    assert reference.switched_spring(1e-3, c)[0] == pytest.approx(c * 1e-3, rel=1e-3)
    assert reference.switched_spring(-0.05, c)[0] == pytest.approx(-c / (math.pi * 1e6), rel=1e-4)
    assert reference.switched_spring(0.0, c) == (0.0, 0.5 * c)


@pytest.mark.parametrize("variant", variants.VARIANTS)
def test_force_laws(variant: str) -> None:
    """Each law's slope matches its force; the cord law and the linear cord
    give the tensions of their definitions on both sides of zero and of d."""
    contact, cord_law = reference.force_laws(variant)
    v = variants.get(variant)
    for x in (-0.03, -2e-6, 1e-6, 0.05, 0.09, 0.15):
        for law in (contact, cord_law):
            h = 1e-6 * abs(x)
            numeric = (law(x + h)[0] - law(x - h)[0]) / (2 * h)
            assert law(x)[1] == pytest.approx(numeric, rel=1e-5, abs=1e-6)
    for e in (-0.05, 0.05, 0.12):
        tension = cord_law(e)[0]
        if v.cord_law:
            law = cordlaw.CordLaw.from_params()
            slack = cordlaw.Mode.LAW_SLACK
            expected = float(law.tension_array(e, slack)) if v.one_sided_contact else \
                math.copysign(float(law.tension_array(abs(e), slack)), e)
        elif v.one_sided_contact:
            expected = reference.switched_spring(e, P.CORD_LINEAR_N_M)[0]
        else:
            expected = P.CORD_LINEAR_N_M * e
        assert tension == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_natural_frequencies() -> None:
    """Modes of the linear model: the stiff contact mode is the bridge against
    the trolley, sqrt(C2 (1/m1 + 1/m2)) / 2 pi, within 1 %; the two slow ones
    lie between the weight on its cord and the trolley-bridge on c1."""
    f = reference.natural_frequencies_hz()
    assert np.all(np.diff(f) > 0)
    contact = math.sqrt(P.CONTACT_STIFFNESS_N_M * (1 / M1 + 1 / M2)) / (2 * math.pi)
    assert f[2] == pytest.approx(contact, rel=0.01)
    cord_alone = math.sqrt(P.CORD_LINEAR_N_M / M3) / (2 * math.pi)
    bridge_trolley = math.sqrt(C1 / (M1 + M2)) / (2 * math.pi)
    assert f[0] < min(cord_alone, bridge_trolley) < max(cord_alone, bridge_trolley) < f[1]


def test_linear_matches_matrix_exponential() -> None:
    """Model 1 is linear: y(t) = y_s + expm(A t) (y0 - y_s) exactly, with
    A = [[0, I], [-M^-1 K, -M^-1 C]] and y_s the static state of M u'' + C u'
    + K u = -g M 1. Over 1 s the solver matches it to 1e-4 of each channel's
    range for the displacements and the accelerometer channels (observed:
    1e-7 and 1e-6), and to 1e-3 for the raw accelerations (observed 1.6e-4 for
    the trolley's, which carries the 1.08 kHz contact ringing, C2 p / m2, with
    an absolute error of p near atol)."""
    mass, damping, stiffness = reference.linear_system_matrices()
    a = np.block([[np.zeros((3, 3)), np.eye(3)],
                  [-solve(mass, stiffness), -solve(mass, damping)]])
    static = np.concatenate([solve(stiffness, -G * np.diag(mass)), np.zeros(3)])
    rate = 10_000.0
    run = reference.simulate("linear", duration_s=1.0, sample_rate_hz=rate)
    step = expm(a / rate)
    y = np.empty((run.time_s.size, 6))
    y[0] = reference.initial_state("linear") - static
    for i in range(1, y.shape[0]):
        y[i] = step @ y[i - 1]
    acc = y @ a.T  # the static state has zero acceleration
    y += static
    t = run.time_s
    checks = [
        (run.bridge_m, y[:, 0], 1e-4),
        (run.trolley_m, y[:, 1], 1e-4),
        (run.weight_m, y[:, 2], 1e-4),
        (criteria.accelerometer(t, run.trolley_acc_m_s2), criteria.accelerometer(t, acc[:, 4]),
         1e-4),
        (criteria.accelerometer(t, run.weight_acc_m_s2), criteria.accelerometer(t, acc[:, 5]),
         1e-4),
        (run.trolley_acc_m_s2, acc[:, 4], 1e-3),
        (run.weight_acc_m_s2, acc[:, 5], 1e-3),
    ]
    for got, exact, rel in checks:
        assert np.max(np.abs(got - exact)) <= rel * np.ptp(exact)


@pytest.mark.slow
def test_nonlinear_settles_to_hook_off_statics() -> None:
    """With the hook off, the static state carries the weight by the cord,
    y(e) e = m3 g (on the C3 branch: e = m3 g / C3 = 29.7 mm < d), the weight
    and trolley by the arctan contact, c(p) p = (m2 + m3) g, and all three
    by the bridge, c1 X1 = -(m1 + m2 + m3) g. The damped solution reaches it
    within 2 um after 25 s (slowest decay time about 1.9 s)."""
    tension = M3 * G
    elongation = tension / P.CORD_C3_N_M
    assert 0.0 < elongation < P.CORD_D_M
    load = (M2 + M3) * G
    penetration = brentq(
        lambda p: reference.switched_spring(p, P.CONTACT_STIFFNESS_N_M)[0] - load,
        0.0, 1e-3, xtol=1e-16,
    )
    x1 = -(M1 + M2 + M3) * G / C1
    x2 = x1 - penetration
    x3 = x2 - elongation
    run = reference.simulate("nonlinear", duration_s=25.0, sample_rate_hz=100.0)
    assert run.bridge_m[-1] == pytest.approx(x1, abs=2e-6)
    assert run.trolley_m[-1] == pytest.approx(x2, abs=2e-6)
    assert run.weight_m[-1] == pytest.approx(x3, abs=2e-6)
    assert run.contact_force_n[-1] == pytest.approx(load, rel=1e-3)
    assert run.cord_tension_n[-1] == pytest.approx(tension, rel=1e-3)
    assert abs(run.trolley_acc_m_s2[-1]) < 1e-2
    assert abs(run.weight_acc_m_s2[-1]) < 1e-2
    assert not run.bounce[-1]


@pytest.mark.slow
def test_nonlinear_trolley_bounces() -> None:
    """The one-sided contact opens: the trolley flies for well over 5 ms, and
    while apart the contact force is only the arctan switch's attraction,
    between -C2/(pi k) = -3.18 N and 0."""
    run = _nonlinear_20khz()
    start, end = next((s, e) for s, e in criteria.separations(run.time_s, run.bounce)
                      if e - s >= criteria.MIN_SEPARATION_S)
    assert end - start > 0.05
    apart = (run.time_s >= start) & (run.time_s < end)
    limit = P.CONTACT_STIFFNESS_N_M / (math.pi * P.SWITCH_K_1_M)
    assert np.all(run.contact_force_n[apart] < 0.0)
    assert np.all(run.contact_force_n[apart] > -limit)
    assert np.all(run.bridge_m[apart] < run.trolley_m[apart])


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["nonlinear", "linear-stiffness"])
def test_criteria_converged_in_tolerance(variant: str) -> None:
    """Each criterion of the one-sided models (the stiffest to integrate: the
    contact opens and closes) changes by less than 0.1 % with 10x tighter rtol
    and atol."""
    if variant == "nonlinear":
        default = _decimated_criteria(_nonlinear_20khz(), 2)
    else:
        default = _decimated_criteria(
            reference.simulate(variant, sample_rate_hz=CRITERIA_RATE_HZ), 1)
    tight = reference.simulate(variant, sample_rate_hz=CRITERIA_RATE_HZ,
                               rtol=reference.DEFAULT_RTOL / 10, atol=reference.DEFAULT_ATOL / 10)
    tighter = criteria.criteria(tight.time_s, tight.bridge_m, tight.trolley_acc_m_s2,
                               tight.weight_acc_m_s2, tight.bounce)
    for key, value in default.items():
        assert value == pytest.approx(tighter[key], rel=1e-3), key


def test_criteria_converged_in_sample_rate() -> None:
    """The same nonlinear run sampled at 5, 10 and 20 kHz gives the same
    criteria within 0.1 % (the bounce within one coarse sample): at
    criteria.MIN_SAMPLE_RATE_HZ the channels resolve the 1.08 kHz contact mode."""
    run = _nonlinear_20khz()
    assert 1.0 / (run.time_s[4] - run.time_s[0]) == pytest.approx(criteria.MIN_SAMPLE_RATE_HZ)
    finest = _decimated_criteria(run, 1)
    for step in (2, 4):
        coarse = _decimated_criteria(run, step)
        for key, value in finest.items():
            if key == "bounce_duration_s":
                assert coarse[key] == pytest.approx(value, abs=step / 20_000.0 + 1e-12)
            else:
                assert coarse[key] == pytest.approx(value, rel=1e-3), (step, key)
