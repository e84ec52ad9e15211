"""The rig in MuJoCo's interactive viewer: held, released with a key, in real time.

:class:`Session` is everything but the window (it runs headless): a rig with
the cord callback, the release key, the trolley's frame red while the trolley
is off the bridge. :func:`launcher` finds a display or raises a one-line
CraneError; :func:`show` opens ``mujoco.viewer``'s passive window on the
session and steps it in real time. Units: SI (s, m, N).
"""

from __future__ import annotations

import os
import sys
import time
import warnings
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from crane_mj.common.appearance import geom_rgba
from crane_mj.common.errors import CraneError
from crane_mj.rig.compiled import Rig

RELEASE_KEYS = (257, 335)
"""GLFW key codes of Enter and the keypad's Enter: keys the stock viewer does not use."""
RELEASE_KEY_NAME = "Enter"
TROLLEY_FRAME = "trolley_frame_collision"
"""The geom coloured by the bounce."""
BOUNCE_RGBA = np.array([0.9, 0.12, 0.12, 1.0], dtype=np.float32)
"""The trolley's frame while the trolley is off the bridge (as in the rerun recording)."""
FRAME_S = 1 / 60
"""Wall-clock period of a frame [s]."""
MAX_LAG_S = 0.1
"""Simulated time a frame may catch up at most [s]; past it the simulation runs slower."""


class Session:
    """A rig in the viewer: held until the release key, then free; the bounce shown in colour.

    The key callback (:meth:`key`) runs on the viewer's thread, so it only
    notes the press; :meth:`advance` acts on it between steps.
    """

    def __init__(self, rig: Rig) -> None:
        """Take ``rig`` (built with the cord callback) from its held state."""
        self.rig = rig
        model = rig.model
        self._frame = model.geom(TROLLEY_FRAME).id
        self.normal_rgba = geom_rgba(model, self._frame).copy()
        model.geom_matid[self._frame] = -1  # the geom's own colour, changed per frame
        model.geom_rgba[self._frame] = self.normal_rgba
        self._pressed = False
        self._owed_s = 0.0
        self.released = False
        self.rig.reset_held()

    def key(self, keycode: int) -> None:
        """The viewer's key callback: Enter releases the hook, or holds the rig again."""
        if keycode in RELEASE_KEYS:
            self._pressed = True

    @property
    def separated(self) -> bool:
        """Whether the trolley is off the bridge (its contact, or the bilateral spring, pulls)."""
        rig = self.rig
        return bool(rig.off_bridge(rig.contact_force_n(rig.data.sensordata[None, :]))[0])

    @property
    def trolley_rgba(self) -> np.ndarray:
        """The trolley frame's colour now."""
        return self.rig.model.geom_rgba[self._frame]

    def advance(self, duration_s: float) -> bool:
        """Act on a pending key press, then step ``duration_s`` [s] of simulated time.

        Returns whether the trolley was off the bridge at any step (now, if
        no step is due); the trolley's frame is red if so.
        """
        if self._pressed:
            self._pressed = False
            if self.released:
                self.rig.reset_held()
            else:
                self.rig.release()
            self.released = not self.released
        model, data = self.rig.model, self.rig.data
        self._owed_s += duration_s
        steps = int(self._owed_s / model.opt.timestep)
        self._owed_s -= steps * model.opt.timestep
        off = steps == 0 and self.separated
        for _ in range(steps):
            mujoco.mj_step(model, data)
            off = off or self.separated
        model.geom_rgba[self._frame] = BOUNCE_RGBA if off else self.normal_rgba
        return off

    def overlay(self) -> tuple[str, str]:
        """The window's text: what the release key does now, the time and the trolley's state."""
        action = "hold the rig again" if self.released else "release the hook"
        trolley = "OFF the bridge" if self.separated else "on the bridge"
        return (f"{RELEASE_KEY_NAME}\nvariant\nt\ntrolley",
                f"{action}\n{self.rig.variant.name}\n{self.rig.data.time:.2f} s\n{trolley}")


Launch = Callable[..., Any]
"""``mujoco.viewer.launch_passive``, or a stand-in with its signature."""


def require_display(what: str) -> None:
    """A one-line CraneError if no window can open here (Linux without X11 or Wayland)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise CraneError(f"no display to open {what} on (DISPLAY and WAYLAND_DISPLAY unset)")


def launcher() -> Launch:
    """MuJoCo's passive viewer, once a window can open; a one-line CraneError otherwise."""
    require_display("the viewer")
    try:
        import glfw
        import mujoco.viewer
    except (ImportError, RuntimeError, OSError) as exc:
        raise CraneError(f"cannot load MuJoCo's viewer: {exc}") from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GLFW reports its failure as a warning too
        if not glfw.init():
            raise CraneError("cannot open a window: GLFW could not initialise the display")
    return mujoco.viewer.launch_passive


def show(session: Session, launch: Launch) -> None:
    """Open the viewer on the session and step it in real time until the window closes."""
    model, data = session.rig.model, session.rig.data
    try:
        handle = launch(model, data, key_callback=session.key)
    except (RuntimeError, mujoco.FatalError) as exc:
        raise CraneError(f"cannot open the viewer: {exc}") from None
    with handle:
        with handle.lock():
            mujoco.mjv_defaultFreeCamera(model, handle.cam)  # the scene's framing
            handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = 1
            handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = 1
        last = time.perf_counter()
        while handle.is_running():
            now = time.perf_counter()
            session.advance(min(now - last, MAX_LAG_S))
            last = now
            font, place = mujoco.mjtFontScale.mjFONTSCALE_150, mujoco.mjtGridPos.mjGRID_TOPLEFT
            handle.set_texts((font, place, *session.overlay()))
            handle.sync()
            time.sleep(max(0.0, FRAME_S - (time.perf_counter() - now)))
