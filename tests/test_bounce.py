"""The optional model terms of crane_mj.paper.effects and the (c1, m1) map of
benchmarks/bounce_map.py: each term at zero adds nothing, each does what its
physics says, and the map's reported fit is its least-squares point
(docs/bounce.md)."""

from __future__ import annotations

import math
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from crane_mj.paper import effects, reference
from crane_mj.rig import identify
from crane_mj.rig import params as P

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
import bounce_effects  # noqa: E402
import bounce_map  # noqa: E402

M1 = identify.identified().m1_kg
C1 = identify.identified().c1_N_m
M2 = P.TROLLEY_MASS_KG
RNG = np.random.default_rng(20160)
STATES = np.column_stack([
    RNG.uniform(-0.08, 0.02, 40),
    RNG.uniform(-0.08, 0.03, 40),
    RNG.uniform(-0.25, 0.05, 40),
    RNG.uniform(-2.0, 2.0, (40, 3)),
])
"""Random states [m, m/s]: the contact closed and open, the cord taut and slack."""
STATES[:10, 1] = STATES[:10, 0] - RNG.uniform(0.0, 2e-5, 10)  # in contact, within 20 um


def _zero_terms() -> list[reference.ExtraForce]:
    return [effects.rope_friction(0.0), effects.cord_damping(0.0), effects.contact_damping(1.0),
            effects.support_damping(0.0), effects.support_friction(0.0)]


def test_terms_at_zero_add_exactly_nothing() -> None:
    for term in _zero_terms() + [effects.combined(*_zero_terms())]:
        for y in STATES:
            assert np.all(term.force(y) == 0.0)
            assert np.all(term.jacobian(y) == 0.0)
    assert effects.support_compliance_bridge(0.0) == (C1, M1)


def test_reference_with_zero_terms_is_bit_identical() -> None:
    """The hook off, on with every term at zero, and the identified bridge
    passed explicitly: the same numbers, bit for bit, over the first 60 ms
    (the contact closed and ringing, the cord taut)."""
    runs = [reference.simulate("nonlinear", 0.06),
            reference.simulate("nonlinear", 0.06, extra=effects.combined(*_zero_terms()),
                               bridge=effects.support_compliance_bridge(0.0))]
    for name in ("bridge_m", "trolley_m", "weight_m", "trolley_acc_m_s2", "weight_acc_m_s2"):
        assert np.array_equal(getattr(runs[0], name), getattr(runs[1], name)), name


def test_jacobian_by_differences() -> None:
    """The central-difference Jacobian of the rope friction against its exact
    derivative -F/v_reg sech^2(v/v_reg), within 1e-5 relative."""
    force = 3.0
    term = effects.rope_friction(force)
    v_reg = effects.FRICTION_SPEED_M_S
    for v in (-2e-3, -1e-4, 0.0, 5e-4, 3e-3):
        y = np.array([0.0, 0.0, 0.0, 0.0, v, 0.0])
        exact = -force / v_reg / math.cosh(v / v_reg) ** 2
        jac = term.jacobian(y)
        assert jac[1, 4] == pytest.approx(exact, rel=1e-5)
        assert np.count_nonzero(jac) == 1


def test_rope_friction_opposes_the_trolley() -> None:
    term = effects.rope_friction(2.5)
    for v, expected in ((0.3, -2.5), (-0.3, 2.5)):
        f = term.force(np.array([0.0, 0.0, 0.0, 0.1, v, -0.2]))
        assert f == pytest.approx([0.0, expected, 0.0], abs=1e-12)


def test_cord_damper_tension_only() -> None:
    """Slack cord: no force; taut and lengthening: it adds c e'; retracting
    fast: it takes the tension down to zero, never below."""
    term = effects.cord_damping(0.3)
    c = effects.cord_damping_kg_s(0.3)
    assert c == pytest.approx(0.3 * math.sqrt(680.0 * 2.63), rel=1e-12)
    _, law = reference.force_laws("nonlinear")
    slack = np.array([0.0, -0.10, -0.09, 0.0, 1.0, -1.0])
    assert np.all(term.force(slack) == 0.0)
    taut = np.array([0.0, -0.05, -0.15, 0.0, 0.2, -0.3])
    assert term.force(taut) == pytest.approx([0.0, -0.5 * c, 0.5 * c], rel=1e-12)
    retracting = np.array([0.0, -0.05, -0.15, 0.0, -20.0, 20.0])
    tension = law(0.10)[0]
    assert term.force(retracting) == pytest.approx([0.0, tension, -tension], rel=1e-12)


