"""A run of the rig: stepped, recorded, guarded, and its channels.

:func:`drop` (the hook-release test) and :func:`run` (any duration, optionally
on an accelerating base) step a rig through :func:`crane_mj.common.stepping.advance`
and give a :class:`Run`: the channels in SI units, computed vectorised from
the samples afterwards (:func:`recorded`, which :mod:`crane_mj.seismic.response`
also uses for runs stepped on threads), after the guard (:func:`check`). CSV
names and units: :data:`CHANNELS`. ``docs/stepping.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields, replace

import mujoco
import numpy as np

from crane_mj.common import gaps, memory
from crane_mj.common.errors import CraneError, InterpenetrationError, SimulationDivergedError
from crane_mj.common.stepping import ACCELEROMETER_JOINTS, Samples, advance, steps_per_sample
from crane_mj.rig import cordlaw
from crane_mj.rig import params as P
from crane_mj.rig.compiled import Rig

CHANNELS: tuple[str, ...] = (
    "time_s",
    "strain_gauge_1_ue",
    "strain_gauge_2_ue",
    "bounce",
    "trolley_acc_m_s2",
    "weight_acc_m_s2",
    "bridge_mm",
    "trolley_mm",
    "weight_mm",
    "cord_tension_n",
    "contact_force_n",
)
"""CSV column names of the recorded channels (the units in the names are the
units written to CSV; in memory every channel is SI, see :class:`Run`)."""

@dataclass
class Run:
    """A recorded run, every channel in SI units at the sample times.

    ``strain_gauge_1``, ``strain_gauge_2``: bottom-fibre strain at a quarter
    span from the pin and from the roller [-]; ``bounce``: 1.0 while the trolley
    is off the bridge; ``trolley_acc``, ``weight_acc``: the vertical accelerometers,
    zeroed (proper acceleration minus its at-rest value g, so the absolute
    vertical acceleration: the slide joint's over the step leaving each sample
    plus the base's) [m/s^2];
    ``bridge``, ``trolley``, ``weight``: vertical displacements from the
    unloaded configuration, up positive [m]; ``cord_tension``,
    ``contact_force`` [N] (compression positive; the bilateral contact pulls
    with a negative force); ``weight_impact``: the contact force on the weight
    (hanger above, foundation below) [N]; ``gaps``: the ``gap_*`` (the gap
    between two bodies, negative when they interpenetrate, up to 100 mm; the
    weight's from the positions, :mod:`crane_mj.common.gaps`, the wheel's a
    distance sensor) [m]. ``qpos``: the state at each sample, for drawing.
    """

    variant: str
    time: np.ndarray
    strain_gauge_1: np.ndarray
    strain_gauge_2: np.ndarray
    bounce: np.ndarray
    trolley_acc: np.ndarray
    weight_acc: np.ndarray
    bridge: np.ndarray
    trolley: np.ndarray
    weight: np.ndarray
    cord_tension: np.ndarray
    contact_force: np.ndarray
    weight_impact: np.ndarray
    qpos: np.ndarray
    weight_x: np.ndarray
    wall_time_s: float
    steps: int
    timestep_s: float
    gaps: dict[str, np.ndarray] = field(default_factory=dict)

    def every(self, k: int) -> Run:
        """This run with every k-th sample (from the first) of each channel."""
        n = self.time.size
        sliced = {
            f.name: getattr(self, f.name)[::k]
            for f in fields(self)
            if isinstance(getattr(self, f.name), np.ndarray) and getattr(self, f.name).shape[0] == n
        }
        return replace(self, **sliced, gaps={key: v[::k] for key, v in self.gaps.items()})

    def columns(self) -> dict[str, np.ndarray]:
        """The channels under their CSV names, in the CSV units."""
        return {
            "time_s": self.time,
            "strain_gauge_1_ue": self.strain_gauge_1 * 1e6,
            "strain_gauge_2_ue": self.strain_gauge_2 * 1e6,
            "bounce": self.bounce,
            "trolley_acc_m_s2": self.trolley_acc,
            "weight_acc_m_s2": self.weight_acc,
            "bridge_mm": self.bridge * 1e3,
            "trolley_mm": self.trolley * 1e3,
            "weight_mm": self.weight * 1e3,
            "cord_tension_n": self.cord_tension,
            "contact_force_n": self.contact_force,
        }


def sampling(model: mujoco.MjModel, duration_s: float, sample_rate_hz: float) -> tuple[int, int]:
    """(steps per sample, samples) of a run of ``duration_s`` [s] recorded at ``sample_rate_hz``.

    CraneError if the duration is not positive, the rate does not divide the
    step rate, or the recording would not fit in memory.
    """
    if not duration_s > 0:
        raise CraneError(f"duration must be positive, got {duration_s}")
    every = steps_per_sample(model.opt.timestep, sample_rate_hz)
    memory.check_fits(duration_s * sample_rate_hz, bytes_per_sample(model),
                      f"{duration_s:g} s recorded at {sample_rate_hz:g} Hz", "samples")
    return every, int(round(duration_s * sample_rate_hz)) + 1


def run(
    rig: Rig,
    duration_s: float,
    sample_rate_hz: float = P.SAMPLE_RATE_HZ,
    ground_m_s2: np.ndarray | None = None,
    guard: bool = True,
) -> Run:
    """Advance ``rig`` from its current state for ``duration_s`` and record it.

    The first sample is the current state (t = 0). ``ground_m_s2``: the base's
    acceleration (x, y, z) at every step of the run [m/s^2] (see
    :func:`advance`; the shake tests). ``guard``: check the run with
    :func:`check` (off only to study a model whose bodies are meant to pass
    through each other).
    """
    every, n = sampling(rig.model, duration_s, sample_rate_hz)
    start = time.perf_counter()
    samples = advance(rig.model, rig.data, n, every, ground_m_s2)
    return recorded(rig, sample_rate_hz, every, samples, time.perf_counter() - start, guard,
                    ground_m_s2)


def recorded(rig: Rig, sample_rate_hz: float, every: int, samples: Samples, wall_s: float,
             guard: bool = True, ground_m_s2: np.ndarray | None = None) -> Run:
    """The :class:`Run` of a run's samples (as :func:`advance` returns them), guarded.

    ``wall_s``: the stepping's wall time [s]; ``guard``: check it first
    (:func:`check`); ``ground_m_s2``: the base's acceleration the run was
    stepped with, as :func:`advance` takes it (None: at rest), which the
    absolute accelerations include.
    """
    n = samples.qpos.shape[0]
    t = np.arange(n) / sample_rate_hz
    gaps_m = all_gaps(rig.model, samples)
    if guard:
        check(rig, t, samples.sensors, gaps_m)
    ground_z = np.zeros(n) if ground_m_s2 is None else ground_m_s2[::every, 2][:n]
    return _channels(rig, t, samples, gaps_m, ground_z, wall_s, (n - 1) * every + 1)


def bytes_per_sample(model: mujoco.MjModel) -> int:
    """Memory one recorded sample takes: its state, sensors and channels [bytes]."""
    return 8 * (model.nq + 2 * len(ACCELEROMETER_JOINTS) + model.nsensordata + 2 * len(CHANNELS))


def gap_sensors(model: mujoco.MjModel) -> list[str]:
    """Names of the model's distance sensors ``gap_*`` (the wheel's and the bridge's)."""
    names = (model.sensor(i).name for i in range(model.nsensor))
    return [n for n in names if n.startswith("gap_")]


def all_gaps(model: mujoco.MjModel, samples: Samples) -> dict[str, np.ndarray]:
    """Every ``gap_*`` at each sample [m].

    The distance sensors' (the wheel's and the bridge's), then the weight's
    (:func:`crane_mj.common.gaps.weight_gaps`, from the positions).
    """
    out = {name: _sensor(model, samples.sensors, name)[:, 0].copy()
           for name in gap_sensors(model)}
    return out | gaps.weight_gaps(model, samples.qpos)


def _gap_bodies(model: mujoco.MjModel, name: str) -> tuple[str, str]:
    """The two bodies a gap is measured between."""
    if name in gaps.WEIGHT_GAPS:
        other = model.geom(gaps.WEIGHT_GAPS[name][0]).bodyid[0]
        return "weight", model.body(int(other)).name
    s = model.sensor(name)

    def body(objtype: int, objid: int) -> str:
        if objtype == mujoco.mjtObj.mjOBJ_GEOM:
            objid = int(model.geom_bodyid[objid])
        return model.body(objid).name

    return body(int(s.objtype[0]), int(s.objid[0])), body(int(s.reftype[0]), int(s.refid[0]))


def check(rig: Rig, time_s: np.ndarray, sensors: np.ndarray,
          gaps_m: dict[str, np.ndarray]) -> None:
    """The guard after a run: finite sensors, and no two bodies interpenetrating too deep.

    Raises SimulationDivergedError at the first non-finite sample, and
    InterpenetrationError at the first sample where a gap (``gaps_m``, as
    :func:`all_gaps` gives them [m]) is below minus the rig's
    ``guard_penetration_m``, naming the time and the two bodies.
    """
    model = rig.model
    allowed = rig.params.guard_penetration_m
    if not np.isfinite(sensors).all():
        bad = np.flatnonzero(~np.isfinite(sensors).all(axis=1))
        raise SimulationDivergedError(
            f"simulation diverged at t = {time_s[bad[0]]:.6f} s (non-finite sensor readings)"
        )
    for name, gap in gaps_m.items():
        deep = np.flatnonzero(gap < -allowed)
        if deep.size:
            i = int(deep[0])
            first, second = _gap_bodies(model, name)
            raise InterpenetrationError(
                f"t = {time_s[i]:.4f} s: {first} and {second} interpenetrate by "
                f"{-gap[i] * 1e3:.1f} mm (allowed: {allowed * 1e3:g} mm)"
            )


def _sensor(model: mujoco.MjModel, sensors: np.ndarray, name: str) -> np.ndarray:
    s = model.sensor(name)
    return sensors[:, s.adr[0] : s.adr[0] + s.dim[0]]


def _acceleration(model: mujoco.MjModel, samples: Samples, joint: str) -> np.ndarray:
    """The acceleration of slide ``joint`` over the step leaving each sample [m/s^2]."""
    k = ACCELEROMETER_JOINTS.index(joint)
    return (samples.qvel_after[:, k] - samples.qvel[:, k]) / model.opt.timestep


def _channels(rig: Rig, t: np.ndarray, samples: Samples, gaps_m: dict[str, np.ndarray],
              ground_z: np.ndarray, wall: float, steps: int) -> Run:
    model, sensors = rig.model, samples.sensors
    ref = rig.unloaded_sites_z()
    seg, height = rig.segment_length_m, rig.section_height_m

    def gauge(g: int) -> np.ndarray:
        w = float(model.numeric(f"gauge{g}_weight").data[0])
        theta = (1 - w) * _sensor(model, sensors, f"gauge{g}_left")[:, 0]
        theta = theta + w * _sensor(model, sensors, f"gauge{g}_right")[:, 0]
        # relative hinge rotation theta over a segment: curvature -theta/l (sagging +)
        return -theta / seg * height / 2

    contact = rig.contact_force_n(sensors)
    bounce = rig.off_bridge(contact).astype(float)
    return Run(
        variant=rig.variant.name,
        time=t,
        strain_gauge_1=gauge(1),
        strain_gauge_2=gauge(2),
        bounce=bounce,
        trolley_acc=_acceleration(model, samples, "trolley_z") + ground_z,
        weight_acc=_acceleration(model, samples, "weight_z") + ground_z,
        bridge=_sensor(model, sensors, "midspan_pos")[:, 2] - ref["midspan"],
        trolley=_sensor(model, sensors, "trolley_z_pos")[:, 0].copy(),
        weight=_sensor(model, sensors, "weight_z_pos")[:, 0].copy(),
        cord_tension=cordlaw.tension_in_model(model, _sensor(model, sensors, "cord_length")[:, 0]),
        contact_force=contact,
        weight_impact=_sensor(model, sensors, "weight_impact")[:, 0].copy(),
        gaps=gaps_m,
        qpos=samples.qpos,
        weight_x=_sensor(model, sensors, "weight_x_pos")[:, 0].copy(),
        wall_time_s=wall,
        steps=steps,
        timestep_s=float(model.opt.timestep),
    )


def drop(rig: Rig, duration_s: float = 3.0, sample_rate_hz: float = P.SAMPLE_RATE_HZ) -> Run:
    """The hook-release test: from the held state, release at t = 0, record."""
    rig.reset_held()
    rig.release()
    return run(rig, duration_s, sample_rate_hz)
