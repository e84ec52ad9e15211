"""Identification of the bridge's bending stiffness EI, and the chain's statics.

The paper gives neither the bridge's stiffness c1 nor its modal mass m1. The
held state before release is static, so the bridge carries its own weight, the
trolley's weight and the cord tension at the law's held elongation (142.3 mm)
with 69.3 mm of midspan deflection. EI is the value for which the
geometrically exact static equilibrium of the replica's hinged chain (pin and
roller, no horizontal reaction, loads vertical) has exactly that deflection.
Then, by Euler-Bernoulli beam theory, c1 = 48 EI / L^3 (midspan point
stiffness) and m1 = 17/35 of the bridge mass (Rayleigh's estimate with the
static deflection shape), the pair the lumped reference model uses.

Published numbers used to fit: 69.3 mm, 142.3 mm, the cord law, the masses.
Nothing in the dynamic comparison table is used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from crane_mj.rig import cordlaw
from crane_mj.rig.rigparams import PAPER, RigParams


@dataclass(frozen=True)
class ChainStatics:
    """Static equilibrium of the bridge chain.

    ``phi``: absolute slope angle of each segment [rad], positive downward
    along +x (equal to a MuJoCo hinge angle about +y); ``nodes_x``,
    ``nodes_z``: joint positions [m]; ``midspan_deflection_m``: downward
    deflection of the middle segment's centre [m], positive down.
    """

    phi: np.ndarray
    nodes_x: np.ndarray
    nodes_z: np.ndarray
    midspan_deflection_m: float

    @property
    def hinge_angles(self) -> np.ndarray:
        """MuJoCo joint angles: the pin's absolute angle, then relative ones."""
        return np.concatenate([[self.phi[0]], np.diff(self.phi)])


def chain_statics(
    EI: float,
    point_load_N: float,
    rig: RigParams = PAPER,
    self_weight: bool = True,
    tol: float = 1e-13,
) -> ChainStatics:
    """Geometrically exact statics of a pinned-roller chain of rigid segments.

    Joints between segments are rotational springs k = EI / l; the pin carries
    no moment; the roller lets the far end slide along x, so the reactions are
    vertical. Loads: ``point_load_N`` downward at the middle segment's centre,
    and the bridge's weight at each segment's centre if ``self_weight``; the
    chain, span and masses are ``rig``'s. Solved by fixed-point iteration on the
    deformed load positions.
    """
    n = rig.segments
    length = rig.span_m / n
    k = EI / length
    # the segments' weights at their centres, and the point load at x = L/2 in the
    # world: the trolley is held there by the guide ropes while the bridge's
    # midspan shifts a few mm towards the pin as it bends
    loads = np.append(np.full(n, rig.bridge_mass_kg * rig.gravity_m_s2 / n if self_weight else 0.0),
                      point_load_N)
    phi = np.zeros(n)
    for _ in range(200):
        nodes_x = np.concatenate([[0.0], np.cumsum(length * np.cos(phi))])
        centres_x = np.append(0.5 * (nodes_x[:-1] + nodes_x[1:]), rig.span_m / 2)
        span = nodes_x[-1]
        reaction_a = float(np.sum(loads * (span - centres_x)) / span)
        xj = nodes_x[1:-1]
        # sagging moment at each interior joint from the loads on its left
        left = centres_x[None, :] < xj[:, None]
        moment = reaction_a * xj - np.sum(
            np.where(left, loads[None, :] * (xj[:, None] - centres_x[None, :]), 0.0), axis=1
        )
        relative = -moment / k
        shape = np.concatenate([[0.0], np.cumsum(relative)])
        phi0 = phi[0]
        for _ in range(50):  # Newton on the roller condition sum(l sin phi) = 0
            f = np.sum(np.sin(phi0 + shape))
            df = np.sum(np.cos(phi0 + shape))
            step = f / df
            phi0 -= step
            if abs(step) < 1e-16:
                break
        new_phi = phi0 + shape
        done = np.max(np.abs(new_phi - phi)) < tol
        phi = new_phi
        if done:
            break
    else:
        raise RuntimeError("chain statics did not converge")
    nodes_x = np.concatenate([[0.0], np.cumsum(length * np.cos(phi))])
    nodes_z = np.concatenate([[0.0], np.cumsum(-length * np.sin(phi))])
    mid = n // 2
    deflection = -0.5 * (nodes_z[mid] + nodes_z[mid + 1])
    return ChainStatics(phi, nodes_x, nodes_z, float(deflection))


def _law_tension_N(elongation_m: float, rig: RigParams) -> float:
    """Tension [N] of the rig's cord law (Eq. 1, slack below zero) at elongation [m]."""
    law = cordlaw.CordLaw.from_params(rig)
    return float(law.tension_array(elongation_m, cordlaw.Mode.LAW_SLACK))


