"""Shared fixtures: the bare bridge (no trolley load, no gravity) for beam-theory checks."""

from __future__ import annotations

import mujoco
import pytest

from crane_mj.rig import callback, compiled


def bare_bridge(xml: str | None = None) -> mujoco.MjModel:
    """The rig's model with everything but the bridge chain switched off: no
    gravity, no contact, no cord force, no dampers. The trolley and weight
    float free and exert nothing on the bridge."""
    model = (
        callback.compile_xml(xml) if xml is not None else compiled.load_model()
    )
    model.opt.gravity[:] = 0.0
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_NONE
    model.tendon_stiffness[:] = 0.0
    model.tendon_damping[:] = 0.0
    return model


@pytest.fixture()
def bridge_model() -> mujoco.MjModel:
    return bare_bridge()
