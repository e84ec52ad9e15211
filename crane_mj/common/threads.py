"""Many runs of one rig stepped together on MuJoCo's threads (``mujoco.batch``).

:class:`ThreadedRuns` keeps a slot per run in flight, on ``nthread`` threads
(the caller's among them). Each call of :meth:`ThreadedRuns.step` advances
every run in flight by the same number of steps (at most
``stepping.CHUNK_STEPS``, at most the steps the shortest one has left), so
each run stops at its own length, and a slot freed by a finished run takes
the next. A run's state (warmstart included) stays in its slot between calls,
each run has its own copy of the model (the base-gravity callback writes it),
and each is checked after every call as :func:`crane_mj.common.stepping.advance`
checks a chunk: its samples are bit for bit those of the one-run path
(tests/test_batch.py), and a run that diverges fails alone. Both callbacks
must be native (the batch refuses Python ones): they are installed before
every step (:func:`unavailable`). Units as in :mod:`crane_mj.common.stepping`.
See ``docs/scale.md`` (Threads and batches).
"""

from __future__ import annotations

import copy
import threading
import time
from collections.abc import Hashable
from dataclasses import dataclass

import mujoco
import numpy as np
from mujoco import batch

from crane_mj.common import basegravity, mjlog, stepping
from crane_mj.common.errors import SimulationError
from crane_mj.rig import callback
from crane_mj.rig.compiled import Rig

_SLOT_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
"""What a slot of the batch holds: a run's whole state, its warmstart included."""


class _Rooms:
    """Sample arrays handed back by finished runs, for this process's next runs to write into.

    Fresh arrays of a long run cost the kernel a page fault every 4 kB (about 3 %
    of a campaign's CPU). One set of rooms serves every batch of the process
    (a campaign's worker runs many batches), per shape of a sample (a rig's nq
    and sensors); runs take the smallest room that fits, and at most as many
    rooms wait as runs step at once (so a process holds no more than it did
    while a run stepped and the last one's row was computed). Rooms are handed
    back from the thread that computes the rows, so the lists are locked.
    """

    def __init__(self) -> None:
        self._keep = 0
        self._free: dict[tuple[int, ...], list[stepping.Samples]] = {}
        self._lock = threading.Lock()

    def expect(self, slots: int) -> None:
        """Keep up to ``slots`` rooms of a shape (the most slots a batch here has)."""
        with self._lock:
            self._keep = max(self._keep, slots)

    def take(self, samples: int, shape: tuple[int, ...]) -> stepping.Samples | None:
        """The smallest room of at least ``samples`` samples of ``shape``, or None."""
        with self._lock:
            free = self._free.get(shape, [])
            fits = [r for r in free if r.capacity >= samples]
            if not fits:
                return None
            room = min(fits, key=lambda r: r.capacity)
            free.remove(room)
            return room

    def give_back(self, room: stepping.Samples) -> None:
        """Let the next runs write into ``room`` (the largest are kept)."""
        with self._lock:
            free = self._free.setdefault(room.sample_widths, [])
            free.append(room)
            free.sort(key=lambda r: -r.capacity)
            del free[self._keep:]


_ROOMS = _Rooms()
"""The rooms of this process's runs on threads."""


@dataclass
class Finished:
    """A run that left its slot: its samples (as ``stepping.advance`` returns them) or its error.

    ``wall_s``: the wall time from its first step to its last [s], shared
    with the runs stepped beside it. :meth:`release` hands its arrays to the
    next runs: call it once nothing reads them any more (not its samples, nor a
    ``Run`` made from them).
    """

    key: Hashable
    samples: stepping.Samples | None
    wall_s: float
    error: SimulationError | None = None
    room: stepping.Samples | None = None

    def release(self) -> None:
        """Give the arrays back to the runs still to start (once; later calls do nothing)."""
        if self.room is not None:
            _ROOMS.give_back(self.room)
        self.samples = self.room = None


@dataclass
class _Lane:
    """A run in a slot: how far it is and where its samples go."""

    key: Hashable
    every: int
    nstep: int
    ground: np.ndarray | None
    eq_active: np.ndarray
    samples: stepping.Samples
    room: stepping.Samples
    started: float
    done: int = 0


def unavailable() -> str | None:
    """Why runs cannot go on threads in this process, or None, having installed both callbacks.

    Both must be native; they are installed here (``make_rig()`` for one run
    installs the Python cord law for the whole process; the native one gives
    the same forces bit for bit).
    """
    callback.install(None)
    if callback.installed() != "native":
        return "the cord law's callback cannot be native"
    try:
        basegravity.install_native()
    except RuntimeError as e:
        return str(e)
    return None


