"""Many shakes on MuJoCo's threads: bit for bit the one-run path, a failing run fails alone,
and the campaign's batches give the rows ``run_one`` gives."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from crane_mj.campaign import batch, executors, runner
from crane_mj.campaign.definition import Campaign, LimitState, RecordRef
from crane_mj.common import basegravity, runs, stepping, threads
from crane_mj.common.errors import CraneError, InterpenetrationError, SimulationDivergedError
from crane_mj.rig import callback
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation, response, sources
from crane_mj.seismic.motion import STANDARD_GRAVITY_M_S2

H = 2e-4


def _synthetic(seed: int, duration_s: float, pga_g: float, component: str,
               dt_s: float = H) -> excitation.BaseMotion:
    loaded = sources.load_motion(sources.Source(synthetic=seed), dt_s, duration_s)
    return excitation.base_motion(loaded.motion, component, loaded.duration_s, dt_s, pga_g)


def _sine(freq_hz: float, amplitude_m_s2: float, duration_s: float) -> excitation.BaseMotion:
    t = np.arange(int(round(duration_s / H)) + 1) * H
    acc = amplitude_m_s2 * np.sin(2 * math.pi * freq_hz * t)
    pga = amplitude_m_s2 / STANDARD_GRAVITY_M_S2
    return excitation.BaseMotion("sine", "test sine", "vertical", H, acc, np.zeros_like(acc),
                                 pga, 1.0, pga, None)


def _assert_same(one: response.ShakeResult, many: response.ShakeResult, rig) -> None:
    """Every channel of the Run and every key of the summary equal (but the wall time)."""
    for f in dataclasses.fields(runs.Run):
        value = getattr(one.run, f.name)
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, getattr(many.run, f.name)), f.name
    assert one.run.gaps.keys() == many.run.gaps.keys()
    for key, gap in one.run.gaps.items():
        assert np.array_equal(gap, many.run.gaps[key]), key
    a, b = response.summary(rig, one), response.summary(rig, many)
    assert a.keys() == b.keys()
    for key in a:
        if key != "wall_time_s":
            assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key


@pytest.fixture(scope="module")
def bases() -> list[excitation.BaseMotion]:
    """Four motions of different lengths, components and strengths (uplift at 1.2 g)."""
    return [_synthetic(1, 1.1, 0.3, "vertical"), _synthetic(2, 0.45, 1.2, "both"),
            _synthetic(3, 0.8, 0.5, "horizontal"), _synthetic(4, 0.2, 0.8, "vertical")]


@pytest.mark.parametrize("variant", ["nonlinear", "linear"])
def test_threads_give_the_one_run_path_bit_for_bit(monkeypatch: pytest.MonkeyPatch,
                                                   bases: list[excitation.BaseMotion],
                                                   variant: str) -> None:
    """Shakes of four lengths on 2 threads in 3 slots' worth of chunks (1700 steps, so the
    runs end inside chunks and the calls shorten to the shortest run's remainder), against
    each shaken alone: np.array_equal on every channel and summary key."""
    monkeypatch.setattr(stepping, "CHUNK_STEPS", 1700)
    rig = make_rig(variant=variant, native=None)
    alone = [response.shake(rig, b) for b in bases]
    together = response.shakes(rig, bases, 2)
    for one, many in zip(alone, together, strict=True):
        assert isinstance(many, response.ShakeResult)
        _assert_same(one, many, rig)
    assert rig.model.opt.timestep == H and rig.model.opt.gravity[2] == -rig.params.gravity_m_s2


def test_a_failing_shake_fails_alone(bases: list[excitation.BaseMotion]) -> None:
    """A shake that diverges and one that fails the guard, between good ones: each fails
    with the one-run path's error, to the letter; the others are bit for bit unaffected."""
    rig = make_rig(native=None)
    mixed = [bases[0], _sine(20.0, 1e5, 0.3), bases[3], _sine(5.0, 2000.0, 0.3), bases[1]]
    expected: list[object] = []
    for base in mixed:
        try:
            expected.append(response.shake(rig, base))
        except CraneError as exc:
            expected.append(exc)
    assert isinstance(expected[1], SimulationDivergedError)
    assert isinstance(expected[3], InterpenetrationError)
    together = response.shakes(rig, mixed, 2)
    for one, many in zip(expected, together, strict=True):
        if isinstance(one, CraneError):
            assert type(many) is type(one) and str(many) == str(one)
        else:
            _assert_same(one, many, rig)


