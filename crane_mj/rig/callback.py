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
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

from crane_mj.rig import cordlaw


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


def install() -> None:
    """Install the callback for this process (idempotent)."""
    if mujoco.get_mjcb_act_bias() is not act_bias:
        mujoco.set_mjcb_act_bias(act_bias)
