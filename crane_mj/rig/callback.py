"""The cord law inside MuJoCo: the ``cord_law`` actuator's bias callback.

The actuator's transmission is the ``cord`` tendon, so its bias is a force
along the cord: MuJoCo maps it to the joints through the tendon's moment arms.
The callback reads the law and its mode from the model's ``actuator_biasprm``
through :func:`crane_mj.rig.cordlaw.bias_tension`; the bias is minus the
tension (a tension shortens the tendon).

Every variant's cord goes through this callback, so MuJoCo integrates the cord
force explicitly (semi-implicit Euler, no numerical damping of the 1.96 Hz
weight mode). As the cord tendon's own spring it would enter the ``discrete``
integrator's implicit metric, whose backward-Euler dissipation (about
omega h / 2) made the linear rig's resonance 8 % low at 0.5 ms
(tests/test_shake.py).

MuJoCo callbacks are global per process; this one serves every rig in the
process because it reads its law from the model it is called with.

:func:`act_bias` is the reference, in Python: MuJoCo takes the GIL for every
call, which serialises ``mujoco.rollout``'s threads, and ``mujoco.batch``
refuses it. :func:`install` installs by default the same law compiled to native
code (:mod:`crane_mj.rig.native`), checked first on a probe model for
bit-identical forces, and falls back to :func:`act_bias` with one warning per
process where that cannot be had.
"""

from __future__ import annotations

import functools
import math
import struct
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

from crane_mj.common import clock
from crane_mj.rig import cordlaw


class NativeUnavailableError(RuntimeError):
    """The native callback cannot be used in this process; the message says why."""


def act_bias(model: mujoco.MjModel, data: mujoco.MjData, actuator_id: int) -> float:
    """mjcb_act_bias: the cord force along the tendon [N], negative in tension."""
    return -cordlaw.bias_tension(
        model.actuator_biasprm[actuator_id], data.actuator_length[actuator_id]
    )


@contextmanager
def suspended() -> Iterator[None]:
    """No callback while MuJoCo's compiler evaluates a model.

    It would be called on a model that has no Python wrapper yet.
    """
    installed = mujoco.get_mjcb_act_bias()
    mujoco.set_mjcb_act_bias(None)
    try:
        yield
    finally:
        mujoco.set_mjcb_act_bias(installed)


def compile_xml(xml: str) -> mujoco.MjModel:
    """Compile MJCF text with the callback suspended."""
    with suspended():
        return mujoco.MjModel.from_xml_string(xml)


_warned = False
"""Whether this process has warned that it falls back to the Python callback."""

_PROBE_XML = """<mujoco><worldbody><body><joint name="s" type="slide"/><geom size="0.1"/>
</body></worldbody><actuator>""" + '<general joint="s" biastype="user"/>' * len(cordlaw.Mode) + (
    "</actuator></mujoco>")
"""A model with one callback actuator per mode, to check the native callback on."""


def _probe_elongations_m() -> list[float]:
    """Elongations [m] over every piece of the law: compressed, slack, the kinks, beyond."""
    d = cordlaw.CordLaw.from_params().d_m
    return [-4 * d, -d, -0.5 * d, -0.0, 0.0, 1e-9, 0.5 * d, d, math.nextafter(d, 1.0), 2 * d,
            10 * d]


def _checked_native() -> tuple[object, object]:
    """The native callback (cfunc, ctypes pointer), checked on a probe model.

    Its struct offsets against the bindings' arrays, then its forces bit for bit
    against :func:`act_bias` in every mode over the whole law.

    Raises:
        NativeUnavailableError: numba is missing, or it failed, or a check did.
    """
    try:
        from crane_mj.rig import native  # numba is heavy: imported only here
    except ImportError as e:
        raise NativeUnavailableError(f"numba cannot be imported ({e})") from e
    model = compile_xml(_PROBE_XML)
    data = mujoco.MjData(model)
    law = cordlaw.CordLaw.from_params()
    for i, mode in enumerate(cordlaw.Mode):
        model.actuator_biasprm[i, :8] = law.biasprm(mode)
    try:
        compiled, pointer = native.compile_act_bias(model, data)
    except native.LayoutError as e:
        raise NativeUnavailableError(str(e)) from e
    except Exception as e:  # any failure of numba leaves the Python reference
        raise NativeUnavailableError(f"numba failed ({type(e).__name__}: {e})") from e
    for x in _probe_elongations_m():
        data.actuator_length[:] = law.rest_length_m + x
        for i, mode in enumerate(cordlaw.Mode):
            if struct.pack("<d", pointer(model._address, data._address, i)) != struct.pack(
                    "<d", act_bias(model, data, i)):
                raise NativeUnavailableError(
                    f"its law differs from the Python one ({mode.name}, x = {x!r} m)")
    return compiled, pointer


@functools.cache
def _native_or_reason() -> tuple[object, object, str]:
    """(cfunc, pointer, "") or (None, None, why not), once per process.

    Kept here: the cfunc owns the machine code the installed pointer runs.
    """
    try:
        return (*_checked_native(), "")
    except NativeUnavailableError as e:
        return None, None, str(e)


def native_act_bias() -> object:
    """The native callback, a ctypes function pointer (NativeUnavailableError if none)."""
    _, pointer, reason = _native_or_reason()
    if pointer is None:
        raise NativeUnavailableError(reason)
    return pointer


def install(native: bool | None = None) -> None:
    """Install the cord law's callback for this process (idempotent).

    Args:
        native: True for the native callback (NativeUnavailableError if it cannot be
            had), False for the Python :func:`act_bias`; None (the default) for
            the native one where available, else :func:`act_bias` with one
            warning per process. With the native one, MuJoCo's stage timers
            read a zero clock (:mod:`crane_mj.common.clock`).
    """
    global _warned
    chosen = act_bias
    if native is not False:
        try:
            chosen = native_act_bias()
        except NativeUnavailableError as e:
            if native:
                raise
            if not _warned:
                _warned = True
                warnings.warn(f"the cord law runs as a Python callback, which holds the GIL "
                              f"(no native callback: {e})", RuntimeWarning, stacklevel=2)
    if mujoco.get_mjcb_act_bias() is not chosen:
        mujoco.set_mjcb_act_bias(chosen)
    # MuJoCo's stage timers read the clock unless mjcb_time is set (common/clock.py)
    if chosen is act_bias:
        clock.remove()
    else:
        clock.install()


def installed() -> str | None:
    """Which cord-law callback is installed: "native", "python", or None (neither)."""
    current = mujoco.get_mjcb_act_bias()
    if current is None:
        return None
    if current is act_bias:
        return "python"
    try:
        return "native" if current is native_act_bias() else None
    except NativeUnavailableError:
        return None
