"""A shake test and its response: the rig shaken from its hanging equilibrium.

:func:`shake` runs the rig under a
:class:`~crane_mj.seismic.excitation.BaseMotion` (displacements relative to
the base [m], accelerations absolute [m/s^2]) into a :class:`ShakeResult`;
:func:`shakes` and :class:`Shakes` run many on threads, bit for bit the same;
:func:`summary` reduces it to the JSON peaks (mm, microstrain, m/s^2, N, deg
as their keys say); :func:`cord_angle_deg` is the cord's swing. The
quantities: ``docs/shake.md``.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crane_mj.common import runs, threads
from crane_mj.common.errors import SimulationError
from crane_mj.paper import criteria
from crane_mj.rig.compiled import Rig
from crane_mj.seismic.excitation import BaseMotion
from crane_mj.seismic.modal import modal_estimate

WEIGHT_KEYS: tuple[str, ...] = (
    "max_taut_swing_deg",
    "max_weight_rise_mm",
    "min_weight_clearance_mm",
    "weight_impact_count",
    "peak_weight_impact_n",
)
"""The summary's keys of the weight's swing, rise, clearance and strikes (:func:`summary`)."""

SUMMARY_KEYS: tuple[str, ...] = (
    "record",
    "pga_g",
    "component",
    "variant",
    "duration_s",
    "peak_bridge_mm",
    "peak_strain_ue",
    "peak_trolley_acc_m_s2",
    "peak_weight_acc_m_s2",
    "uplift_count",
    "uplift_total_s",
    "max_uplift_mm",
    "slack_count",
    "peak_cord_tension_n",
    *WEIGHT_KEYS,
)
"""The summary's principal JSON keys, in order (:func:`summary` adds a few more)."""


@dataclass
class ShakeResult:
    """A shake test's channels.

    ``run``: the rig's channels (displacements relative to the base,
    accelerations absolute). ``ground_x_m_s2``, ``ground_z_m_s2``: the ground
    acceleration at the sample times, held over the step leaving each [m/s^2],
    so that e.g. ``run.trolley_acc - ground_z_m_s2`` is the trolley's
    acceleration relative to the base. ``base_displacement_m``: the base's
    displacement at the ``run.qpos`` times, n x 3 [m]. ``base``: the motion.
    """

    run: runs.Run
    base: BaseMotion
    ground_x_m_s2: np.ndarray
    ground_z_m_s2: np.ndarray
    base_displacement_m: np.ndarray


def _result(base: BaseMotion, run: runs.Run) -> ShakeResult:
    return ShakeResult(run, base, base.horizontal_m_s2, base.vertical_m_s2, base.displacement_m())


def shake(rig: Rig, base: BaseMotion) -> ShakeResult:
    """Shake ``rig`` from its hanging equilibrium with ``base``.

    The step is ``base.dt_s`` (one step per sample); the model's timestep is
    restored afterwards, also on error.
    """
    model = rig.model
    nominal_timestep = float(model.opt.timestep)
    try:
        model.opt.timestep = base.dt_s
        rig.reset_hanging()
        run = runs.run(rig, base.duration_s, 1.0 / base.dt_s, base.acceleration_m_s2())
    finally:
        model.opt.timestep = nominal_timestep
    return _result(base, run)


class Shakes:
    """Shakes of one rig on ``nthread`` threads, each as :func:`shake` gives it, bit for bit.

    A shake starts (:meth:`start`) while fewer than ``nthread`` are in flight
    (:attr:`free`); :meth:`step` advances them all, at most
    ``stepping.CHUNK_STEPS`` steps, and returns those that ended
    (:class:`Ended`: their result, or the SimulationError of a shake that
    diverged or failed its guard; the others go on). The shakes run at the
    model's timestep, which their motions must have; the rig's callbacks must
    be native
    (:class:`crane_mj.common.threads.ThreadedRuns`).
    """

    def __init__(self, rig: Rig, nthread: int, slots: int | None = None) -> None:
        """Threads for shakes of ``rig``, and ``slots`` of them at once (default ``nthread``)."""
        self.rig = rig
        self._runs = threads.ThreadedRuns(rig, slots or nthread, nthread)
        self._bases: dict[Hashable, BaseMotion] = {}

    @property
    def free(self) -> int:
        """How many more shakes can start now."""
        return self._runs.free

    @property
    def running(self) -> int:
        """Shakes in flight."""
        return self._runs.running

    def start(self, key: Hashable, base: BaseMotion) -> None:
        """Start shaking with ``base`` from the hanging equilibrium, under ``key``.

        CraneError as :func:`shake` raises it before stepping (a motion too
        long for the memory); ValueError for a motion at another timestep.
        """
        model = self.rig.model
        if base.dt_s != model.opt.timestep:
            raise ValueError(f"{base.name}: its step {base.dt_s} s is not the model's "
                             f"{model.opt.timestep} s")
        every, n = runs.sampling(model, base.duration_s, 1.0 / base.dt_s)
        self.rig.reset_hanging()
        self._runs.start(key, n, every, base.acceleration_m_s2())
        self._bases[key] = base

    def step(self) -> list[Ended]:
        """Advance the shakes in flight; those that ended (their results still to compute)."""
        return [Ended(done.key, self.rig, self._bases.pop(done.key), done)
                for done in self._runs.step()]


