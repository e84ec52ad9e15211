"""The suspension cord's force law, in SI units: Eq. 1 of the paper and the linear cord.

Elongation x [m] beyond the natural length; the law's stiffness y(x) [N/m] is
read as a secant, the cord force being F = y(x) x:

    y(x) = a + b exp(-c x)   for x > d
         = C3                for 0 < x <= d
         = 0                 for x <= 0   (slack: a cord does not push)

The linear cord of the linearized models is F = k x. :class:`Mode` picks one
of the four cord laws of the paper's variants. This module is the only place
that evaluates them, and the only one that knows the layout of the ``cord_law``
actuator's ``biasprm``, where a model carries its law: the generator writes it
(:meth:`CordLaw.biasprm`), the callback (:func:`bias_tension`) and the recorded
channels (:func:`tension_in_model`) read it.

Entry points: :class:`CordLaw` (``from_params``, ``from_model``; scalar
``tension``/``slope`` for per-step and solver use, ``tension_array``/
``slope_array`` for channels), :class:`Mode`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

import mujoco
import numpy as np

from crane_mj.rig.rigparams import PAPER, RigParams
from crane_mj.rig.variants import Variant

ACTUATOR = "cord_law"
"""Name of the cord actuator whose ``biasprm`` holds the law."""

# biasprm layout: [rest length, mode, a, b, c, d, C3, k]
_REST, _MODE = 0, 1
_CONSTANTS = slice(2, 8)


class Mode(IntEnum):
    """The cord law of each of the paper's variants (its value is stored in ``biasprm``)."""

    LAW_SLACK = 1
    """Eq. 1, zero when slack ("nonlinear", model 4)."""
    LAW_ABSOLUTE = 2
    """Eq. 1 on |x|, F = y(|x|) x: the cord pushes in compression ("linear-geometry", model 2)."""
    LINEAR_SLACK = 3
    """k x when stretched, zero when slack ("linear-stiffness", model 3)."""
    LINEAR_BOTH = 4
    """k x both ways ("linear", model 1)."""

    @classmethod
    def of(cls, variant: Variant) -> Mode:
        """The cord law of ``variant``: one-sided with a one-sided contact."""
        if variant.cord_law:
            return cls.LAW_SLACK if variant.one_sided_contact else cls.LAW_ABSOLUTE
        return cls.LINEAR_SLACK if variant.one_sided_contact else cls.LINEAR_BOTH

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> Mode:
        """The mode a compiled model's cord actuator is set to."""
        return cls(int(model.actuator_biasprm[model.actuator(ACTUATOR).id, _MODE]))

    def write(self, model: mujoco.MjModel) -> None:
        """Set a compiled model's cord actuator to this mode (in place)."""
        model.actuator_biasprm[model.actuator(ACTUATOR).id, _MODE] = float(self)


Scalar = Callable[[float, float, float, float, float, float, float], float]
"""(x, a, b, c, d, C3, k) -> tension [N] or slope [N/m]."""


def _law(x: float, a: float, b: float, c: float, d: float, c3: float) -> float:
    """y(x) x [N] of Eq. 1 at elongation x >= 0 [m]."""
    if x <= d:
        return c3 * x
    return (a + b * math.exp(-c * x)) * x


def _law_slope(x: float, a: float, b: float, c: float, d: float, c3: float) -> float:
    """d(y(x) x)/dx [N/m] of Eq. 1; zero when slack."""
    if x <= 0.0:
        return 0.0
    if x <= d:
        return c3
    decay = math.exp(-c * x)
    return a + b * decay * (1.0 - c * x)


def _t_law_slack(x: float, a: float, b: float, c: float, d: float, c3: float, _k: float) -> float:
    return _law(x, a, b, c, d, c3) if x > 0.0 else 0.0


def _t_law_absolute(
    x: float, a: float, b: float, c: float, d: float, c3: float, _k: float
) -> float:
    return math.copysign(_law(abs(x), a, b, c, d, c3), x)


def _t_linear_slack(
    x: float, _a: float, _b: float, _c: float, _d: float, _c3: float, k: float
) -> float:
    return k * x if x > 0.0 else 0.0


def _t_linear_both(
    x: float, _a: float, _b: float, _c: float, _d: float, _c3: float, k: float
) -> float:
    return k * x


def _s_law_slack(x: float, a: float, b: float, c: float, d: float, c3: float, _k: float) -> float:
    return _law_slope(x, a, b, c, d, c3)


def _s_law_absolute(
    x: float, a: float, b: float, c: float, d: float, c3: float, _k: float
) -> float:
    return _law_slope(abs(x), a, b, c, d, c3)


def _s_linear_slack(
    x: float, _a: float, _b: float, _c: float, _d: float, _c3: float, k: float
) -> float:
    return k if x > 0.0 else 0.0


def _s_linear_both(
    _x: float, _a: float, _b: float, _c: float, _d: float, _c3: float, k: float
) -> float:
    return k