class ThreadedRuns:
    """Up to ``slots`` runs of ``rig``'s model at once, on ``nthread`` threads.

    The model is taken as it is now (its timestep, its variant); ``rig.data``
    serves to set up each run's start (:meth:`start`).

    Raises:
        RuntimeError: a callback is not native (``make_rig(native=None)``).
    """

    def __init__(self, rig: Rig, slots: int, nthread: int) -> None:
        """A batch of ``slots`` simulations, a model copy each."""
        why = unavailable()
        if why is not None:
            raise RuntimeError(f"no threaded runs: {why}")
        mjlog.route()
        self.rig = rig
        model = rig.model
        self._gravity = model.opt.gravity.copy()
        self._models = [copy.copy(model) for _ in range(slots)]
        self._batch = batch.Batch(model, slots, nthread)
        self._batch.set_models(self._models)
        self._lanes: list[_Lane | None] = [None] * slots
        self._scratch = mujoco.MjData(model)
        self._out_arrays: dict = {}
        _ROOMS.expect(slots)

    @property
    def free(self) -> int:
        """Slots free for a new run."""
        return sum(lane is None for lane in self._lanes)

    @property
    def running(self) -> int:
        """Runs in flight."""
        return len(self._lanes) - self.free

    def start(self, key: Hashable, samples: int, every: int = 1,
              ground_m_s2: np.ndarray | None = None) -> None:
        """Start a run from ``rig.data``'s current state in a free slot (ValueError if none).

        As :func:`crane_mj.common.stepping.advance`: ``samples`` samples, one
        every ``every`` steps; ``ground_m_s2``, the base's acceleration at
        every step [m/s^2], (samples - 1) * every + 1 rows, or None.
        """
        slot = self._lanes.index(None) if None in self._lanes else None
        if slot is None:
            raise ValueError("no free slot")
        nstep = (samples - 1) * every + 1
        if ground_m_s2 is not None:
            if ground_m_s2.shape != (nstep, 3):
                raise ValueError(f"ground_m_s2 has shape {ground_m_s2.shape}; "
                                 f"expected ({nstep}, 3)")
            stepping.check_room(self.rig.model)
        # as rollout starts a run: its physical state and warmstart, every input at its default
        model, data, scratch = self.rig.model, self.rig.data, self._scratch
        state = np.empty(mujoco.mj_stateSize(model, stepping.STATE))
        mujoco.mj_getState(model, data, state, stepping.STATE)
        mujoco.mj_resetData(model, scratch)
        mujoco.mj_setState(model, scratch, state, stepping.STATE)
        scratch.qacc_warmstart[:] = data.qacc_warmstart
        mujoco.mj_getState(model, scratch, self._batch.state[slot], _SLOT_STATE)
        self._models[slot].opt.gravity[:] = self._gravity
        room = _ROOMS.take(samples, stepping.Samples.widths(model))
        kept = stepping.Samples.starting(model, data, samples, room)
        self._lanes[slot] = _Lane(key, every, nstep, ground_m_s2, data.eq_active.copy(), kept,
                                  kept if room is None else room, time.perf_counter())

    def _out(self, runs: int, count: int) -> dict:
        """The arrays a rollout of ``runs`` runs and ``count`` steps records into.

        Reused from call to call: fresh ones would cost the kernel a page fault
        every 4 kB.
        """
        arrays = self._out_arrays
        if not arrays or arrays["sensordata"].shape[:2] != (runs, count):
            model = self.rig.model
            arrays = self._out_arrays = {
                stepping.STATE: np.empty((runs, count, mujoco.mj_stateSize(model, stepping.STATE))),
                "sensordata": np.empty((runs, count, model.nsensordata))}
        return dict(arrays)

    def _start_of(self, row: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (state, warmstart) of a slot's row, as ``stepping.check_chunk`` replays from."""
        mujoco.mj_setState(self.rig.model, self._scratch, row, _SLOT_STATE)
        state = np.empty(mujoco.mj_stateSize(self.rig.model, stepping.STATE))
        mujoco.mj_getState(self.rig.model, self._scratch, state, stepping.STATE)
        return state, self._scratch.qacc_warmstart.copy()

    def step(self) -> list[Finished]:
        """Advance every run in flight; the runs that finished or failed in it."""
        ids = np.flatnonzero([lane is not None for lane in self._lanes]).astype(np.int32)
        if not ids.size:
            return []
        why = unavailable()  # another make_rig() of this process may have installed Python's
        if why is not None:
            raise RuntimeError(f"no threaded runs: {why}")
        lanes = [self._lanes[i] for i in ids]
        count = min(stepping.CHUNK_STEPS, *(lane.nstep - lane.done for lane in lanes))
        model = self.rig.model
        control = np.stack([
            stepping.controls(model, lane.eq_active, self._gravity,
                              None if lane.ground is None
                              else lane.ground[lane.done:lane.done + count], count)
            for lane in lanes])
        rows = self._batch.state[ids].copy()
        warned = self._batch.warning[ids, :, 1].copy()
        out = self._out(ids.size, count)
        mjlog.take()
        errors: dict[int, str] = {}
        try:
            self._batch.rollout(count, control, stepping.CONTROL,
                                record=(stepping.STATE, "sensordata"), ids=ids, out=out)
        except batch.SimulationError as exc:
            errors = {int(i): self._batch.error(int(i)) for i in exc.ids}
        finished = []
        for k, (slot, lane) in enumerate(zip(ids, lanes, strict=True)):
            error = None
            if int(slot) in errors:
                error = SimulationError(f"MuJoCo error: {errors[int(slot)]}")
            else:
                try:
                    start, warmstart = self._start_of(rows[k])
                    stepping.check_chunk(self._models[slot], out[stepping.STATE][k],
                                         list(warned[k]), list(self._batch.warning[slot, :, 1]),
                                         start, warmstart, control[k])
                except SimulationError as exc:
                    error = exc
            if error is None:
                lane.samples.keep(model, out[stepping.STATE][k], out["sensordata"][k], lane.done,
                                  lane.every)
                lane.done += count
                if lane.done < lane.nstep:
                    continue
            wall = time.perf_counter() - lane.started
            if error:
                _ROOMS.give_back(lane.room)
                finished.append(Finished(lane.key, None, wall, error))
            else:
                finished.append(Finished(lane.key, lane.samples, wall, None, lane.room))
            self._lanes[slot] = None
        return finished