def _impact_restitution(restitution: float) -> float:
    """Measured restitution of the trolley landing on the bridge at 0.5 m/s:
    the two masses alone, the paper's contact law (arctan switch) plus the
    contact damper, the relative speed at the moment the contact opens."""
    contact, _ = reference.force_laws("nonlinear")
    term = effects.contact_damping(restitution)

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        n = contact(y[0] - y[1])[0]
        d = term.force(np.array([y[0], y[1], 0.0, y[2], y[3], 0.0]))
        return [y[2], y[3], (-n + d[0]) / M1, (n + d[1]) / M2]

    def opens(_t: float, y: np.ndarray) -> float:
        return y[0] - y[1] + 1e-9

    opens.terminal, opens.direction = True, -1.0
    sol = solve_ivp(rhs, (0.0, 0.01), [0.0, -1e-9, 0.0, -0.5], method="Radau", rtol=1e-10,
                    atol=1e-13, events=opens)
    v = sol.y_events[0][0]
    return (v[3] - v[2]) / 0.5


@pytest.mark.parametrize("nominal, measured", [(1.0, 1.0), (0.8, 0.808), (0.5, 0.551),
                                               (0.3, 0.398)])
def test_contact_damping_restitution(nominal: float, measured: float) -> None:
    """The linear spring-dashpot formula for c gives, with the paper's contact
    law, a restitution a little above the nominal one: the no-pull clamp lets
    the contact open before the spring is unloaded (measured, within 0.01)."""
    assert _impact_restitution(nominal) == pytest.approx(measured, abs=0.01)


def test_support_compliance_mass() -> None:
    """Rayleigh's mass with a share s of the static deflection in the supports:
    17/35 m at s = 0, m at s = 1, rising in between; c1 unchanged."""
    shares = np.linspace(0.0, 1.0, 11)
    masses = [effects.support_compliance_bridge(s)[1] for s in shares]
    assert masses[0] == pytest.approx(17.0 / 35.0 * P.BRIDGE_MASS_KG, rel=1e-15)
    assert masses[-1] == pytest.approx(P.BRIDGE_MASS_KG, rel=1e-15)
    assert np.all(np.diff(masses) > 0.0)
    assert {effects.support_compliance_bridge(s)[0] for s in shares} == {C1}
    with pytest.raises(ValueError, match="share 1.5 must lie in"):
        effects.support_compliance_bridge(1.5)


def test_support_friction_vanishes_with_the_roller_travel() -> None:
    """The roller slides by 2.4 X1^2/L: no friction force at X1 = 0, and at
    X1 = -69.3 mm mu R 4.8 |X1|/L with R the half bridge weight plus half the contact force."""
    term = effects.support_friction(0.2)
    assert np.all(term.force(np.array([0.0, 1e-3, 0.0, 1.0, 0.0, 0.0])) == 0.0)
    x1 = -0.0693
    p = 7e-6
    n = reference.force_laws("nonlinear")[0](p)[0]
    reaction = 0.5 * (P.BRIDGE_MASS_KG * P.GRAVITY_M_S2 + n)
    f = term.force(np.array([x1, x1 - p, 0.0, 0.5, 0.5, 0.0]))
    assert f[0] == pytest.approx(-0.2 * reaction * 4.8 * abs(x1) / P.SPAN_M, rel=1e-9)


def test_map_best_is_the_least_squares_point() -> None:
    """best_on_grid is the argmin of the summed squared relative errors, and
    the misfit is zero exactly at the target."""
    target = P.PUBLISHED_NONLINEAR_MODEL
    goal = np.array([target[k] for k in P.CRITERIA])
    values = goal * (1.0 + RNG.uniform(-0.5, 0.5, (6, 5, 4)))
    values[4, 1] = goal * np.array([1.01, 0.99, 1.02, 0.98])
    cost = [[sum(((values[i, j, k] - goal[k]) / goal[k]) ** 2 for k in range(4))
             for j in range(5)] for i in range(6)]
    assert bounce_map.best_on_grid(values, target) == (4, 1)
    assert np.unravel_index(np.argmin(cost), (6, 5)) == (4, 1)
    assert bounce_map.misfit(goal, target) == 0.0


@cache
def _criteria(effect: str, value: float) -> tuple[float, ...]:
    """The nonlinear reference's criteria over 1 s (all four are settled by
    then: benchmarks/bounce_map.py checks 1 s against 3 s) with one effect."""
    kwargs = bounce_effects.model({effect: value})
    values = effects.run_criteria("nonlinear", duration_s=1.0, **kwargs)
    return tuple(values[k] for k in P.CRITERIA)


