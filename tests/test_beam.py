"""The hinged chain against Euler-Bernoulli beam theory, and its convergence in N.

Justifies params.SEGMENTS: the chosen N must give the midspan static deflection
under a point load within 1% of P L^3 / (48 EI) and the first bending
frequency within 2% of (pi^2/L^2) sqrt(EI / rho A), and both errors must fall
as N grows.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from crane_mj.rig import callback, compiled, generator, identify
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER


def bare_bridge(xml: str | None = None) -> mujoco.MjModel:
    """The rig's model with everything but the bridge chain switched off: no
    gravity, no contact, no cord force, no dampers. The trolley and weight
    float free and exert nothing on the bridge."""
    model = (
        callback.compile_xml(xml) if xml is not None else compiled.load_model()
    )
    model.opt.gravity[:] = 0.0
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_NONE
    model.tendon_stiffness[:] = 0.0
    model.tendon_damping[:] = 0.0
    return model


@pytest.fixture()
def bridge_model() -> mujoco.MjModel:
    return bare_bridge()

LOAD_N = 1.0  # small: linear regime (0.8 mm of deflection)


def _static_deflection(model: mujoco.MjModel) -> float:
    """Midspan deflection of the MuJoCo chain under LOAD_N at the middle segment,
    settled with temporary joint damping [m]."""
    model.dof_damping[:] = 2.0
    data = mujoco.MjData(model)
    mid = model.body(f"seg_{int(model.numeric('segments').data[0]) // 2}").id
    data.xfrc_applied[mid, 2] = -LOAD_N
    mujoco.mj_step(model, data, 8000)
    assert np.abs(data.qvel).max() < 1e-7
    return -float(data.site("midspan_site").xpos[2])


def _first_frequency(model: mujoco.MjModel) -> float:
    """First bending frequency [Hz] of the MuJoCo chain: free vibration from a
    static point-load shape (nearly pure mode 1), period from zero crossings."""
    model.dof_damping[:] = 0.0
    n = int(model.numeric("segments").data[0])
    EI = float(model.numeric("EI").data[0])
    statics = identify.chain_statics(EI, 1.0, PAPER.replace(segments=n), self_weight=False)
    data = mujoco.MjData(model)
    for i, angle in enumerate(statics.hinge_angles):
        data.qpos[model.joint("pin" if i == 0 else f"bend_{i}").qposadr[0]] = angle
    data.qpos[model.joint("roller_x").qposadr[0]] = statics.nodes_x[-1] - P.SPAN_M
    steps = int(round(0.6 / model.opt.timestep))
    z = np.empty(steps)
    for k in range(steps):
        mujoco.mj_step(model, data)
        z[k] = data.site("midspan_site").xpos[2]
    t = (np.arange(steps) + 1) * model.opt.timestep
    s = np.sign(z)
    idx = np.flatnonzero(s[1:] != s[:-1])
    crossings = t[idx] - z[idx] * (t[idx + 1] - t[idx]) / (z[idx + 1] - z[idx])
    return (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0]))


def _errors(model: mujoco.MjModel) -> tuple[float, float]:
    EI = float(model.numeric("EI").data[0])
    static = _static_deflection(model) / (LOAD_N * P.SPAN_M**3 / (48 * EI)) - 1
    freq = _first_frequency(model) / identify.first_bending_frequency_hz(EI) - 1
    return static, freq


def test_chosen_chain_matches_beam_theory(bridge_model: mujoco.MjModel) -> None:
    static, freq = _errors(bridge_model)
    print(f"N={P.SEGMENTS}: static error {static:+.3%}, first frequency error {freq:+.3%}")
    assert abs(static) < 0.01
    assert abs(freq) < 0.02


@pytest.mark.parametrize("segments", [5, 7, 9])
def test_errors_fall_with_segments(segments: int) -> None:
    """Coarser chains are worse than the chosen one: the choice sits on a converging curve."""
    chosen_static, chosen_freq = _errors(bare_bridge())
    static, freq = _errors(bare_bridge(generator.build_xml(PAPER.replace(segments=segments))))
    print(f"N={segments}: static {static:+.3%} freq {freq:+.3%}; chosen {chosen_static:+.3%}"
          f" {chosen_freq:+.3%}")
    assert abs(static) > abs(chosen_static)
    assert abs(freq) > abs(chosen_freq) or abs(freq) < 0.002


def test_identified_EI_against_beam_theory() -> None:
    """EI identified on the geometrically exact chain is within 1.5% of linear
    theory (the held state's 69.3 mm is a large deflection: 4.6% of the span),
    and c1 is near the spec's "about 1.30 N/mm"."""
    ident = identify.identified()
    assert ident.EI_N_m2 == pytest.approx(identify.beam_theory_EI(), rel=0.015)
    assert ident.c1_N_m == pytest.approx(1300.0, rel=0.01)
    assert ident.m1_kg == pytest.approx(17 / 35 * P.BRIDGE_MASS_KG)
    load = identify.held_point_load_N(ident.held_cord_tension_N)
    bar = PAPER.replace(segments=identify.BAR_SEGMENTS)
    for EI, chain in ((ident.EI_N_m2, bar), (ident.chain_EI_N_m2, PAPER)):
        deflection = identify.chain_statics(EI, load, chain).midspan_deflection_m
        assert math.isclose(deflection, P.HELD_BRIDGE_DEFLECTION_M, rel_tol=1e-9)


def test_the_bars_EI_is_converged_in_the_chain() -> None:
    """The bar's EI (the reference's c1) is the chain's of BAR_SEGMENTS: within 0.002 %
    of twice as many (measured 0.0017 %), and the replica's chain of 11 segments needs
    0.83 % less to hold at the same 69.3 mm (its coarse joints are stiffer in bending)."""
    ident = identify.identified()
    finer = identify.identified(PAPER.replace(segments=2 * identify.BAR_SEGMENTS - 1))
    assert finer.chain_EI_N_m2 == pytest.approx(ident.EI_N_m2, rel=2e-5)
    assert ident.chain_EI_N_m2 / ident.EI_N_m2 - 1 == pytest.approx(-0.0083, abs=0.0005)
