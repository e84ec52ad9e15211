"""The modal (distributed-bridge) reference: beam theory, its Jacobian, an exact
linear solution, and the convergence of the nonlinear criteria in the number
of modes."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from scipy.linalg import expm, solve

from crane_mj.paper import criteria, modal_reference, reference
from crane_mj.rig import identify, variants
from crane_mj.rig import params as P

EI = identify.identified().EI_N_m2
L = P.SPAN_M
G = P.GRAVITY_M_S2


def _criteria(r: reference.ReferenceResult) -> dict[str, float]:
    return criteria.criteria(r.time_s, r.bridge_m, r.trolley_acc_m_s2, r.weight_acc_m_s2,
                            r.bounce)


@cache
def _nonlinear_criteria(modes: int) -> dict[str, float]:
    """Criteria of the nonlinear model over 0.8 s: all four are fixed by then
    (the trolley's amplitude is reached at the second landing, 0.59 s; for
    K = 1 and 2 the values equal those of 3 s runs within 1e-7)."""
    return _criteria(modal_reference.simulate("nonlinear", 0.8, modes=modes))


def test_modes_and_modal_properties() -> None:
    """Odd modes only, s_n = sin(n pi/2), modal mass m_b/2, and the bare
    beam's frequencies f_n = (n pi/L)^2 sqrt(EI/(rho A))/(2 pi): f_1 is
    identify's first bending frequency and f_n = n^2 f_1."""
    b = modal_reference.beam(8)
    assert b.modes.tolist() == [1, 3, 5, 7, 9, 11, 13, 15]
    assert np.allclose(b.midspan, np.sin(b.modes * math.pi / 2), atol=1e-15)
    assert b.modal_mass_kg == pytest.approx(P.BRIDGE_MASS_KG / 2, rel=1e-15)
    rho_a = P.BRIDGE_MASS_KG / L
    exact = (b.modes * math.pi / L) ** 2 * math.sqrt(EI / rho_a) / (2 * math.pi)
    assert np.allclose(b.frequencies_hz(), exact, rtol=1e-12, atol=0.0)
    assert b.frequencies_hz()[0] == pytest.approx(identify.first_bending_frequency_hz(EI),
                                                  rel=1e-12)
    assert np.allclose(b.frequencies_hz(), b.modes**2 * b.frequencies_hz()[0], rtol=1e-12)
    with pytest.raises(ValueError, match="at least 1"):
        modal_reference.beam(0)
    with pytest.raises(ValueError, match="unknown switch"):
        modal_reference.simulate("nonlinear", 0.01, modes=1, switch="soft")


def test_midspan_point_load_statics_converge() -> None:
    """Midspan deflection under a midspan point load P (no self-weight): with K
    modes exactly the partial sum of 2 P L^3/(n^4 pi^4 EI) over odd n <= 2K-1,
    rising monotonically to P L^3/(48 EI): 1.45 % short for K = 1 (1 - 96/pi^4),
    0.0040 % for K = 8 (measured; bound 0.005 %). The shape is the exact elastic line at
    quarter span too, P x (3 L^2 - 4 x^2)/(48 EI) at x = L/4, within 0.001 %
    for K = 8 (measured 0.00032 %)."""
    load = 80.0
    exact = load * L**3 / (48 * EI)
    errors = []
    for k in range(1, 9):
        b = modal_reference.beam(k)
        q = b.static_coordinates(load, self_weight=False)
        partial = sum(2 * load * L**3 / (n**4 * math.pi**4 * EI) for n in range(1, 2 * k, 2))
        assert -b.midspan_m(q) == pytest.approx(partial, rel=1e-12)
        errors.append(1.0 - partial / exact)
    assert errors[0] == pytest.approx(1 - 96 / math.pi**4, rel=1e-12)
    assert np.all(np.diff(errors) < 0) and errors[-1] > 0
    assert errors[-1] < 5e-5
    x = L / 4
    quarter = load * x * (3 * L**2 - 4 * x**2) / (48 * EI)
    assert -float(b.shape(x, q)) == pytest.approx(quarter, rel=1e-5)
    assert float(b.shape(0.0, q)) == pytest.approx(0.0, abs=1e-15)


def test_self_weight_statics_converge() -> None:
    """Self-weight alone: midspan deflection 5 m_b g L^3/(384 EI) within
    1e-6 for K = 8 (measured 4.5e-7: the series of 4 m_b g L^3/(n^5 pi^5 EI)
    converges fast)."""
    b = modal_reference.beam(8)
    q = b.static_coordinates(0.0, self_weight=True)
    exact = 5 * P.BRIDGE_MASS_KG * G * L**3 / (384 * EI)
    assert -b.midspan_m(q) == pytest.approx(exact, rel=1e-6)


