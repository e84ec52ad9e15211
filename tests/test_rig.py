"""The rig replica: cord law, contact stiffness, held state, release, sensors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from crane_mj.common import runs
from crane_mj.common.errors import SimulationDivergedError
from crane_mj.rig import callback, compiled, cordlaw
from crane_mj.rig import params as P

LAW = cordlaw.CordLaw.from_params()
SLACK = cordlaw.Mode.LAW_SLACK


@pytest.fixture(scope="module")
def drop_run() -> runs.Run:
    return runs.drop(compiled.make_rig(), 1.0)


def test_cord_law_sample_points() -> None:
    """Eq. 1 at hand-computed points (N); slack and compression carry nothing."""
    x = np.array([-0.01, 0.0, 0.050, 0.082, 0.100, 0.1423])
    expected = [0.0, 0.0, 0.87 * 50, 0.87 * 82, (0.34 + 2.5 * np.exp(-2.0)) * 100,
                (0.34 + 2.5 * np.exp(-0.02 * 142.3)) * 142.3]
    np.testing.assert_allclose(LAW.tension_array(x, SLACK), expected, rtol=1e-12, atol=1e-12)
    # the paper's physical linearization, 0.68 N/mm, is the mean of C3 and y(142.3 mm)
    assert LAW.equivalent_linear_stiffness() == pytest.approx(P.CORD_LINEAR_N_M, abs=5.0)


@pytest.mark.parametrize("variant,elongations", [
    ("nonlinear", (-0.02, 0.03, 0.09, 0.1423)),
    ("linear-geometry", (-0.09, -0.03, 0.03, 0.1423)),
])
def test_callback_applies_the_law(variant: str, elongations: tuple[float, ...]) -> None:
    """The MuJoCo actuator force equals the law (on |x| for linear-geometry)."""
    r = compiled.make_rig(variant=variant)
    wz = r.model.joint("weight_z").qposadr[0]
    base = r.data.qpos[wz] + P.HELD_CORD_ELONGATION_LAW_M
    for x in elongations:
        r.data.qpos[wz] = base - x
        mujoco.mj_forward(r.model, r.data)
        law = float(np.sign(x) * LAW.tension_array(abs(x), SLACK)) if variant != "nonlinear" \
            else float(LAW.tension_array(x, SLACK))
        assert -r.data.actuator_force[0] == pytest.approx(law, rel=1e-9, abs=1e-9)


def test_measured_contact_stiffness() -> None:
    """Static held state: contact force over penetration is C2 = 1e7 N/m within 2%."""
    r = compiled.make_rig()
    mujoco.mj_step(r.model, r.data, 1000)
    force = r.data.sensor("contact_force").data[0]
    penetration = -r.data.contact[0].dist
    stiffness = force / penetration
    print(f"contact: {force:.3f} N over {penetration * 1e6:.3f} um = {stiffness:.4g} N/m")
    assert force == pytest.approx(P.TROLLEY_MASS_KG * P.GRAVITY_M_S2
                                  + LAW.tension_array(0.1423, SLACK),
                                  rel=1e-3)
    assert stiffness == pytest.approx(P.CONTACT_STIFFNESS_N_M, rel=0.02)


def test_bilateral_contact_stiffness() -> None:
    """Bilateral variants: the ``bilateral_contact`` equality, measured in the static
    held state, carries the trolley's load with the stiffness C2 (within 2 %), and
    pulls the trolley down when it is lifted above the touching length."""
    r = compiled.make_rig(variant="linear-geometry")  # cord law: the held state is static
    mujoco.mj_step(r.model, r.data, 1000)
    eq = r.model.equality("bilateral_contact").id
    lever = r.model.tendon("trolley_bridge").id

    def row_force() -> float:
        rows = np.flatnonzero((r.data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                              & (r.data.efc_id == eq))
        assert rows.size == 1
        return float(r.data.efc_force[rows[0]])

    load = P.TROLLEY_MASS_KG * P.GRAVITY_M_S2 + LAW.tension_array(0.1423, SLACK)
    compression = r.model.tendon_length0[lever] - r.data.ten_length[lever]
    pushing = row_force()
    print(f"bilateral: {pushing:.3f} N over {compression * 1e6:.3f} um")
    assert abs(pushing) == pytest.approx(load, rel=1e-3)
    assert abs(pushing) / compression == pytest.approx(P.CONTACT_STIFFNESS_N_M, rel=0.02)
    # after the release it pulls: the trolley never leaves the bridge by more than
    # the spring's stretch under that pull (measured: 8.3 N, 0.83 um)
    run = runs.drop(compiled.make_rig(variant="linear"), 0.5)
    pull = -float(np.min(run.contact_force))
    gap = float(np.max(run.trolley - run.bridge))
    print(f"bilateral pull {pull:.1f} N, largest gap {gap * 1e6:.2f} um")
    assert pull > 5.0
    assert gap == pytest.approx(pull / P.CONTACT_STIFFNESS_N_M, rel=0.05)


def test_held_state_is_static() -> None:
    """With the hook on, nothing moves by more than 0.1 mm over 1 s, the bridge
    sits at the paper's 69.3 mm, and the zeroed accelerometers read 0."""
    r = compiled.make_rig()
    run = runs.run(r, 1.0)
    for name in ("bridge", "trolley", "weight"):
        drift = np.abs(getattr(run, name) - getattr(run, name)[0]).max()
        assert drift < 1e-4, name
    assert run.bridge[-1] == pytest.approx(-P.HELD_BRIDGE_DEFLECTION_M, abs=5e-5)
    assert abs(run.trolley_acc[-100:]).max() < 0.01
    assert abs(run.weight_acc[-100:]).max() < 0.01
    assert run.strain_gauge_1[-1] == pytest.approx(run.strain_gauge_2[-1], rel=0.01)


