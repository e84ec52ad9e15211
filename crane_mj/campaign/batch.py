"""A campaign's runs on threads: many shakes in one process, each row as ``run_one`` gives it.

The shakes go through :class:`crane_mj.seismic.response.Shakes` (MuJoCo's
``mujoco.batch`` threads, native callbacks), each run's row bit for bit that
of :func:`crane_mj.campaign.runner.run_one` but its wall time; a run that
diverges or fails its guard is a failed row, the others go on. Entry points:

- :func:`run_batch`: a list of runs on this process's threads, an outcome
  (row, or the CraneError that stopped it before it shook) each: a Dask
  task, or any caller's share of a campaign;
- :class:`TaskBatches`: per-run futures over tasks that each run a batch
  (the local process pool's and the Dask executor's).

Threads: one per core by default. Without the native callbacks
(:func:`crane_mj.common.threads.unavailable`) the runs go one at a time.
See ``docs/scale.md`` (Threads and batches).
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
import math
import os
import socket
from collections.abc import Callable, Hashable, Iterable, Sequence
from typing import Any

from crane_mj.campaign import runner
from crane_mj.campaign.definition import RunSpec
from crane_mj.common import threads
from crane_mj.common.errors import CraneError
from crane_mj.rig.rigparams import RigParams
from crane_mj.seismic import response

Outcome = dict[str, Any] | CraneError
"""A run's row, or the CraneError raised before it shook (a record that cannot be loaded)."""


def threads_here() -> int:
    """Threads a batch uses by default: the cores of this machine."""
    return os.cpu_count() or 1


def machine() -> tuple[str, int]:
    """This machine's host name and cores (what a Dask worker reports)."""
    return socket.gethostname(), threads_here()


class _Runs:
    """The runs in flight on ``nthread`` threads: a :class:`~response.Shakes` per variant."""

    def __init__(self, nthread: int, slots: int | None = None) -> None:
        self._nthread, self._slots = nthread, slots
        self._shakes: dict[tuple[str, RigParams], response.Shakes] = {}
        self._flight: dict[Hashable, tuple[RunSpec, Any, dict[str, Any]]] = {}

    @property
    def running(self) -> int:
        """Runs in flight."""
        return len(self._flight)

    def free(self, spec: RunSpec) -> bool:
        """Whether ``spec`` can start now."""
        shakes = self._shakes.get((spec.variant, spec.rig))
        return shakes.free > 0 if shakes is not None else True

    def start(self, key: Hashable, spec: RunSpec) -> Outcome | None:
        """Start ``spec``; its outcome if it ended at once (a failed row, a CraneError)."""
        try:
            rig, applied, row = runner.prepare(spec)
        except CraneError as exc:
            return exc
        if threads.unavailable() is not None:  # no native callbacks: one run at a time
            try:
                result: response.ShakeResult | CraneError = response.shake(rig, applied)
            except CraneError as exc:
                result = exc
            return runner.finish(spec, rig, row, result)
        shakes = self._shakes.get((spec.variant, spec.rig))
        if shakes is None:
            shakes = self._shakes[spec.variant, spec.rig] = response.Shakes(
                rig, self._nthread, self._slots)
        try:
            shakes.start(key, applied)
        except CraneError as exc:  # as response.shake raises it before stepping
            return runner.finish(spec, rig, row, exc)
        self._flight[key] = spec, rig, row
        return None

    def step(self) -> list[tuple[Hashable, Callable[[], Outcome]]]:
        """Advance every run in flight; (key, what computes its row) of those that ended.

        The rows are Python work, to run on another thread while the next step runs.
        """
        ended = []
        for shakes in self._shakes.values():
            if not shakes.running:
                continue
            for done in shakes.step():
                spec, rig, row = self._flight.pop(done.key)
                ended.append((done.key, functools.partial(_row, spec, rig, row, done)))
        return ended


def _row(spec: RunSpec, rig: Any, row: dict[str, Any], done: response.Ended) -> Outcome:
    """The row of a shake that ended; its arrays then go to the runs still to start."""
    try:
        return runner.finish(spec, rig, row, done.result())
    finally:
        done.release()


def run_batch(specs: Sequence[RunSpec], nthread: int | None = None) -> list[Outcome]:
    """The outcome of each of ``specs``, in order, run on ``nthread`` threads (default: cores).

    A run starts as soon as a thread is free, in the order given; the rows of
    those that ended are computed on a helper thread while the next ones step.
    """
    runs = _Runs(nthread or threads_here())
    out: list[Any] = [None] * len(specs)
    todo = list(enumerate(specs))
    with cf.ThreadPoolExecutor(1, thread_name_prefix="crane-mj-rows") as rows:
        while todo or runs.running:
            while todo and runs.free(todo[0][1]):
                i, spec = todo.pop(0)
                out[i] = runs.start(i, spec)
            for i, row in runs.step():
                out[i] = rows.submit(row)
    return [o.result() if isinstance(o, cf.Future) else o for o in out]


def _settle(future: cf.Future, outcome: Outcome) -> None:
    """Complete ``future`` with a row, or fail it with the CraneError."""
    if isinstance(outcome, CraneError):
        future.set_exception(outcome)
    else:
        future.set_result(outcome)


class TaskBatches:
    """Per-run futures over tasks of many runs (:func:`run_batch` on a worker's threads).

    ``send(specs)`` starts a task and gives its future; ``wait(futures)`` blocks
    until some are done and gives those. Runs submitted are held until the
    next :meth:`wait_any`, which sends them in tasks of at most ``size``: the
    futures complete only through :meth:`wait_any`, as the campaign driver waits.
    """

    def __init__(self, send: Callable[[list[RunSpec]], Any],
                 wait: Callable[[list[Any]], set[Any]], size: int) -> None:
        """Nothing is sent until the first wait."""
        self._send, self._wait, self.size = send, wait, size
        self._held: list[tuple[RunSpec, cf.Future]] = []
        self._tasks: dict[Any, list[cf.Future]] = {}

    def submit(self, spec: RunSpec) -> cf.Future:
        """Hold ``spec``; its future (the row, or the CraneError or death that stopped it)."""
        future: cf.Future = cf.Future()
        self._held.append((spec, future))
        return future

    def wait_any(self, futures: Iterable[cf.Future]) -> set[cf.Future]:
        """Send the held runs, then block until one of ``futures`` is done; the done ones."""
        futures = list(futures)
        if self._held:
            tasks = max(1, math.ceil(len(self._held) / self.size))
            share = math.ceil(len(self._held) / tasks)
            for first in range(0, len(self._held), share):
                chunk = self._held[first:first + share]
                self._tasks[self._send([s for s, _ in chunk])] = [f for _, f in chunk]
            self._held = []
        while not (done := {f for f in futures if f.done()}):
            if not self._tasks:
                raise ValueError("waiting for runs that were never submitted here")
            for task in self._wait(list(self._tasks)):
                mine = self._tasks.pop(task)
                try:
                    outcomes = task.result()
                except Exception as exc:  # the task died: each of its runs says so
                    for future in mine:
                        future.set_exception(exc)
                    continue
                for future, outcome in zip(mine, outcomes, strict=True):
                    _settle(future, outcome)
        return done
