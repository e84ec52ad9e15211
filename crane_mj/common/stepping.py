"""The stepping engine: a rig's steps in MuJoCo's ``rollout`` chunks, and what they record.

:func:`advance` hands the steps to ``rollout``, :data:`CHUNK_STEPS` at a time,
with each step's inputs (:func:`controls`: the equality flags, the base's
gravity), checks each chunk (:func:`check_chunk`: a divergence names its first
bad step) and keeps the samples (:class:`Samples`). :mod:`crane_mj.common.threads`
shares these pieces; :mod:`crane_mj.common.runs` turns samples into a run's
channels. How a run is stepped and sampled, and when it counts as diverged:
``docs/stepping.md``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass

import mujoco
import numpy as np

from crane_mj.common import basegravity, mjlog
from crane_mj.common.errors import CraneError, SimulationDivergedError
from crane_mj.rig import callback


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
    def starting(cls, model: mujoco.MjModel, data: mujoco.MjData, samples: int,
                 room: Samples | None = None) -> Samples:
        """Room for ``samples`` samples, the first being ``data``'s current state.

        ``room``: arrays to take the first ``samples`` rows of (views), at least
        that long; None: new ones.
        """
        if room is None:
            nq, dofs, nsensor = cls.widths(model)
            room = cls(np.empty((samples, nq)), np.empty((samples, dofs)),
                       np.empty((samples, dofs)), np.empty((samples, nsensor)))
        out = cls(room.qpos[:samples], room.qvel[:samples], room.qvel_after[:samples],
                  room.sensors[:samples])
        out.qpos[0], out.qvel[0] = data.qpos, data.qvel[_accelerometer_dofs(model)]
        return out

    @staticmethod
    def widths(model: mujoco.MjModel) -> tuple[int, int, int]:
        """The widths of a sample of ``model``: qpos, the velocities kept, the sensors."""
        return model.nq, len(ACCELEROMETER_JOINTS), model.nsensordata

    @property
    def capacity(self) -> int:
        """Samples its arrays hold."""
        return self.qpos.shape[0]

    @property
    def sample_widths(self) -> tuple[int, int, int]:
        """The widths of its samples, as :meth:`widths` of its model."""
        return self.qpos.shape[1], self.qvel.shape[1], self.sensors.shape[1]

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