@pytest.mark.parametrize("variant", variants.VARIANTS)
def test_initial_state(variant: str) -> None:
    """X1(0) = -69.3 mm exactly, X2, X3 the lumped reference's, at rest; the
    bridge in the static shape of the held loads (unscaled: its midspan is
    static_midspan_m, measured 1.0087 (cord law) and 1.1399 (linear cord)
    times 69.3 mm for K = 5)."""
    k = 5
    b = modal_reference.beam(k)
    y = modal_reference.initial_state(variant, k)
    lumped = reference.initial_state(variant)
    assert b.midspan_m(y[:k]) == pytest.approx(-P.HELD_BRIDGE_DEFLECTION_M, rel=1e-14)
    assert y[k:k + 2] == pytest.approx(lumped[1:3], abs=1e-15)
    assert np.all(y[k + 2:] == 0.0)
    raw = modal_reference.initial_state(variant, k, scale_to_paper=False)
    static = b.static_coordinates(modal_reference.held_point_load_N(variant))
    assert raw[:k] == pytest.approx(static, rel=1e-14)
    assert np.allclose(y[:k] / raw[:k], y[0] / raw[0], rtol=1e-13)
    ratio = modal_reference.static_midspan_m(variant, k) / -P.HELD_BRIDGE_DEFLECTION_M
    expected = 1.0087 if variants.get(variant).cord_law else 1.1399
    assert ratio == pytest.approx(expected, abs=2e-4)


def test_static_EI_starts_static_at_paper_deflection() -> None:
    """With static_EI_N_m2 (measured 1.0087 x the identified EI for K = 8) the
    unscaled held shape with the cord law deflects exactly 69.3 mm, so scaling
    leaves it unchanged."""
    k = 8
    ei = modal_reference.static_EI_N_m2(k)
    assert ei / EI == pytest.approx(1.0087, abs=2e-4)
    assert modal_reference.static_midspan_m("nonlinear", k, ei) == pytest.approx(
        -P.HELD_BRIDGE_DEFLECTION_M, rel=1e-13)
    raw = modal_reference.initial_state("nonlinear", k, scale_to_paper=False, EI_N_m2=ei)
    scaled = modal_reference.initial_state("nonlinear", k, EI_N_m2=ei)
    assert raw == pytest.approx(scaled, rel=1e-12, abs=1e-18)
    assert modal_reference.beam(k, ei).EI_N_m2 == ei


@pytest.mark.parametrize("p_mm", [0.01, -0.01])
def test_jacobian_matches_finite_differences(p_mm: float) -> None:
    """The analytic Jacobian equals central differences of the right-hand side
    (within 1e-6 of each column's scale; measured 1.9e-7 and 3.2e-7), in
    contact and in separation."""
    k = 3
    rng = np.random.default_rng(1)
    y = modal_reference.initial_state("nonlinear", k)
    y[k + 2:] = rng.normal(scale=0.1, size=k + 2)
    b = modal_reference.beam(k)
    y[k] = b.midspan_m(y[:k]) - p_mm * 1e-3
    y[k + 1] = y[k] - 0.12
    rhs, jac = modal_reference._system("nonlinear", b)
    j = jac(0.0, y)
    for i in range(y.size):
        h = 1e-9 if i < k + 2 else 1e-6
        e = np.zeros_like(y)
        e[i] = h
        column = (rhs(0.0, y + e) - rhs(0.0, y - e)) / (2 * h)
        scale = max(np.max(np.abs(column)), 1.0)
        assert np.max(np.abs(column - j[:, i])) <= 1e-6 * scale, i


def test_rhs_at_linear_statics_is_zero() -> None:
    """The right-hand side vanishes at the static state of the linear model's
    matrices (hook off): the two are written independently."""
    k = 5
    mass, _, stiffness, force = modal_reference.linear_system_matrices(k)
    u = solve(stiffness, force)
    rhs, _ = modal_reference._system("linear", modal_reference.beam(k))
    acc = rhs(0.0, np.concatenate([u, np.zeros(k + 2)]))
    assert np.max(np.abs(acc)) < 1e-8
    # and the whole load (beam, trolley, weight) goes to the supports
    assert -force.sum() == pytest.approx(
        (P.TROLLEY_MASS_KG + P.WEIGHT_MASS_KG) * G
        + P.BRIDGE_MASS_KG * G * sum(2 / (n * math.pi) for n in range(1, 2 * k, 2)), rel=1e-12)
    assert np.all(np.diag(mass) > 0)


