"""Time stepping of a rig and extraction of its recorded channels.

MuJoCo's ``rollout`` runs the steps in chunks; the channels (SI units in a
:class:`Run`, CSV units in :data:`CHANNELS`) are computed afterwards from the
recorded states and sensors. Entry points: :func:`drop` (the hook-release
test), :func:`run` (optionally on an accelerating base), :func:`advance`, and
the pieces that :mod:`crane_mj.common.threads` shares (:func:`sampling`,
:func:`controls`, :func:`check_chunk`, :func:`keep_samples`, :func:`recorded`).
How a run is stepped and sampled, and when it counts as diverged:
``docs/stepping.md``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field, fields, replace

import mujoco
import numpy as np

from crane_mj.common import basegravity, memory, mjlog
from crane_mj.common.errors import (
    CraneError,
    InterpenetrationError,
    SimulationDivergedError,
)
from crane_mj.rig import callback, cordlaw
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
    (hanger above, foundation below) [N]; ``gaps``: the distance sensors
    ``gap_*`` (the gap between two bodies, negative when they interpenetrate)
    [m]. ``qpos``: the state at each sample, for drawing.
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


def steps_per_sample(timestep_s: float, sample_rate_hz: float) -> int:
    """Integer number of steps between samples; error if the rate does not divide."""
    if not sample_rate_hz > 0:
        raise CraneError(f"sample rate must be positive, got {sample_rate_hz}")
    ratio = 1.0 / (sample_rate_hz * timestep_s)
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > 1e-9 * ratio:
        raise CraneError(
            f"sample rate {sample_rate_hz:g} Hz: the sample period must be a whole number of "
            f"timesteps ({timestep_s:g} s); allowed: {1 / timestep_s:g} Hz divided by 1, 2, ..."
        )
    return steps


CHUNK_STEPS = 5000
"""Steps per ``rollout`` call: bounds the memory of the recorded states (a few MB)."""
STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
"""The state ``rollout`` records at every step."""
CONTROL = mujoco.mjtState.mjSTATE_EQ_ACTIVE | mujoco.mjtState.mjSTATE_USERDATA
"""What every step is given: the equality flags, and the base's gravity in the userdata."""


def state_offset(model: mujoco.MjModel, spec: int, part: int) -> int:
    """Index of ``part`` (one mjtState bit) in a state vector of ``spec``."""
    return mujoco.mj_stateSize(model, spec & (part - 1))


def _went_bad(model: mujoco.MjModel, data: mujoco.MjData, warned_before: list[int]) -> bool:
    state = np.empty(mujoco.mj_stateSize(model, STATE))
    mujoco.mj_getState(model, data, state, STATE)
    return not (np.abs(state) < mujoco.mjMAXVAL).all() or warning_counts(data) != warned_before


def _first_bad_step(model: mujoco.MjModel, start: np.ndarray, warmstart: np.ndarray,
                    control: np.ndarray) -> int | None:
    """Replay a chunk step by step (bit-identical to rollout): the first step that went bad.

    Bad: a state value not finite or above mjMAXVAL, or a MuJoCo warning
    (an instability, a full contact or constraint buffer, a bad control).
    """
    scratch = mujoco.MjData(model)
    mujoco.mj_setState(model, scratch, start, STATE)
    scratch.qacc_warmstart[:] = warmstart
    for k in range(control.shape[0]):
        mujoco.mj_setState(model, scratch, control[k], CONTROL)
        warned = warning_counts(scratch)
        mujoco.mj_step(model, scratch)
        if _went_bad(model, scratch, warned):
            return k
    return None


def check_chunk(model: mujoco.MjModel, states: np.ndarray, warned_before: list[int],
                warned_after: list[int], start: np.ndarray, warmstart: np.ndarray,
                control: np.ndarray) -> None:
    """Raise SimulationDivergedError if a chunk of steps went bad, naming the first bad step.

    The chunk (from the state ``start``, its warmstart and per-step
    ``control``) went bad if a row of ``states`` holds a value not finite or
    above mjMAXVAL, or its warning counts rose; a replay on this thread then
    finds the step, and the error names the time at its end with MuJoCo's
    own message from the replay (on threads, several runs' warnings interleave).
    """
    finite = (np.abs(states) < mujoco.mjMAXVAL).all()
    if finite and warned_after == warned_before:
        return
    mjlog.take()
    step = _first_bad_step(model, start, warmstart, control)
    messages = mjlog.take()
    why = f"MuJoCo: {messages[0]}" if messages else "non-finite or exploding state"
    step = states.shape[0] - 1 if step is None else step
    t0 = states[0, state_offset(model, STATE, mujoco.mjtState.mjSTATE_TIME)]
    t = t0 + step * model.opt.timestep
    raise SimulationDivergedError(f"simulation diverged at t = {t:.6f} s ({why})")


def warning_counts(data: mujoco.MjData) -> list[int]:
    """MuJoCo's count of each warning in ``data``."""
    return [int(data.warning[w].number) for w in range(int(mujoco.mjtWarning.mjNWARNING))]


