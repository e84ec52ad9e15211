"""The cord law's native callback: the same forces as the Python reference, the same runs."""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Iterator

import mujoco
import numpy as np
import pytest
from mujoco import batch, rollout

from crane_mj.common import runs
from crane_mj.rig import callback, compiled, native
from crane_mj.rig.cordlaw import CordLaw, Mode

LAW = CordLaw.from_params()
OTHER = CordLaw(a_N_m=300.0, b_N_m=2000.0, c_1_m=15.0, d_m=0.07, c3_N_m=800.0,
                linear_N_m=600.0, rest_length_m=0.25)
"""A cord unlike the rig's in every constant: the native law reads them, none is built in."""


def _elongations(law: CordLaw) -> np.ndarray:
    """Elongations [m]: compressed, slack, both pieces of Eq. 1 and far beyond, with the kinks."""
    kinks = [0.0, law.d_m, -law.d_m]
    near = [math.nextafter(k, s) for k in kinks for s in (-1.0, 1.0)]
    return np.concatenate([np.linspace(-0.4, 0.6, 2001), kinks, near, [-0.0, 1e-12, 2.0]])


@pytest.fixture(autouse=True)
def _default_callback() -> Iterator[None]:
    yield
    callback.install()


def test_a_rig_for_one_run_is_python_for_many_native() -> None:
    compiled.make_rig()
    assert callback.installed() == "python"
    compiled.make_rig(native=None)
    assert callback.installed() == "native"
    assert mujoco.get_mjcb_act_bias() is callback.native_act_bias()


@pytest.mark.parametrize("law", [LAW, OTHER], ids=["rig", "other"])
@pytest.mark.parametrize("mode", list(Mode))
def test_native_and_python_callbacks_agree(law: CordLaw, mode: Mode) -> None:
    """Both callbacks on the same model and data, over the law's whole range.

    Tolerance: 1e-12 relative to the force, 1e-12 N absolute near zero (the
    native code compiles cordlaw's own functions, so they are in fact equal).
    """
    r = compiled.make_rig()
    act = r.model.actuator("cord_law").id
    r.model.actuator_biasprm[act, :8] = law.biasprm(mode)
    pointer = callback.native_act_bias()
    x = _elongations(law)
    py, nat, length = np.empty_like(x), np.empty_like(x), law.rest_length_m + x
    for i, li in enumerate(length):
        r.data.actuator_length[act] = li
        py[i] = callback.act_bias(r.model, r.data, act)
        nat[i] = pointer(r.model._address, r.data._address, act)
    np.testing.assert_allclose(nat, py, rtol=1e-12, atol=1e-12)
    assert np.array_equal(nat, py)  # what the first-use check demands, bit for bit
    # and both are the law (at the elongation the callback sees, length - rest)
    expected = -law.tension_array(length - law.rest_length_m, mode)
    np.testing.assert_allclose(py, expected, rtol=1e-14, atol=1e-12)
    assert np.any(py != 0.0)


def _drop(variant: str, native_callback: bool) -> runs.Run:
    r = compiled.make_rig(variant=variant)
    callback.install(native=native_callback)
    assert callback.installed() == ("native" if native_callback else "python")
    return runs.drop(r, 0.5)


@pytest.mark.parametrize("variant", ["nonlinear", "linear"])
def test_runs_are_bit_identical(variant: str) -> None:
    py, nat = _drop(variant, False), _drop(variant, True)
    compared = 0
    for f in dataclasses.fields(runs.Run):
        a, b = getattr(py, f.name), getattr(nat, f.name)
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b), f.name
            compared += 1
    assert py.gaps.keys() == nat.gaps.keys()
    for key in py.gaps:
        assert np.array_equal(py.gaps[key], nat.gaps[key]), key
    assert compared == 14
    assert np.max(py.cord_tension) > 10.0  # the cord did carry the weight


