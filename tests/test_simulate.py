"""simulate.advance: MuJoCo's rollout in chunks gives exactly the plain step loop."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from crane_mj.common import runs, stepping
from crane_mj.rig import compiled


def _plain_loop(r: compiled.Rig, samples: int, every: int) -> tuple[np.ndarray, ...]:
    """The definition: qpos and the accelerometers' velocities at each sample; their
    velocities after and the sensors of the step leaving it."""
    qpos, qvel, after, sensors = [], [], [], []
    dofs = [r.model.joint(j).dofadr[0] for j in stepping.ACCELEROMETER_JOINTS]
    for i in range(samples):
        qpos.append(r.data.qpos.copy())
        qvel.append(r.data.qvel[dofs])
        mujoco.mj_step(r.model, r.data)
        after.append(r.data.qvel[dofs])
        sensors.append(r.data.sensordata.copy())
        if i < samples - 1:
            mujoco.mj_step(r.model, r.data, every - 1)
    return np.array(qpos), np.array(qvel), np.array(after), np.array(sensors)


@pytest.mark.parametrize("every", [1, 3])
def test_advance_equals_the_step_loop(monkeypatch: pytest.MonkeyPatch, every: int) -> None:
    """Bit for bit, across rollout chunk boundaries (chunks of 7 steps here),
    with the hook released (the equality's state is carried through)."""
    monkeypatch.setattr(stepping, "CHUNK_STEPS", 7)
    both = []
    for use_rollout in (True, False):
        r = compiled.make_rig()
        r.release()
        if use_rollout:
            s = stepping.advance(r.model, r.data, 40, every)
            both.append((s.qpos, s.qvel, s.qvel_after, s.sensors))
        else:
            both.append(_plain_loop(r, 40, every))
    for fast, plain in zip(both[0], both[1], strict=True):
        np.testing.assert_array_equal(fast, plain)


def test_divergence_names_the_first_bad_step(tmp_path, monkeypatch, capfd) -> None:
    """MuJoCo warns of the instability a few steps before the state overflows; the
    error names the step MuJoCo warned in (its message gives the step's start to
    0.1 ms), not the chunk's end; nothing goes to stdout, stderr or MUJOCO_LOG.TXT."""
    import re

    monkeypatch.chdir(tmp_path)
    r = compiled.make_rig()
    r.release()
    mujoco.mj_step(r.model, r.data, 225)
    r.data.qvel[:] = 1e3
    with pytest.raises(stepping.SimulationDivergedError) as caught:
        runs.run(r, 1.0)
    message = str(caught.value)
    named = float(re.search(r"at t = (\S+) s", message).group(1))
    mujoco_start = float(re.search(r"Time = (\d+\.\d+)", message).group(1))
    assert abs(named - r.model.opt.timestep - mujoco_start) < 0.5e-4
    assert named < 0.05 and "\n" not in message
    assert capfd.readouterr() == ("", "")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_divergence_names_the_step_time() -> None:
    r = compiled.make_rig()
    r.release()
    r.data.qvel[:] = 1e12
    with pytest.raises(stepping.SimulationDivergedError, match=r"diverged at t = 0\.000200 s"):
        stepping.advance(r.model, r.data, 10)
