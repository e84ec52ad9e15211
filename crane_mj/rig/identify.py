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
from crane_mj.rig import params as P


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
    segments: int | None = None,
    self_weight: bool = True,
    tol: float = 1e-13,
) -> ChainStatics:
    """Geometrically exact statics of a pinned-roller chain of rigid segments.

    Joints between segments are rotational springs k = EI / l; the pin carries
    no moment; the roller lets the far end slide along x, so the reactions are
    vertical. Loads: ``point_load_N`` downward at the middle segment's centre,
    and the bridge's weight at each segment's centre if ``self_weight``.
    Solved by fixed-point iteration on the deformed load positions.
    """
    n = segments or P.SEGMENTS
    length = P.SPAN_M / n
    k = EI / length
    # the segments' weights at their centres, and the point load at x = L/2 in the
    # world: the trolley is held there by the guide ropes while the bridge's
    # midspan shifts a few mm towards the pin as it bends
    loads = np.append(np.full(n, P.BRIDGE_MASS_KG * P.GRAVITY_M_S2 / n if self_weight else 0.0),
                      point_load_N)
    phi = np.zeros(n)
    for _ in range(200):
        nodes_x = np.concatenate([[0.0], np.cumsum(length * np.cos(phi))])
        centres_x = np.append(0.5 * (nodes_x[:-1] + nodes_x[1:]), P.SPAN_M / 2)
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


def _law_tension_N(elongation_m: float) -> float:
    """Tension [N] of the rig's cord law (Eq. 1, slack below zero) at elongation [m]."""
    return float(cordlaw.CordLaw.from_params().tension_array(elongation_m, cordlaw.Mode.LAW_SLACK))


def held_point_load_N(cord_tension_N: float) -> float:
    """Downward load on the bridge at midspan: trolley weight plus cord tension [N]."""
    return P.TROLLEY_MASS_KG * P.GRAVITY_M_S2 + cord_tension_N


def beam_theory_EI() -> float:
    """EI [N m^2] from linear Euler-Bernoulli theory of the held state.

    Midspan deflection P L^3/(48 EI) + 5 w L^4/(384 EI). The starting guess of the
    exact identification, and the comparison for its geometric nonlinearity.
    """
    load = held_point_load_N(_law_tension_N(P.HELD_CORD_ELONGATION_LAW_M))
    weight = P.BRIDGE_MASS_KG * P.GRAVITY_M_S2
    return P.SPAN_M**3 * (load / 48.0 + 5.0 * weight / 384.0) / P.HELD_BRIDGE_DEFLECTION_M


@dataclass(frozen=True)
class Identified:
    """Identified bridge parameters (SI)."""

    EI_N_m2: float
    c1_N_m: float
    m1_kg: float
    held_cord_tension_N: float


@cache
def identified(segments: int | None = None) -> Identified:
    """Identify EI so that the chain's held state deflects exactly 69.3 mm."""
    tension = _law_tension_N(P.HELD_CORD_ELONGATION_LAW_M)
    load = held_point_load_N(tension)
    EI = beam_theory_EI()
    for _ in range(100):
        deflection = chain_statics(EI, load, segments or P.SEGMENTS).midspan_deflection_m
        ratio = deflection / P.HELD_BRIDGE_DEFLECTION_M
        EI *= ratio
        if abs(ratio - 1.0) < 1e-12:
            break
    else:
        raise RuntimeError("EI identification did not converge")
    c1 = 48.0 * EI / P.SPAN_M**3
    m1 = 17.0 / 35.0 * P.BRIDGE_MASS_KG
    return Identified(EI, c1, m1, tension)


def first_bending_frequency_hz(EI: float) -> float:
    """First bending frequency of the bare simply supported beam [Hz].

    (pi^2/L^2) sqrt(EI/(rho A)) / (2 pi).
    """
    rho_a = P.BRIDGE_MASS_KG / P.SPAN_M
    return math.pi / (2.0 * P.SPAN_M**2) * math.sqrt(EI / rho_a)


def free_hanging_cord_elongation_m() -> float:
    """Static cord elongation with the hook off: tension equals the weight's weight [m]."""
    from scipy.optimize import brentq

    target = P.WEIGHT_MASS_KG * P.GRAVITY_M_S2
    return float(brentq(lambda x: _law_tension_N(x) - target, 1e-9, 1.0, xtol=1e-15))