def held_cord_tension_N(rig: RigParams = PAPER) -> float:
    """Cord tension of ``rig``'s held state [N]: the cord law at the held elongation."""
    return _law_tension_N(rig.held_cord_elongation_law_m, rig)


def held_point_load_N(cord_tension_N: float, rig: RigParams = PAPER) -> float:
    """Downward load on the bridge at midspan: trolley weight plus cord tension [N]."""
    return rig.trolley_mass_kg * rig.gravity_m_s2 + cord_tension_N


def beam_theory_EI(rig: RigParams = PAPER) -> float:
    """EI [N m^2] from linear Euler-Bernoulli theory of the held state.

    Midspan deflection P L^3/(48 EI) + 5 w L^4/(384 EI). The starting guess of the
    exact identification, and the comparison for its geometric nonlinearity.
    """
    load = held_point_load_N(_law_tension_N(rig.held_cord_elongation_law_m, rig), rig)
    weight = rig.bridge_mass_kg * rig.gravity_m_s2
    deflection = _required(rig.held_bridge_deflection_m)
    return rig.span_m**3 * (load / 48.0 + 5.0 * weight / 384.0) / deflection


def _required(deflection_m: float | None) -> float:
    if deflection_m is None:
        raise ValueError("the rig gives EI, not the held deflection to identify it from")
    return deflection_m


@dataclass(frozen=True)
class Identified:
    """Identified bridge parameters (SI).

    ``EI_N_m2``: the bar's own, identified on the converged chain of
    :data:`BAR_SEGMENTS` (or the rig's, if it gives EI); ``c1_N_m`` = 48 EI / L^3
    and ``m1_kg`` from it, the lumped reference's. ``chain_EI_N_m2``: the
    replica's chain of the rig's own segments, identified to the same held
    deflection, so that every chain holds as the bar does.
    ``held_bridge_deflection_m``: the held state's midspan deflection, the
    rig's own or, for a rig that gives EI, the bar's statics under it.
    """

    EI_N_m2: float
    c1_N_m: float
    m1_kg: float
    held_cord_tension_N: float
    held_bridge_deflection_m: float
    chain_EI_N_m2: float


BAR_SEGMENTS = 201
"""Segments of the chain that stands for the continuous bar when its own EI is
identified: its EI is within 0.002 % of a chain of 401 (tests/test_beam.py), so
the lumped reference's c1 is a property of the bar, not of the replica's chain."""


def _chain_EI(rig: RigParams, load_N: float, held_m: float) -> float:
    """EI [N m^2] for which ``rig``'s chain deflects ``held_m`` [m] under the held load."""
    EI = beam_theory_EI(rig.replace(held_bridge_deflection_m=held_m))
    for _ in range(100):
        ratio = chain_statics(EI, load_N, rig).midspan_deflection_m / held_m
        EI *= ratio
        if abs(ratio - 1.0) < 1e-12:
            return EI
    raise RuntimeError("EI identification did not converge")


@cache
def identified(rig: RigParams = PAPER) -> Identified:
    """Identify EI so that the bar in the held state deflects as measured (69.3 mm).

    The bar is the chain of :data:`BAR_SEGMENTS`; the replica's chain of the
    rig's segments gets its own EI for the same deflection. A rig that gives EI
    keeps it as the bar's, and its held deflection is the bar's under it.
    """
    tension = held_cord_tension_N(rig)
    load = held_point_load_N(tension, rig)
    bar = rig.replace(segments=BAR_SEGMENTS)
    if rig.EI_N_m2 is not None:
        EI = rig.EI_N_m2
        held = chain_statics(EI, load, bar).midspan_deflection_m
    else:
        held = _required(rig.held_bridge_deflection_m)
        EI = _chain_EI(bar, load, held)
    chain_EI = EI if rig.segments == BAR_SEGMENTS else _chain_EI(rig, load, held)
    c1 = 48.0 * EI / rig.span_m**3
    m1 = 17.0 / 35.0 * rig.bridge_mass_kg
    return Identified(EI, c1, m1, tension, held, chain_EI)


def first_bending_frequency_hz(EI: float, rig: RigParams = PAPER) -> float:
    """First bending frequency of ``rig``'s bare simply supported beam [Hz].

    (pi^2/L^2) sqrt(EI/(rho A)) / (2 pi).
    """
    rho_a = rig.bridge_mass_kg / rig.span_m
    return math.pi / (2.0 * rig.span_m**2) * math.sqrt(EI / rho_a)


def free_hanging_cord_elongation_m(rig: RigParams = PAPER) -> float:
    """Static cord elongation with the hook off: tension equals the weight's weight [m]."""
    from scipy.optimize import brentq

    target = rig.weight_mass_kg * rig.gravity_m_s2
    return float(brentq(lambda x: _law_tension_N(x, rig) - target, 1e-9, 1.0, xtol=1e-15))