@pytest.mark.slow
def test_linear_matches_matrix_exponential() -> None:
    """The linear model with K = 2 modes is y(t) = y_s + expm(A t)(y0 - y_s)
    with A from linear_system_matrices. Over 0.3 s at 5 kHz the solver matches
    it to 3e-9 of each channel's range for the midspan, trolley and weight
    positions (measured 1.5e-9, 2.7e-10, 5e-12), 6e-9 for the weight's
    acceleration (measured 3.7e-9) and 1.2e-5 for the trolley's raw
    acceleration with its 1 kHz contact ringing (measured 7.4e-6)."""
    k = 2
    mass, damping, stiffness, force = modal_reference.linear_system_matrices(k)
    dof = k + 2
    a = np.block([[np.zeros((dof, dof)), np.eye(dof)],
                  [-solve(mass, stiffness), -solve(mass, damping)]])
    static = np.concatenate([solve(stiffness, force), np.zeros(dof)])
    rate = 5000.0
    run = modal_reference.simulate("linear", duration_s=0.3, modes=k, sample_rate_hz=rate)
    step = expm(a / rate)
    y = np.empty((run.time_s.size, 2 * dof))
    y[0] = modal_reference.initial_state("linear", k) - static
    for i in range(1, y.shape[0]):
        y[i] = step @ y[i - 1]
    acc = y @ a.T
    y += static
    s = modal_reference.beam(k).midspan
    checks = [
        (run.bridge_m, y[:, :k] @ s, 3e-9),
        (run.trolley_m, y[:, k], 3e-9),
        (run.weight_m, y[:, k + 1], 3e-9),
        (run.weight_acc_m_s2, acc[:, dof + k + 1], 6e-9),
        (run.trolley_acc_m_s2, acc[:, dof + k], 1.2e-5),
    ]
    for got, exact, rel in checks:
        assert np.max(np.abs(got - exact)) <= rel * np.ptp(exact)


K8_NONLINEAR = (79.318, 21.381, 17.581, 0.1532)
"""The nonlinear model's criteria with K = 8 modes (benchmarks/distributed_bridge.py;
the same to 1e-5 over 1 s and 3 s). Measured for K = 3, 4, 5, 6, 12 over 1 s:
bridge 79.31-79.36 mm, trolley 21.33-21.47 m/s^2, weight 17.548-17.576 m/s^2,
bounce 0.1512-0.1542 s: from K = 3 on the trolley amplitude and the bounce
wander by +-0.4 % and +-1.5 ms without a trend (the higher modes ring at
every landing), the bridge and weight are converged to 0.1 %."""


@pytest.mark.slow
def test_nonlinear_criteria_converge_in_modes() -> None:
    """The nonlinear model's criteria for K = 1 and 2 approach the K = 8 values:
    measured deviations from K8_NONLINEAR for K = 1 / K = 2: bridge -0.21 % /
    +0.02 %, trolley +3.7 % / +2.0 %, weight -0.44 % / -0.14 %, bounce
    -1.0 ms / +1.6 ms; the bounds are those plus a margin."""
    c1, c2 = (_nonlinear_criteria(k) for k in (1, 2))
    k8 = dict(zip(P.CRITERIA, K8_NONLINEAR, strict=True))
    bridge, trolley, weight, bounce = P.CRITERIA
    for c, rel_bridge, rel_trolley, rel_weight, abs_bounce in (
        (c1, 2.5e-3, 0.043, 5.5e-3, 0.0015),
        (c2, 0.6e-3, 0.024, 2.0e-3, 0.002),
    ):
        assert c[bridge] == pytest.approx(k8[bridge], rel=rel_bridge)
        assert c[trolley] == pytest.approx(k8[trolley], rel=rel_trolley)
        assert c[weight] == pytest.approx(k8[weight], rel=rel_weight)
        assert c[bounce] == pytest.approx(k8[bounce], abs=abs_bounce)
    for key in (bridge, trolley, weight):
        assert abs(c2[key] - k8[key]) < abs(c1[key] - k8[key]), key


@pytest.mark.slow
def test_one_mode_close_to_lumped() -> None:
    """K = 1 differs from the lumped model only in its bridge coefficients
    (m_b/2 vs 17/35 m_b, pi^4/2 vs 48 EI/L^3, 2/pi vs 17/35 self-weight):
    the linear model's criteria agree within the measured deviations
    (modal vs lumped: bridge -0.58 %, trolley -1.8 %, weight +0.40 %, bounce
    +1.2 ms of 81.0 ms) plus a margin."""
    lumped = _criteria(reference.simulate("linear", 0.5))
    modal = _criteria(modal_reference.simulate("linear", 0.5, modes=1))
    bridge, trolley, weight, bounce = P.CRITERIA
    assert modal[bridge] == pytest.approx(lumped[bridge], rel=0.008)
    assert modal[trolley] == pytest.approx(lumped[trolley], rel=0.022)
    assert modal[weight] == pytest.approx(lumped[weight], rel=0.006)
    assert modal[bounce] == pytest.approx(lumped[bounce], abs=0.0016)
    # and they do differ: K = 1 is not the lumped model
    assert modal[bridge] != pytest.approx(lumped[bridge], rel=1e-3)
