"""The cord law inside MuJoCo: the ``cord_law`` actuator's bias callback.

The actuator's transmission is the ``cord`` tendon, so its bias is a force
along the cord: MuJoCo maps it to the joints through the tendon's moment arms.
The callback reads everything from the model's ``actuator_biasprm`` (written by
:mod:`crane_mj.rig.generator` from :mod:`crane_mj.rig.params`):

    biasprm = [rest length L0 [m], mode, a [N/m], b [N/m], c [1/m], d [m], C3 [N/m],
               k [N/m]]

mode 1: the law with slack, F = y(x) x for x > 0, 0 otherwise (model 4);
mode 2: the law on |x|, F = y(|x|) x: the cord pushes when compressed (model 2);
mode 3: the linear cord with slack, F = k x for x > 0, 0 otherwise (model 3);
mode 4: the linear cord both ways, F = k x (model 1).
x = tendon length - L0. The bias is -F (a tension shortens the tendon).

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

import math
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco

MODE_SLACK = 1.0
MODE_ABSOLUTE = 2.0
MODE_LINEAR_SLACK = 3.0
MODE_LINEAR_BOTH = 4.0


def law_tension(x: float, a: float, b: float, c: float, d: float, c3: float) -> float:
    """Tension [N] of the cord law at elongation x >= 0 [m]."""
    if x <= d:
        return c3 * x
    return (a + b * math.exp(-c * x)) * x


def act_bias(model: mujoco.MjModel, data: mujoco.MjData, actuator_id: int) -> float:
    """mjcb_act_bias: the cord force along the tendon [N], negative in tension."""
    p = model.actuator_biasprm[actuator_id]
    x = data.actuator_length[actuator_id] - p[0]
    mode = p[1]
    if mode >= MODE_LINEAR_SLACK:
        if x > 0.0 or mode == MODE_LINEAR_BOTH:
            return -p[7] * x
        return 0.0
    if x > 0.0:
        return -law_tension(x, p[2], p[3], p[4], p[5], p[6])
    if mode == MODE_ABSOLUTE and x < 0.0:
        return law_tension(-x, p[2], p[3], p[4], p[5], p[6])
    return 0.0


@contextmanager
def suspended() -> Iterator[None]:
    """No callback while MuJoCo's compiler evaluates a model (it would be called
    on a model that has no Python wrapper yet).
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