def controls(model: mujoco.MjModel, eq_active: np.ndarray, gravity_m_s2: np.ndarray,
             ground_m_s2: np.ndarray | None, count: int) -> np.ndarray:
    """The :data:`CONTROL` of ``count`` steps, count x ncontrol.

    ``eq_active``: the equality flags, held; ``ground_m_s2``: the base's
    acceleration at each step's start, count x 3 [m/s^2], sent as the gravity
    g - a_g (``gravity_m_s2``: g) with the switch on
    (:mod:`crane_mj.common.basegravity`); None: the base at rest, the switch off.
    """
    eq_at = state_offset(model, CONTROL, mujoco.mjtState.mjSTATE_EQ_ACTIVE)
    user_at = state_offset(model, CONTROL, mujoco.mjtState.mjSTATE_USERDATA)
    control = np.zeros((count, mujoco.mj_stateSize(model, CONTROL)))
    control[:, eq_at:eq_at + model.neq] = eq_active
    if ground_m_s2 is not None:
        control[:, user_at:user_at + basegravity.USERDATA] = basegravity.userdata_rows(
            gravity_m_s2, ground_m_s2)
    return control


def check_room(model: mujoco.MjModel) -> None:
    """CraneError if ``model`` has no room for a base motion (its userdata)."""
    if model.nuserdata < basegravity.USERDATA:
        raise CraneError(f"the model cannot be shaken: the base motion needs <size "
                         f"nuserdata=\"{basegravity.USERDATA}\"/> (it has {model.nuserdata})")


ACCELEROMETER_JOINTS: tuple[str, ...] = ("trolley_z", "weight_z")
"""The slide joints of the bodies carrying the rig's accelerometers (trolley, weight)."""


def _accelerometer_dofs(model: mujoco.MjModel) -> np.ndarray:
    return np.array([model.joint(j).dofadr[0] for j in ACCELEROMETER_JOINTS])


