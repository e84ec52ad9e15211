"""MuJoCo's stage timers without the clock, while crane_mj steps with native callbacks.

MuJoCo reads the system clock (``clock_gettime``) at the start and end of every
stage it times in ``mjData.timer``, unless ``mjcb_time`` is set, in which case it
calls that instead. For the rig that is about 0.9 us of a 6.5 us step
(``benchmarks/shake_speed.py``), and crane_mj reads none of those timers.
:func:`crane_mj.rig.callback.install` therefore installs with the native cord law
a native ``mjcb_time`` that returns 0: the timers still count their calls, with
zero durations. With the Python law (the one-run default, MuJoCo's viewer and
its profiler) MuJoCo keeps its own clock.

Entry points: :func:`install`, :func:`remove`, :func:`installed`.
"""

from __future__ import annotations

import functools

import mujoco


@functools.cache
def _zero_clock() -> object:
    """The native clock (a numba cfunc, which owns its machine code): mjtNum (*)(void) -> 0."""
    from numba import cfunc, types

    @cfunc(types.float64(), cache=True)
    def zero() -> float:
        """mjcb_time: 0 [s], whenever asked."""
        return 0.0

    return zero


def install() -> None:
    """Make MuJoCo's timers read the native zero clock (numba must be importable).

    Only in place of MuJoCo's own clock: an ``mjcb_time`` that other code
    installed (a profiler's) stays.
    """
    if mujoco.get_mjcb_time() is None:
        mujoco.set_mjcb_time(_zero_clock().ctypes)


def installed() -> bool:
    """Whether the zero clock is MuJoCo's ``mjcb_time`` now."""
    current = mujoco.get_mjcb_time()
    return current is not None and bool(_zero_clock.cache_info().currsize) and (
        current is _zero_clock().ctypes)


def remove() -> None:
    """MuJoCo's own clock again, if the zero clock is installed (another ``mjcb_time`` stays)."""
    if installed():
        mujoco.set_mjcb_time(None)
