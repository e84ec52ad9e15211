"""The cord law's one home: scalar and vectorised forms, slopes, and the law a model carries."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from crane_mj.common import runs
from crane_mj.rig import compiled, cordlaw, generator, variants
from crane_mj.rig import params as P
from crane_mj.rig.cordlaw import CordLaw, Mode

LAW = CordLaw.from_params()
OTHER = CordLaw(a_N_m=300.0, b_N_m=2000.0, c_1_m=15.0, d_m=0.07, c3_N_m=800.0,
                linear_N_m=600.0, rest_length_m=P.CORD_REST_LENGTH_M)
"""A cord unlike the rig's in every constant (but the geometry's rest length)."""
X = np.concatenate([np.linspace(-0.4, 0.6, 2001), [0.0, P.CORD_D_M, -P.CORD_D_M]])
"""Elongations [m] over the law's whole range, slack and compressed, with its kinks."""


def test_modes_of_the_variants() -> None:
    modes = {name: Mode.of(variants.get(name)) for name in variants.VARIANTS}
    assert modes == {"nonlinear": Mode.LAW_SLACK, "linear-geometry": Mode.LAW_ABSOLUTE,
                     "linear-stiffness": Mode.LINEAR_SLACK, "linear": Mode.LINEAR_BOTH}


@pytest.mark.parametrize("mode", list(Mode))
@pytest.mark.parametrize("law", [LAW, OTHER], ids=["rig", "other"])
def test_scalar_and_vectorised_agree(law: CordLaw, mode: Mode) -> None:
    tension = np.array([law.tension(float(x), mode) for x in X])
    slope = np.array([law.slope(float(x), mode) for x in X])
    # to rounding (numpy's exp and math.exp may differ in the last bit; the slope
    # a + b exp(-c x)(1 - c x) cancels near its zero, so it is compared to its scale)
    np.testing.assert_allclose(law.tension_array(X, mode), tension, rtol=1e-14, atol=0.0)
    np.testing.assert_allclose(law.slope_array(X, mode), slope, rtol=0.0,
                               atol=1e-14 * np.abs(slope).max())


@pytest.mark.parametrize("mode", list(Mode))
def test_slope_is_the_derivative_of_tension(mode: Mode) -> None:
    h = 1e-7
    kinks = np.array([0.0, LAW.d_m, -LAW.d_m])
    x = X[np.min(np.abs(X[:, None] - kinks[None, :]), axis=1) > 10 * h]
    numeric = (LAW.tension_array(x + h, mode) - LAW.tension_array(x - h, mode)) / (2 * h)
    np.testing.assert_allclose(LAW.slope_array(x, mode), numeric, rtol=1e-6, atol=1e-6)


def test_law_sign_conventions() -> None:
    """Slack carries nothing except in the two-way modes, which push in compression."""
    for mode in Mode:
        assert LAW.tension(0.1, mode) > 0.0
    assert LAW.tension(-0.1, Mode.LAW_SLACK) == LAW.tension(-0.1, Mode.LINEAR_SLACK) == 0.0
    assert LAW.tension(-0.1, Mode.LAW_ABSOLUTE) == -LAW.tension(0.1, Mode.LAW_SLACK)
    assert LAW.tension(-0.1, Mode.LINEAR_BOTH) == -LAW.tension(0.1, Mode.LINEAR_SLACK)


def test_biasprm_round_trip() -> None:
    """The generated model carries the rig's law; each variant sets its mode."""
    model = compiled.load_model()
    assert CordLaw.from_model(model) == LAW
    assert Mode.from_model(model) == Mode.LAW_SLACK
    for name in variants.VARIANTS:
        v = variants.get(name)
        compiled.apply_variant(model, v)
        assert Mode.from_model(model) == Mode.of(v)
        assert CordLaw.from_model(model) == LAW


@pytest.fixture(scope="module")
def other_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The rig's MJCF with :data:`OTHER`'s law in the cord actuator's biasprm."""
    xml = generator.RIG_PATH.read_text()
    bias = " ".join(f"{v:.12g}" for v in OTHER.biasprm(Mode.LAW_SLACK))
    xml, count = re.subn(r'(biastype="user"\s+biasprm=")[^"]*"', rf'\g<1>{bias}"', xml)
    assert count == 1
    path = tmp_path_factory.mktemp("other") / "other_cord.xml"
    path.write_text(xml)
    return path


@pytest.mark.parametrize("variant", variants.VARIANTS)
def test_recorded_tension_is_the_applied_force(other_model: Path, variant: str) -> None:
    """A drop of a model whose cord law is not the rig's: the recorded cord
    tension is the force the callback applied at every sample, and not the
    rig's law."""
    rig = compiled.make_rig(other_model, variant)
    assert CordLaw.from_model(rig.model) == OTHER
    run = runs.drop(rig, 0.3)
    act = rig.model.actuator(cordlaw.ACTUATOR).id
    data = mujoco.MjData(rig.model)
    applied = np.empty(len(run.time))
    lengths = np.empty(len(run.time))
    for i, qpos in enumerate(run.qpos):
        data.qpos[:] = qpos
        mujoco.mj_forward(rig.model, data)
        applied[i] = -data.actuator_force[act]
        lengths[i] = data.actuator_length[act]
    assert np.abs(applied).max() > 10.0
    np.testing.assert_allclose(run.cord_tension, applied, rtol=1e-9, atol=0.0)
    rig_law = LAW.tension_array(lengths - LAW.rest_length_m, Mode.of(rig.variant))
    assert np.abs(run.cord_tension - rig_law).max() > 1.0
