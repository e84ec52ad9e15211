"""The suspension cord's stiffness law (Eq. 1 of the paper), in SI units.

Stiffness y(x) [N/m] as a function of the elongation x [m] beyond the natural
length, read as a secant: the cord force is F = y(x) * x.

    y(x) = a + b exp(-c x)   for x > d
         = C3                for 0 < x <= d
         = 0                 for x <= 0   (slack: a cord does not push)
"""

from __future__ import annotations

import math

import numpy as np

from crane_mj.rig import params as P


def stiffness(x: np.ndarray | float) -> np.ndarray:
    """Secant stiffness y(x) [N/m] of the cord law at elongation x [m]."""
    x = np.asarray(x, dtype=float)
    upper = P.CORD_A_N_M + P.CORD_B_N_M * np.exp(-P.CORD_C_1_M * x)
    return np.where(x > P.CORD_D_M, upper, np.where(x > 0.0, P.CORD_C3_N_M, 0.0))


def tension(x: np.ndarray | float) -> np.ndarray:
    """Cord tension F = y(x) x [N] at elongation x [m]; zero when slack."""
    x = np.asarray(x, dtype=float)
    return stiffness(x) * np.maximum(x, 0.0)


def tension_scalar(x: float) -> float:
    """Scalar :func:`tension` for the per-step callback (no numpy overhead)."""
    if x <= 0.0:
        return 0.0
    if x <= P.CORD_D_M:
        return P.CORD_C3_N_M * x
    return (P.CORD_A_N_M + P.CORD_B_N_M * math.exp(-P.CORD_C_1_M * x)) * x


def equivalent_linear_stiffness() -> float:
    """The paper's physical linearization: mean of C3 and y(x0) at the law's held
    elongation x0 = 142.3 mm [N/m]. The paper rounds it to 0.68 N/mm.
    """
    return 0.5 * (float(stiffness(P.HELD_CORD_ELONGATION_LAW_M)) + P.CORD_C3_N_M)