@dataclass
class Ended:
    """A shake that ended in :meth:`Shakes.step`: :meth:`result` computes its channels.

    That is Python work, which may run on another thread while the next
    shakes step (it only reads the rig's model). A caller that keeps only
    what it computes from the result (a campaign's row) then calls
    :meth:`release`.
    """

    key: Hashable
    rig: Rig
    base: BaseMotion
    done: threads.Finished

    def result(self) -> ShakeResult | SimulationError:
        """Its result as :func:`shake` gives it, or its SimulationError (diverged, guard)."""
        if self.done.error is not None:
            return self.done.error
        try:
            run = runs.recorded(self.rig, 1.0 / self.base.dt_s, 1, self.done.samples,
                                self.done.wall_s, ground_m_s2=self.base.acceleration_m_s2())
        except SimulationError as exc:
            return exc
        return _result(self.base, run)

    def release(self) -> None:
        """Hand its arrays to the shakes still to start.

        Only once nothing reads its result any more: its ``Run`` shares them
        (:meth:`crane_mj.common.threads.Finished.release`).
        """
        self.done.release()


def shakes(rig: Rig, bases: Sequence[BaseMotion],
           nthread: int) -> list[ShakeResult | SimulationError]:
    """Shake ``rig`` with each of ``bases`` on ``nthread`` threads (:class:`Shakes`).

    Each result as :func:`shake` gives it, in the order of ``bases``, or the
    SimulationError of that shake. The longest start first; the model's
    timestep is set to each motion's (grouped) and restored afterwards.
    """
    out: list[ShakeResult | SimulationError | None] = [None] * len(bases)
    model = rig.model
    nominal_timestep = float(model.opt.timestep)
    order = sorted(range(len(bases)), key=lambda i: -bases[i].duration_s)
    try:
        for dt in dict.fromkeys(bases[i].dt_s for i in order):
            model.opt.timestep = dt
            todo = [i for i in order if bases[i].dt_s == dt]
            threaded = Shakes(rig, min(nthread, len(todo)))
            while todo or threaded.running:
                while todo and threaded.free:
                    i = todo.pop(0)
                    threaded.start(i, bases[i])
                for ended in threaded.step():
                    out[ended.key] = ended.result()
    finally:
        model.opt.timestep = nominal_timestep
    return out


def cord_angle_deg(rig: Rig, run: runs.Run) -> np.ndarray:
    """Angle of the cord from the vertical at each sample [deg].

    From the cord's end sites: the trolley slides vertically only, the weight
    along x and z, so the sites' positions are their unloaded positions plus
    the joint displacements (``run.trolley``, ``run.weight``, ``run.weight_x``).
    """
    model = rig.model
    top = model.site("cord_top_site")
    bottom = model.site("cord_bottom_site")
    top0 = model.body("trolley").pos + top.pos
    bottom0 = model.body("weight").pos + bottom.pos
    dx = bottom0[0] + run.weight_x - top0[0]
    dz = (top0[2] + run.trolley) - (bottom0[2] + run.weight)
    return np.degrees(np.arctan2(np.abs(dx), dz))


def _modal_keys(base: BaseMotion) -> dict[str, Any]:
    """The ``rsa_*`` keys: the modal estimate of the applied vertical motion."""
    if base.vertical_pga_g is None:
        return {
            "rsa_peak_bridge_mm": None,
            "rsa_method": "none: no vertical ground motion (the lumped model is vertical)",
        }
    est = modal_estimate(base.vertical_m_s2, base.dt_s)
    return {
        "rsa_peak_bridge_mm": est.cqc_m * 1e3,
        "rsa_srss_peak_bridge_mm": est.srss_m * 1e3,
        "rsa_method": (
            "CQC (SRSS beside) of the 3 modes of the linear lumped model, vertical "
            "influence vector, the record's own spectrum at each mode's damping "
            f"({', '.join(f'{z:.3f}' for z in est.damping)}); peak from the hanging "
            "equilibrium: compare with peak_bridge_dynamic_mm"
        ),
    }