def test_threaded_rollout_is_the_serial_one() -> None:
    """Two states on two threads with the native callback: the same as one after the other."""
    r = compiled.make_rig()
    callback.install(native=True)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = np.empty((2, mujoco.mj_stateSize(r.model, spec)))
    for row, key in zip(states, ("held_law", "hanging_law"), strict=True):
        mujoco.mj_resetDataKeyframe(r.model, r.data, r.model.key(key).id)
        mujoco.mj_getState(r.model, r.data, row, spec)
    datas = [mujoco.MjData(r.model) for _ in range(2)]
    serial, _ = rollout.rollout(r.model, datas[0], states, nstep=500)
    threaded, _ = rollout.rollout(r.model, datas, states, nstep=500)
    assert np.array_equal(serial, threaded)
    assert not np.array_equal(serial[0], serial[1])


def test_batch_takes_the_native_callback() -> None:
    """mujoco.batch accepts only C callbacks: the native one steps as one MjData does."""
    r = compiled.make_rig()
    callback.install(native=True)
    key = r.model.key("hanging_law").id
    b = batch.Batch(r.model, 2, 2)
    b.reset(keyframe=key)
    b.step(nstep=200)
    mujoco.mj_resetDataKeyframe(r.model, r.data, key)
    mujoco.mj_step(r.model, r.data, 200)
    assert np.array_equal(b.qpos, np.tile(r.data.qpos, (2, 1)))
    callback.install(native=False)
    with pytest.raises(ValueError, match="mjcb_act_bias"):
        b.step()


def test_a_wrong_offset_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    real = native.field_offset
    monkeypatch.setattr(native, "field_offset",
                        lambda struct, name: real(struct, name) + (8 if struct == "mjData" else 0))
    with pytest.raises(callback.NativeUnavailableError, match="actuator_length is not at byte"):
        callback._checked_native()


def test_fallback_warns_once(monkeypatch: pytest.MonkeyPatch) -> None:
    def unavailable() -> object:
        raise callback.NativeUnavailableError("switched off by the test")

    monkeypatch.setattr(callback, "native_act_bias", unavailable)
    monkeypatch.setattr(callback, "_warned", False)
    mujoco.set_mjcb_act_bias(None)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        callback.install()
        compiled.make_rig()  # installs again
        callback.install()
    assert [str(w.message) for w in caught if w.category is RuntimeWarning] == [
        "the cord law runs as a Python callback, which holds the GIL "
        "(no native callback: switched off by the test)"]
    assert callback.installed() == "python"
    with pytest.raises(callback.NativeUnavailableError, match="switched off"):
        callback.install(native=True)


def test_explicit_python_callback() -> None:
    callback.install(native=False)
    assert mujoco.get_mjcb_act_bias() is callback.act_bias
    assert callback.installed() == "python"
    mujoco.set_mjcb_act_bias(None)
    assert callback.installed() is None


def test_native_law_brings_the_zero_clock() -> None:
    """With the native law MuJoCo's stage timers read the native zero clock (they count
    calls, zero durations); with the Python law MuJoCo's own clock is back, and a
    clock some other code installed is left alone."""
    from crane_mj.common import clock

    r = compiled.make_rig()
    callback.install(native=True)
    assert clock.installed()
    mujoco.mj_step(r.model, r.data, 10)
    timer = r.data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    assert timer.number == 10 and timer.duration == 0.0
    callback.install(native=False)
    assert mujoco.get_mjcb_time() is None
    mujoco.mj_step(r.model, r.data, 10)
    assert r.data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration > 0.0
    from numba import cfunc, types

    other = cfunc(types.float64())(lambda: 1.0)  # another tool's native clock (it owns the code)
    own = other.ctypes
    mujoco.set_mjcb_time(own)
    try:
        callback.install(native=None)
        assert mujoco.get_mjcb_time() is own
        callback.install(native=False)
        assert mujoco.get_mjcb_time() is own
    finally:
        mujoco.set_mjcb_time(None)
        callback.install(native=False)