def test_release_bounces_and_contact_never_pulls(drop_run: runs.Run) -> None:
    assert drop_run.bounce.sum() > 10
    assert drop_run.contact_force.min() >= 0.0
    # while bouncing the contact carries nothing
    assert np.all(drop_run.contact_force[drop_run.bounce > 0] == 0.0)


def test_strain_matches_beam_theory_in_held_state(drop_run: runs.Run) -> None:
    """Quarter-span bending moment of a simply supported beam under the held
    loads: M = (P/2)(L/4) + w L^2 * 3/32; strain = M (h/2) / EI, within 2%
    (the chain's large deflection shortens the lever arms slightly)."""
    from crane_mj.rig import identify

    ident = identify.identified()
    load = identify.held_point_load_N(ident.held_cord_tension_N)
    w = P.BRIDGE_MASS_KG * P.GRAVITY_M_S2 / P.SPAN_M
    moment = load / 2 * P.SPAN_M / 4 + w * P.SPAN_M**2 * 3 / 32
    strain = moment * P.SECTION_HEIGHT_M / 2 / ident.EI_N_m2
    assert drop_run.strain_gauge_1[0] == pytest.approx(strain, rel=0.02)


def test_divergence_names_the_time() -> None:
    r = compiled.make_rig()
    r.release()
    mujoco.mj_step(r.model, r.data, 100)
    r.data.qvel[:] = 1e12
    # detected after the first step of the run: 101 steps from the release
    at = 101 * r.model.opt.timestep
    with pytest.raises(SimulationDivergedError, match=rf"diverged at t = {at:.6f} s"):
        runs.run(r, 0.1)


def test_callback_is_the_installed_one() -> None:
    compiled.make_rig()
    assert callback.installed() in ("native", "python")


def test_constraint_islands_are_off_and_change_only_rounding() -> None:
    """The model disables MuJoCo's island discovery, which PGS does not use: a 2 s drop
    with it back on is the same run to rounding (measured: 1.4e-12 m on the bridge,
    1e-8 of the trolley's acceleration peak, which the stiff contact amplifies)."""
    drops = []
    for islands in (False, True):
        r = compiled.make_rig()
        assert r.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
        if islands:
            r.model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
        drops.append(runs.drop(r, 2.0))
    off, on = drops
    for name in ("bridge", "trolley", "weight"):
        assert np.max(np.abs(getattr(off, name) - getattr(on, name))) < 1e-10, name
    for name in ("trolley_acc", "weight_acc", "contact_force"):
        a, b = getattr(off, name), getattr(on, name)
        assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a)), name
    assert np.array_equal(off.bounce, on.bounce)