def episodes(contacts: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Contact intervals [s] merged where they are apart by less than a flight.

    The gap must reach ``criteria.MIN_SEPARATION_S`` for the next contact to
    count as a new strike: a weight pressed against the hanger flickers in and
    out of contact step by step, as the trolley does on the bridge.
    """
    merged: list[tuple[float, float]] = []
    for start, end in contacts:
        if merged and start - merged[-1][1] < criteria.MIN_SEPARATION_S:
            merged[-1] = (merged[-1][0], end)
        else:
            merged.append((start, end))
    return merged


def _weight_keys(rig: Rig, run: runs.Run) -> dict[str, Any]:
    """The weight's swing, rise and impacts.

    The swing is the cord's angle only while the cord is taut (a slack cord's
    ends say nothing of an angle); the rise is the weight's height relative to
    the trolley above its position at t = 0 (the hanging equilibrium); the
    clearance is the gap between the weight and the trolley; an impact is a
    contact episode of the weight with the trolley or the foundation, after at
    least ``criteria.MIN_SEPARATION_S`` apart from the last.
    """
    taut = run.cord_tension > 0.0
    relative = run.weight - run.trolley
    impacts = episodes(criteria.separations(run.time, run.weight_impact > 0.0))
    return {
        "max_taut_swing_deg": float(np.max(cord_angle_deg(rig, run)[taut])) if taut.any() else 0.0,
        "max_weight_rise_mm": float(np.max(relative - relative[0])) * 1e3,
        "min_weight_clearance_mm": float(np.min(run.gaps["gap_weight_trolley"])) * 1e3,
        "weight_impact_count": len(impacts),
        "peak_weight_impact_n": float(np.max(run.weight_impact)),
    }


def summary(rig: Rig, result: ShakeResult) -> dict[str, Any]:
    """The JSON summary of a shake: :data:`SUMMARY_KEYS` and a few more.

    Peaks over every step: bridge from the unloaded configuration and
    (``*_dynamic_mm``) from the hanging equilibrium, strain, accelerometers
    (50 Hz sensor model, and unfiltered), uplifts and cord slacks (counts,
    durations, sizes), cord tension, the weight's taut swing, rise, clearance
    and impacts; for the variant "linear" the
    modal estimate (``rsa_*``). Definitions: ``docs/shake.md``.
    """
    run, base = result.run, result.base
    bridge0 = float(run.bridge[0])
    gap = run.trolley - run.bridge
    uplifts = criteria.separations(run.time, run.bounce > 0)
    slacks = criteria.separations(run.time, run.cord_tension <= 0.0)
    trolley_acc = criteria.accelerometer(run.time, run.trolley_acc)
    weight_acc = criteria.accelerometer(run.time, run.weight_acc)
    out: dict[str, Any] = {
        "record": base.name,
        "pga_g": base.pga_g,
        "component": base.component,
        "variant": run.variant,
        "duration_s": float(run.time[-1]),
        "peak_bridge_mm": float(np.max(np.abs(run.bridge))) * 1e3,
        "peak_strain_ue": float(
            max(np.max(np.abs(run.strain_gauge_1)), np.max(np.abs(run.strain_gauge_2)))
        ) * 1e6,
        "peak_trolley_acc_m_s2": float(np.max(np.abs(trolley_acc))),
        "peak_weight_acc_m_s2": float(np.max(np.abs(weight_acc))),
        "uplift_count": len(uplifts),
        "uplift_total_s": float(sum(b - a for a, b in uplifts)),
        "max_uplift_mm": max(float(np.max(gap)), 0.0) * 1e3 if uplifts else 0.0,
        "slack_count": len(slacks),
        "peak_cord_tension_n": float(np.max(run.cord_tension)),
        **_weight_keys(rig, run),
        "peak_bridge_dynamic_mm": float(np.max(np.abs(run.bridge - bridge0))) * 1e3,
        "peak_trolley_acc_unfiltered_m_s2": float(np.max(np.abs(run.trolley_acc))),
        "peak_weight_acc_unfiltered_m_s2": float(np.max(np.abs(run.weight_acc))),
        "vertical_pga_g": base.vertical_pga_g,
        "horizontal_pga_g": base.horizontal_pga_g,
        "source": base.source,
        "timestep_s": base.dt_s,
        "wall_time_s": run.wall_time_s,
    }
    if run.variant == "linear":
        out.update(_modal_keys(base))
    return out
