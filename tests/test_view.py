"""crane-mj view: its session headless (held, released by the key, the bounce in colour),
the real-time loop on a stand-in window, and the one-line error without a display."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from crane_mj.common import viewer
from crane_mj.rig import compiled, generator

ENTER = 257  # GLFW_KEY_ENTER


@pytest.mark.parametrize("variant", ["nonlinear", "linear"])
def test_release_key_lets_the_trolley_bounce(variant: str) -> None:
    session = viewer.Session(compiled.make_rig(generator.SCENE_PATH, variant))
    normal = session.normal_rgba.copy()
    weight_z = float(session.rig.data.joint("weight_z").qpos[0])
    held_z = float(session.rig.data.joint("trolley_z").qpos[0])
    assert not session.advance(0.4)  # held: the hook holds the weight, the trolley stays on
    assert not session.released and abs(session.rig.data.time - 0.4) < 1e-9
    assert np.array_equal(session.trolley_rgba, normal)
    assert float(session.rig.data.joint("weight_z").qpos[0]) == pytest.approx(weight_z, abs=1e-5)

    session.key(ord("A"))  # any other key does nothing
    session.advance(0.01)
    assert not session.released
    session.key(ENTER)
    off, top = [], held_z
    for _ in range(50):  # the first 0.5 s after release
        off.append(session.advance(0.01))
        top = max(top, float(session.rig.data.joint("trolley_z").qpos[0]))
    assert session.released
    first = off.index(True)
    assert 0.15 < 0.01 * first < 0.25  # lift-off near 0.19 s, as crane-mj drop records it
    assert top > held_z + 0.02  # the trolley thrown up
    text = session.overlay()
    assert "Enter" in text[0] and "hold the rig again" in text[1]

    session.key(ENTER)  # held again
    session.advance(0.0)
    assert not session.released and session.rig.data.time == 0.0
    assert np.array_equal(session.trolley_rgba, normal)
    assert "release the hook" in session.overlay()[1]


def test_frame_turns_red_while_off() -> None:
    session = viewer.Session(compiled.make_rig(generator.SCENE_PATH, "nonlinear"))
    session.key(ENTER)
    seen = set()
    for _ in range(50):
        off = session.advance(0.01)
        red = np.array_equal(session.trolley_rgba, viewer.BOUNCE_RGBA)
        assert red == off
        seen.add(red)
    assert seen == {True, False}


class _Handle:
    """A stand-in for mujoco.viewer's passive handle: open for ``frames`` frames."""

    def __init__(self, frames: int, press_at: int, key) -> None:
        self.frames, self.press_at, self.key = frames, press_at, key
        self.opt = SimpleNamespace(flags=np.zeros(32, dtype=np.uint8))
        self.cam = mujoco.MjvCamera()
        self.texts: list = []
        self.syncs = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.frames = 0

    def lock(self):
        return contextlib.nullcontext()

    def is_running(self) -> bool:
        if self.syncs == self.press_at:
            self.key(ENTER)
        return self.syncs < self.frames

    def set_texts(self, texts) -> None:
        self.texts.append(texts)

    def sync(self) -> None:
        self.syncs += 1


def test_show_steps_in_real_time_on_a_window() -> None:
    session = viewer.Session(compiled.make_rig(generator.SCENE_PATH, "nonlinear"))
    handles = []

    def launch(model, data, key_callback):
        assert model is session.rig.model and data is session.rig.data
        handles.append(_Handle(frames=30, press_at=10, key=key_callback))
        return handles[0]

    viewer.show(session, launch)
    handle = handles[0]
    assert handle.syncs == 30 and session.released
    assert handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] == 1
    assert handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] == 1
    assert np.allclose(handle.cam.lookat, session.rig.model.stat.center)  # the scene's framing
    font, place, left, right = handle.texts[-1]
    assert "Enter" in left and "hold the rig again" in right
    # 30 frames of 1/60 s: about half a second simulated, never more than the wall clock
    assert 0.2 < session.rig.data.time < 0.6


def _crane_mj(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "crane_mj.cli", *args], capture_output=True,
                          text=True, timeout=120, env=env)


def test_view_without_a_display_is_one_line_exit_2() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = _crane_mj("view", env=env)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("crane-mj: error: ") and "display" in lines[0]


def test_view_help() -> None:
    result = _crane_mj("view", "--help", env=dict(os.environ))
    assert result.returncode == 0
    assert "Enter" in result.stdout and "--variant" in result.stdout and "--model" in result.stdout
