"""The base excitation of a shake: the ground acceleration [m/s^2] on the step grid.

:func:`base_motion` resamples, pads or cuts, baseline-corrects and scales a
ground motion into a :class:`BaseMotion`, the vertical and horizontal ground
accelerations a_g that :func:`crane_mj.seismic.response.shake` applies as the
gravity g - a_g of the base's frame. See ``docs/shake.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from crane_mj.common import memory
from crane_mj.common.errors import CraneError
from crane_mj.seismic.motion import (
    VERTICAL_TO_HORIZONTAL,
    GroundMotion,
    GroundMotionError,
    integrate,
)

COMPONENTS: tuple[str, ...] = ("vertical", "horizontal", "both")
"""Directions the base can move in: z, x along the bridge, or both at once."""

BASELINE_DEGREE = 3
"""Degree of the acceleration baseline removed from every motion."""


BYTES_PER_STEP = 8 * 16
"""Memory of a base motion and its derived arrays per step [bytes]: the
interpolated, corrected and scaled record, two directions, the ground
accelerations applied and the base's displacement, 16 doubles in all."""


@dataclass(frozen=True)
class BaseMotion:
    """The ground acceleration that drives the base, on the simulation's step grid.

    ``vertical_m_s2``, ``horizontal_m_s2``: a_gz and a_gx at t_j = j dt_s
    [m/s^2], zero in a direction the base does not move in; baseline-corrected,
    scaled. ``pga_g``: the design peak ground acceleration [g] (the horizontal
    motion's PGA; a record driving the vertical is scaled by ``vertical_ratio``).
    ``vertical_pga_g``, ``horizontal_pga_g``: the peaks applied [g], None for a
    direction not driven. ``name``, ``source``: the motion's label and provenance.
    """

    name: str
    source: str
    component: str
    dt_s: float
    vertical_m_s2: np.ndarray
    horizontal_m_s2: np.ndarray
    pga_g: float
    vertical_ratio: float
    vertical_pga_g: float | None
    horizontal_pga_g: float | None

    @property
    def duration_s(self) -> float:
        """Simulated time [s]."""
        return (self.vertical_m_s2.size - 1) * self.dt_s

    def acceleration_m_s2(self) -> np.ndarray:
        """The base's acceleration (x, y, z) at every step [m/s^2], n x 3.

        What a run on this base is stepped with (``crane_mj.common.stepping.advance``).
        """
        ax, az = self.horizontal_m_s2, self.vertical_m_s2
        return np.column_stack([ax, np.zeros_like(ax), az])

    def displacement_m(self) -> np.ndarray:
        """The base's displacement (x, y, z) at the grid times [m], n x 3, from rest.

        The trapezoid double integral of the corrected acceleration.
        """
        out = np.zeros((self.vertical_m_s2.size, 3))
        for axis, acc in ((0, self.horizontal_m_s2), (2, self.vertical_m_s2)):
            if np.any(acc):
                out[:, axis] = integrate(GroundMotion("base", self.dt_s, acc, ""))[1]
        return out


def base_motion(
    motion: GroundMotion,
    component: str,
    duration_s: float,
    dt_s: float,
    pga_g: float | None = None,
    vertical_ratio: float = VERTICAL_TO_HORIZONTAL,
    baseline: bool = True,
) -> BaseMotion:
    """Resample, pad or cut, baseline-correct and scale ``motion`` to drive the base.

    :func:`on_grid`, then :func:`scaled`: the motion is linearly interpolated
    onto t_j = j dt_s [s] over [0, duration_s] (zero after its end),
    baseline-corrected (:data:`BASELINE_DEGREE`) if ``baseline``, and scaled so
    that its PGA is ``pga_g`` [g] exactly (unscaled if None). The horizontal
    direction gets that motion, the vertical one ``vertical_ratio`` times it.
    """
    if component not in COMPONENTS:
        raise CraneError(f"unknown component {component!r}; allowed: {', '.join(COMPONENTS)}")
    return scaled(on_grid(motion, duration_s, dt_s, baseline), component, pga_g, vertical_ratio)


def on_grid(motion: GroundMotion, duration_s: float, dt_s: float,
            baseline: bool = True) -> GroundMotion:
    """``motion`` on the step grid t_j = j dt_s over [0, duration_s] [s], baseline-corrected.

    The first half of :func:`base_motion`, the costly one: a campaign computes it
    once per record and scales it to each intensity (:func:`scaled`).
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise CraneError(f"duration must be positive, got {duration_s}")
    memory.check_fits(duration_s / dt_s, BYTES_PER_STEP, f"a base motion of {duration_s:g} s")
    n = int(round(duration_s / dt_s)) + 1
    t = np.arange(n) * dt_s
    acc = np.interp(t, motion.time_s, motion.acc_m_s2, right=0.0)
    try:
        grid = GroundMotion(motion.name, dt_s, acc, motion.source)
        return grid.baseline_corrected(BASELINE_DEGREE) if baseline else grid
    except GroundMotionError as exc:
        raise CraneError(str(exc)) from None


def scaled(grid: GroundMotion, component: str, pga_g: float | None = None,
           vertical_ratio: float = VERTICAL_TO_HORIZONTAL) -> BaseMotion:
    """The base motion of a motion :func:`on_grid`, scaled to PGA ``pga_g`` [g] (None: as is).

    The second half of :func:`base_motion`: ``component`` says which directions
    move, the vertical one at ``vertical_ratio`` times the horizontal.
    """
    if component not in COMPONENTS:
        raise CraneError(f"unknown component {component!r}; allowed: {', '.join(COMPONENTS)}")
    corrected = grid
    if pga_g is not None:
        try:
            corrected = grid.scaled_to_pga(pga_g)
        except GroundMotionError as exc:
            raise CraneError(str(exc)) from None
    applied = np.asarray(corrected.acc_m_s2)
    n = applied.size
    zero = np.zeros(n)
    vertical = component in ("vertical", "both")
    horizontal = component in ("horizontal", "both")
    return BaseMotion(
        name=grid.name,
        source=corrected.source,
        component=component,
        dt_s=grid.dt_s,
        vertical_m_s2=vertical_ratio * applied if vertical else zero,
        horizontal_m_s2=applied.copy() if horizontal else zero,
        pga_g=corrected.pga_g,
        vertical_ratio=vertical_ratio,
        vertical_pga_g=vertical_ratio * corrected.pga_g if vertical else None,
        horizontal_pga_g=corrected.pga_g if horizontal else None,
    )