def test_motions_at_other_steps_are_grouped(bases: list[excitation.BaseMotion]) -> None:
    """A motion at half the step runs at its own step, as shake runs it; the model's
    timestep comes back."""
    rig = make_rig(native=None)
    fine = _synthetic(5, 0.3, 0.4, "vertical", H / 2)
    alone = [response.shake(rig, b) for b in (bases[3], fine)]
    together = response.shakes(rig, [bases[3], fine], 2)
    for one, many in zip(alone, together, strict=True):
        _assert_same(one, many, rig)
    assert rig.model.opt.timestep == H


def test_a_rig_for_one_run_between_steps_does_not_stop_the_threads(
        bases: list[excitation.BaseMotion]) -> None:
    """make_rig() for one run installs the Python cord law for the whole process, which the
    batch refuses: the threads put the native callbacks back before every step, and the
    shakes come out bit for bit."""
    rig = make_rig(native=None)
    alone = [response.shake(rig, b) for b in bases[:2]]
    threaded = response.Shakes(rig, 2)
    for i, base in enumerate(bases[:2]):
        threaded.start(i, base)
    ended = threaded.step()
    make_rig()
    assert callback.installed() == "python"
    while threaded.running:
        ended += threaded.step()
    assert callback.installed() == "native" and threads.unavailable() is None
    for done in ended:
        _assert_same(alone[done.key], done.result(), rig)


def test_a_model_without_room_for_the_base_motion_is_refused() -> None:
    xml = '<mujoco><worldbody><body><joint type="slide"/><geom size="0.1"/></body></worldbody>' \
          '</mujoco>'
    model = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(CraneError, match='nuserdata="4"'):
        stepping.advance(model, mujoco.MjData(model), 3, 1, np.zeros((3, 3)))


def test_gravity_restored_and_drops_untouched() -> None:
    """After a shake (even one that diverged) the model's gravity is its own again, and
    the base-gravity callback leaves a drop alone (its switch off): a drop with the
    native callback installed is bit for bit the drop without it."""
    rig = make_rig(native=None)
    g = rig.model.opt.gravity.copy()
    with pytest.raises(SimulationDivergedError):
        response.shake(rig, _sine(20.0, 1e5, 0.1))
    assert np.array_equal(rig.model.opt.gravity, g)
    basegravity.install_native()
    with_callback = runs.drop(rig, 0.2)
    mujoco.set_mjcb_passive(None)
    without = runs.drop(rig, 0.2)
    for f in dataclasses.fields(runs.Run):
        value = getattr(with_callback, f.name)
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, getattr(without, f.name)), f.name


def _campaign() -> Campaign:
    records = (RecordRef("synthetic:0", sources.Source(synthetic=0)),
               RecordRef("synthetic:1", sources.Source(synthetic=1)))
    return Campaign("synthetic:2", records, "pga", LimitState("strain", 800.0), "stripes",
                    (0.3, 0.6, 300.0), None, "nonlinear", "vertical", 0.5, H)


def _physics(row: dict) -> dict:
    return {k: v for k, v in row.items() if k != "wall_time_s"}


def _specs_and_rows() -> tuple[list, list[dict]]:
    campaign = _campaign()
    specs = [campaign.spec(r, x) for r in campaign.records for x in campaign.levels]
    return specs, [runner.run_one(s) for s in specs]