DEFAULT = ("rope_friction", 0.0)
MEASURED = {
    ("rope_friction", 4.0): (79.51, 17.56, 15.63, 0.1416),
    ("cord_damping", 0.2): (76.79, 13.33, 12.17, 0.1128),
    ("restitution", 0.3): (79.77, 21.71, 17.56, 0.1540),
    ("support_compliance", 0.4): (80.83, 20.28, 17.49, 0.1508),
    ("support_damping", 0.05): (76.77, 19.35, 16.31, 0.1408),
    ("support_friction", 0.3): (80.38, 17.43, 17.49, 0.1604),
}
"""Criteria measured by benchmarks/bounce_effects.py (bridge [mm], trolley and
weight [m/s^2], first flight [s]); without effects: 79.77, 21.65, 17.52, 0.154."""


@pytest.mark.slow
@pytest.mark.parametrize("key", list(MEASURED), ids=lambda k: f"{k[0]}={k[1]:g}")
def test_effect_moves_the_criteria_as_measured(key: tuple[str, float]) -> None:
    """Each effect's criteria as measured (0.5 %, the flight within 1 ms)."""
    got = _criteria(*key)
    for value, measured in zip(got[:3], MEASURED[key][:3], strict=True):
        assert value == pytest.approx(measured, rel=5e-3)
    assert got[3] == pytest.approx(MEASURED[key][3], abs=1e-3)


@pytest.mark.slow
def test_effect_directions() -> None:
    """The physics of each term, against the reference without effects:
    - the cord's damper dissipates the weight's throw, so the cord stays taut
      longer and pulls the trolley down at take-off: a much shorter flight and
      a much smaller weight acceleration;
    - the ropes' friction brakes the trolley's rise: a shorter flight, smaller
      accelerations, the same bridge (within 1 %);
    - the impact's restitution acts at landings only: the first flight and
      the bridge's first wave do not move (1 ms, 0.1 %);
    - the supports' dashpot lowers the bridge's first wave;
    - the roller's friction grows with X1^2 and vanishes at take-off: the flight
      does not shorten, the trolley's acceleration falls."""
    base = _criteria(*DEFAULT)
    cord = _criteria("cord_damping", 0.2)
    assert cord[2] < 0.75 * base[2] and cord[3] < base[3] - 0.03
    rope = _criteria("rope_friction", 4.0)
    assert rope[3] < base[3] - 0.008 and rope[1] < base[1] and rope[2] < base[2]
    assert rope[0] == pytest.approx(base[0], rel=0.01)
    impact = _criteria("restitution", 0.3)
    assert impact[3] == pytest.approx(base[3], abs=1e-3)
    assert impact[0] == pytest.approx(base[0], rel=1e-3)
    supports = _criteria("support_damping", 0.05)
    assert supports[0] < 0.97 * base[0]
    roller = _criteria("support_friction", 0.3)
    assert roller[3] > base[3] and roller[1] < base[1]


MAP_FIT = (0.25 * 2.0**2.625, 0.25 * 2.0**3.625)
"""The (c1, m1) scales (1.542, 3.084) of a local least-squares fit to the paper's
model column on the fine steps of benchmarks/bounce_map.py (its global best is
at the map's edge, m1 x 4, on the same flat valley: docs/bounce.md), and its
criteria."""
MAP_FIT_CRITERIA = (72.27, 20.99, 16.00, 0.0646)


@pytest.mark.slow
def test_map_fit_is_the_local_least_squares_point() -> None:
    """The reported fit beats its four neighbours one fine step (16^(1/32))
    away, and has the criteria the benchmark reported (0.5 %, 1 ms)."""
    step = 16.0 ** (1.0 / 32.0)
    target = P.PUBLISHED_NONLINEAR_MODEL
    fit = bounce_map.criteria_at(MAP_FIT)
    for value, reported in zip(fit[:3], MAP_FIT_CRITERIA[:3], strict=True):
        assert value == pytest.approx(reported, rel=5e-3)
    assert fit[3] == pytest.approx(MAP_FIT_CRITERIA[3], abs=1e-3)
    cost = bounce_map.misfit(fit, target)
    for dc, dm in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        neighbour = bounce_map.criteria_at((MAP_FIT[0] * step**dc, MAP_FIT[1] * step**dm))
        assert cost < bounce_map.misfit(neighbour, target), (dc, dm)