_TENSION: dict[int, Scalar] = {
    Mode.LAW_SLACK: _t_law_slack, Mode.LAW_ABSOLUTE: _t_law_absolute,
    Mode.LINEAR_SLACK: _t_linear_slack, Mode.LINEAR_BOTH: _t_linear_both,
}
_SLOPE: dict[int, Scalar] = {
    Mode.LAW_SLACK: _s_law_slack, Mode.LAW_ABSOLUTE: _s_law_absolute,
    Mode.LINEAR_SLACK: _s_linear_slack, Mode.LINEAR_BOTH: _s_linear_both,
}


@dataclass(frozen=True)
class CordLaw:
    """The cord's constants.

    Eq. 1's a, b [N/m], c [1/m], d [m] and C3 [N/m]; the linear cord's k [N/m];
    the natural length [m].
    """

    a_N_m: float
    b_N_m: float
    c_1_m: float
    d_m: float
    c3_N_m: float
    linear_N_m: float
    rest_length_m: float

    @classmethod
    def from_params(cls, rig: RigParams = PAPER) -> CordLaw:
        """The cord of ``rig`` (default: the paper's)."""
        return cls(rig.cord_a_N_m, rig.cord_b_N_m, rig.cord_c_1_m, rig.cord_d_m, rig.cord_C3_N_m,
                   rig.cord_linear_N_m, rig.cord_rest_length_m)

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> CordLaw:
        """The cord a compiled model carries in its cord actuator's ``biasprm``."""
        p = model.actuator_biasprm[model.actuator(ACTUATOR).id]
        return cls(*(float(v) for v in p[_CONSTANTS]), rest_length_m=float(p[_REST]))

    def _constants(self) -> tuple[float, float, float, float, float, float]:
        return self.a_N_m, self.b_N_m, self.c_1_m, self.d_m, self.c3_N_m, self.linear_N_m

    def biasprm(self, mode: Mode) -> tuple[float, ...]:
        """The cord actuator's ``biasprm`` for this cord in ``mode``."""
        return (self.rest_length_m, float(mode), *self._constants())

    def tension(self, x: float, mode: Mode) -> float:
        """Cord tension [N] at elongation x [m] in ``mode``, negative only in compression."""
        return _TENSION[mode](x, *self._constants())

    def slope(self, x: float, mode: Mode) -> float:
        """dTension/dx [N/m] at elongation x [m] in ``mode``."""
        return _SLOPE[mode](x, *self._constants())

    def secant_stiffness_array(self, x: np.ndarray | float) -> np.ndarray:
        """Eq. 1's secant stiffness y(x) [N/m] at elongations x [m]; zero when slack."""
        x = np.asarray(x, dtype=float)
        upper = self.a_N_m + self.b_N_m * np.exp(-self.c_1_m * x)
        return np.where(x > self.d_m, upper, np.where(x > 0.0, self.c3_N_m, 0.0))

    def tension_array(self, x: np.ndarray | float, mode: Mode) -> np.ndarray:
        """Vectorised :meth:`tension` [N] at elongations x [m]."""
        x = np.asarray(x, dtype=float)
        if mode == Mode.LAW_SLACK:
            return self.secant_stiffness_array(x) * np.maximum(x, 0.0)
        if mode == Mode.LAW_ABSOLUTE:
            return np.sign(x) * self.tension_array(np.abs(x), Mode.LAW_SLACK)
        if mode == Mode.LINEAR_SLACK:
            return self.linear_N_m * np.maximum(x, 0.0)
        return self.linear_N_m * x

    def slope_array(self, x: np.ndarray | float, mode: Mode) -> np.ndarray:
        """Vectorised :meth:`slope` [N/m] at elongations x [m]."""
        x = np.asarray(x, dtype=float)
        if mode == Mode.LAW_SLACK:
            decay = np.exp(-self.c_1_m * x)
            upper = self.a_N_m + self.b_N_m * decay * (1.0 - self.c_1_m * x)
            return np.where(x > self.d_m, upper, np.where(x > 0.0, self.c3_N_m, 0.0))
        if mode == Mode.LAW_ABSOLUTE:
            return self.slope_array(np.abs(x), Mode.LAW_SLACK)
        if mode == Mode.LINEAR_SLACK:
            return np.where(x > 0.0, self.linear_N_m, 0.0)
        return np.full_like(x, self.linear_N_m)

    def equivalent_linear_stiffness(
        self, held_elongation_m: float = PAPER.held_cord_elongation_law_m
    ) -> float:
        """The paper's equivalent linear stiffness [N/m].

        The mean of C3 and y(x0) at the law's held elongation x0 [m]; the paper
        rounds it to 0.68 N/mm.
        """
        return 0.5 * (float(self.secant_stiffness_array(held_elongation_m)) + self.c3_N_m)


def bias_tension(biasprm: np.ndarray, length_m: float) -> float:
    """Cord tension [N] of a cord actuator with this ``biasprm`` row at tendon length [m]."""
    rest, mode, a, b, c, d, c3, k = biasprm.tolist()[:8]  # Python floats: faster per step
    return _TENSION[int(mode)](float(length_m) - rest, a, b, c, d, c3, k)


def tension_in_model(model: mujoco.MjModel, length_m: np.ndarray) -> np.ndarray:
    """Cord tension [N] at cord tendon lengths [m], by the law and mode the model carries."""
    law = CordLaw.from_model(model)
    return law.tension_array(np.asarray(length_m) - law.rest_length_m, Mode.from_model(model))