def test_a_batch_gives_run_ones_rows() -> None:
    """run_batch on 2 threads against run_one, row by row (the 300 g runs fail their
    guard: failed rows, as run_one gives them); a record that cannot be loaded is its
    CraneError, in its place."""
    specs, expected = _specs_and_rows()
    assert [r["status"] for r in expected] == ["ok", "ok", "failed"] * 2
    bad = dataclasses.replace(specs[0], record=RecordRef("file:none", sources.Source(
        record=Path("/no/such/record.AT2"))))
    outcomes = batch.run_batch([*specs[:3], bad, *specs[3:]], 2)
    assert isinstance(outcomes[3], CraneError)
    rows = outcomes[:3] + outcomes[4:]
    assert [_physics(r) for r in rows] == [_physics(r) for r in expected]


@pytest.mark.slow
def test_local_pools_of_batches_give_run_ones_rows() -> None:
    """The local executor's shapes, one process of 2 threads and two of 1, through the
    executor interface: run_one's rows."""
    specs, expected = _specs_and_rows()
    for workers, threads_each in ((1, 2), (2, 1)):
        pool = executors.LocalPool(workers, threads_each)
        try:
            futures = [pool.submit(s) for s in specs]
            while not all(f.done() for f in futures):
                pool.wait_any([f for f in futures if not f.done()])
            assert [_physics(f.result()) for f in futures] == [_physics(r) for r in expected]
        finally:
            pool.close()


def test_task_batches_settle_each_run() -> None:
    """Runs held until the wait, sent in tasks of at most 2; a task that dies fails its runs."""
    campaign = _campaign()
    specs = [campaign.spec(r, x) for r in campaign.records for x in campaign.levels]
    sent: list[list] = []
    local = cf.ThreadPoolExecutor(1)

    def send(chunk: list) -> cf.Future:
        sent.append(chunk)
        if len(sent) == 2:
            return local.submit(lambda: (_ for _ in ()).throw(RuntimeError("worker died")))
        return local.submit(lambda: [{"spec": s.level_g} for s in chunk])

    tasks = batch.TaskBatches(send, lambda fs: set(cf.wait(fs, return_when="FIRST_COMPLETED")
                                                  .done), 2)
    futures = [tasks.submit(s) for s in specs]
    assert not sent
    done: set = set()
    while len(done) < len(futures):
        done |= tasks.wait_any([f for f in futures if f not in done])
    assert [len(c) for c in sent] == [2, 2, 2]
    for i, f in enumerate(futures):
        if i in (2, 3):
            assert isinstance(f.exception(), RuntimeError)
        else:
            assert f.result() == {"spec": specs[i].level_g}
    local.shutdown()


def test_python_and_native_callbacks_shake_alike(bases: list[excitation.BaseMotion]) -> None:
    """A shake on the Python callbacks (a rig for one run: the cord law and the base's
    gravity in Python) equals the native one bit for bit."""
    python_rig = make_rig(native=False)
    mujoco.set_mjcb_passive(None)  # as in a fresh process: no native callback yet
    try:
        python = response.shake(python_rig, bases[1])
        assert basegravity.installed() is None  # the Python one only while it shakes
    finally:
        callback.install()
    native_rig = make_rig(native=None)
    _assert_same(python, response.shake(native_rig, bases[1]), native_rig)
    assert basegravity.installed() == "native"


def test_released_arrays_serve_the_next_runs_bit_for_bit(
        bases: list[excitation.BaseMotion], monkeypatch: pytest.MonkeyPatch) -> None:
    """A shake whose result was released hands its arrays to the next (the longest first,
    so each later one fits in them): the next writes into the same memory, and every
    result is still the one-run path's."""
    monkeypatch.setattr(threads, "_ROOMS", threads._Rooms())  # none from other tests
    rig = make_rig(native=None)
    alone = [response.shake(rig, b) for b in bases]
    order = sorted(range(len(bases)), key=lambda i: -bases[i].duration_s)
    shakes = response.Shakes(rig, 1)
    memory = []
    for i in order:
        shakes.start(i, bases[i])
        (ended,) = shakes.step() or [None]
        while ended is None:
            (ended,) = shakes.step() or [None]
        _assert_same(alone[i], ended.result(), rig)
        memory.append(ended.done.samples.qpos)
        ended.release()
        assert ended.done.samples is None
    assert all(np.shares_memory(memory[0], later) for later in memory[1:])