@dataclass
class Samples:
    """A run's samples, as its steps leave them (SI units).

    ``qpos``: the state at each sample time, n x nq; ``qvel``: the velocities
    of :data:`ACCELEROMETER_JOINTS` then [m/s], and ``qvel_after`` one step
    later, n x 2, so that (qvel_after - qvel) / h is their acceleration over
    the step leaving each sample (under the ``discrete`` integrator ``qacc``
    to rounding, what MuJoCo's accelerometers read; ``docs/stepping.md``);
    ``sensors``: the sensor vector of that step, n x nsensordata.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    qvel_after: np.ndarray
    sensors: np.ndarray

    @classmethod
    def starting(cls, model: mujoco.MjModel, data: mujoco.MjData, samples: int) -> Samples:
        """Room for ``samples`` samples, the first being ``data``'s current state."""
        dofs = len(ACCELEROMETER_JOINTS)
        out = cls(np.empty((samples, model.nq)), np.empty((samples, dofs)),
                  np.empty((samples, dofs)), np.empty((samples, model.nsensordata)))
        out.qpos[0], out.qvel[0] = data.qpos, data.qvel[_accelerometer_dofs(model)]
        return out

    def keep(self, model: mujoco.MjModel, states: np.ndarray, sens: np.ndarray, first: int,
             every: int) -> None:
        """Store the samples of a chunk of steps from step ``first``, one every ``every``.

        ``states``, ``sens``: the :data:`STATE` after and the sensors of each
        step of the chunk.
        """
        at = state_offset(model, STATE, mujoco.mjtState.mjSTATE_QPOS)
        qpos = slice(at, at + model.nq)
        qvel = state_offset(model, STATE, mujoco.mjtState.mjSTATE_QVEL) + _accelerometer_dofs(model)
        samples = self.qpos.shape[0]
        if every == 1:  # step k leaves sample k and arrives at sample k + 1
            count = states.shape[0]
            self.sensors[first:first + count] = sens
            self.qvel_after[first:first + count] = states[:, qvel]
            arrive = min(count, samples - 1 - first)
            self.qpos[first + 1:first + 1 + arrive] = states[:arrive, qpos]
            self.qvel[first + 1:first + 1 + arrive] = self.qvel_after[first:first + arrive]
            return
        steps = np.arange(first, first + states.shape[0])
        leaving = steps % every == 0
        self.sensors[steps[leaving] // every] = sens[leaving]
        self.qvel_after[steps[leaving] // every] = states[np.ix_(leaving, qvel)]
        arriving = (steps + 1) % every == 0
        index = (steps[arriving] + 1) // every
        keep = index < samples
        self.qpos[index[keep]] = states[arriving][keep, qpos]
        self.qvel[index[keep]] = states[arriving][np.ix_(keep, qvel)]


@contextmanager
def _restored(array: np.ndarray) -> Iterator[None]:
    """``array``'s values put back after the block, also on error."""
    saved = array.copy()
    try:
        yield
    finally:
        array[:] = saved


def advance(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    samples: int,
    every: int = 1,
    ground_m_s2: np.ndarray | None = None,
) -> Samples:
    """Step ``data`` from its current state and record ``samples`` samples.

    One sample every ``every`` steps (:class:`Samples`).

    ``ground_m_s2``: the base's acceleration (x, y, z) at each step's start,
    (samples - 1) * every + 1 rows [m/s^2], applied as the gravity g - a_g
    (the model's gravity is restored afterwards); None: the base is at rest.
    ``data`` ends one step past the last sample, its time advanced
    accordingly. Raises SimulationDivergedError naming the simulated time.
    """
    from mujoco import rollout

    nstep = (samples - 1) * every + 1
    if ground_m_s2 is not None:
        if ground_m_s2.shape != (nstep, 3):
            raise ValueError(f"ground_m_s2 has shape {ground_m_s2.shape}; expected ({nstep}, 3)")
        check_room(model)
    state = np.empty(mujoco.mj_stateSize(model, STATE))
    mujoco.mj_getState(model, data, state, STATE)
    gravity = model.opt.gravity.copy()
    eq_active = data.eq_active.copy()
    kept = Samples.starting(model, data, samples)
    t0 = data.time
    mjlog.route()
    mjlog.take()
    # the base's gravity callback: native where the cord law's is (threads need both)
    moving = basegravity.applied(callback.installed() == "native") if ground_m_s2 is not None \
        else nullcontext()
    # the arrays rollout records into, reused from chunk to chunk (fresh ones would cost
    # the kernel a page fault every 4 kB)
    first_count = min(CHUNK_STEPS, nstep)
    recorded_states = np.empty((1, first_count, state.size))
    recorded_sensors = np.empty((1, first_count, model.nsensordata))
    with moving, _restored(model.opt.gravity):
        for first in range(0, nstep, CHUNK_STEPS):
            count = min(CHUNK_STEPS, nstep - first)
            ground = None if ground_m_s2 is None else ground_m_s2[first:first + count]
            control = controls(model, eq_active, gravity, ground, count)
            warned, warmstart = warning_counts(data), data.qacc_warmstart.copy()
            states, sens = rollout.rollout(model, data, state, control[None], control_spec=CONTROL,
                                           nstep=count, initial_warmstart=warmstart,
                                           state=recorded_states[:, :count],
                                           sensordata=recorded_sensors[:, :count])
            check_chunk(model, states[0], warned, warning_counts(data), state, warmstart, control)
            kept.keep(model, states[0], sens[0], first, every)
            state = states[0, -1].copy()
    mujoco.mj_setState(model, data, state, STATE)
    data.time = t0 + nstep * model.opt.timestep
    return kept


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
    if guard:
        check(rig, t, samples.sensors)
    ground_z = np.zeros(n) if ground_m_s2 is None else ground_m_s2[::every, 2][:n]
    return _channels(rig, t, samples, ground_z, wall_s, (n - 1) * every + 1)


def bytes_per_sample(model: mujoco.MjModel) -> int:
    """Memory one recorded sample takes: its state, sensors and channels [bytes]."""
    return 8 * (model.nq + 2 * len(ACCELEROMETER_JOINTS) + model.nsensordata + 2 * len(CHANNELS))


def gap_sensors(model: mujoco.MjModel) -> list[str]:
    """Names of the model's distance sensors ``gap_*``: the pairs of bodies that can meet."""
    names = (model.sensor(i).name for i in range(model.nsensor))
    return [n for n in names if n.startswith("gap_")]


def _sensor_bodies(model: mujoco.MjModel, name: str) -> tuple[str, str]:
    """The two bodies a distance sensor measures between."""
    s = model.sensor(name)

    def body(objtype: int, objid: int) -> str:
        if objtype == mujoco.mjtObj.mjOBJ_GEOM:
            objid = int(model.geom_bodyid[objid])
        return model.body(objid).name

    return body(int(s.objtype[0]), int(s.objid[0])), body(int(s.reftype[0]), int(s.refid[0]))


def check(rig: Rig, time_s: np.ndarray, sensors: np.ndarray) -> None:
    """The guard after a run: finite sensors, and no two bodies interpenetrating too deep.

    Raises SimulationDivergedError at the first non-finite sample, and
    InterpenetrationError at the first sample where a ``gap_*`` sensor reads
    below minus the rig's ``guard_penetration_m``, naming the time and the two bodies.
    """
    model = rig.model
    allowed = rig.params.guard_penetration_m
    bad = np.flatnonzero(~np.isfinite(sensors).all(axis=1))
    if bad.size:
        raise SimulationDivergedError(
            f"simulation diverged at t = {time_s[bad[0]]:.6f} s (non-finite sensor readings)"
        )
    for name in gap_sensors(model):
        gap = _sensor(model, sensors, name)[:, 0]
        deep = np.flatnonzero(gap < -allowed)
        if deep.size:
            i = int(deep[0])
            first, second = _sensor_bodies(model, name)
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


def _channels(rig: Rig, t: np.ndarray, samples: Samples, ground_z: np.ndarray, wall: float,
              steps: int) -> Run:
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
        gaps={name: _sensor(model, sensors, name)[:, 0].copy() for name in gap_sensors(model)},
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
