"""The weight's strikes, measured: restitution and duration against the parameters.

The rig with no gravity, no cord force, no dampers and the trolley free of the
bridge: a part is sent at 1 m/s into what it strikes (the weight into the hanger,
the trolley's frame and the foundation; the trolley into the guide ropes'
crossbar), from gaps that start the strike at eight points within a step. The
restitution is the rebound over the approach speed, relative to the part struck;
the duration, the steps during which the strike pushes.

Tolerances: the strike begins anywhere within a step and lets go at the step
where its push turns negative, so a single strike's restitution varies by about
7 % and its duration by a step (10 %) around the parameters; MuJoCo's soft
constraint (impedance 0.95, an approximate effective mass) adds about 1 %. The
mean over the eight starts is within 4 % and half a step.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from rig_with import rig_with

from crane_mj.common import gaps, stepping
from crane_mj.rig import compiled, mjcf_text
from crane_mj.rig import params as P

SPEED_M_S = 1.0
PHASES = np.arange(8) / 8
STEPS_BEFORE = 5  # whole steps of free flight before the strike


def free_rig() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The rig with only its strikes acting: no gravity, cord force, dampers, hook or wheel."""
    model = compiled.load_model()
    model.opt.gravity[:] = 0.0
    model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_NONE
    model.tendon_damping[:] = 0.0
    model.pair_margin[model.pair("trolley_contact").id] = compiled.PAIR_OFF_MARGIN_M
    data = mujoco.MjData(model)
    data.eq_active[model.equality("hook").id] = 0
    return model, data


def strike(target: str, phase: float) -> tuple[float, float, float]:
    """(restitution, duration [s], wheel's touch force [N] seen) of one strike on ``target``."""
    model, data = free_rig()
    h = model.opt.timestep
    gap = SPEED_M_S * h * (STEPS_BEFORE + phase)
    weight = model.joint("weight_z")
    trolley = model.joint("trolley_z")
    mujoco.mj_forward(model, data)
    mover, sign = weight, 1.0
    if target == "hanger":  # the weight's top at the cord's top end: cord length zero
        data.qpos[weight.qposadr[0]] = P.CORD_REST_LENGTH_M - gap
    elif target == "frame":  # beside the hanger, under the frame's underside
        data.qpos[model.joint("weight_x").qposadr[0]] = 0.08
        frame = model.geom("trolley_frame_collision")
        underside = frame.pos[2] - frame.size[2]
        data.qpos[weight.qposadr[0]] = P.CORD_REST_LENGTH_M + underside - gap
    elif target == "foundation":
        far = mujoco.mj_geomDistance(model, data, model.geom("weight_collision").id,
                                     model.geom("foundation_collision").id, 10.0, None)
        data.qpos[weight.qposadr[0]] = gap - far
        sign = -1.0
    else:  # the trolley's frame up into the crossbar
        mover = trolley
        data.qpos[trolley.qposadr[0]] = model.jnt_range[trolley.id][1] - gap
    data.qvel[mover.dofadr[0]] = sign * SPEED_M_S

    def relative() -> float:
        v = data.qvel[mover.dofadr[0]]
        return v - data.qvel[trolley.dofadr[0]] if mover is weight and target != "foundation" else v

    pushing, wheel = 0, 0.0
    for _ in range(STEPS_BEFORE + 40):
        mujoco.mj_step(model, data)
        if target == "crossbar":
            rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT
            pushing += bool(np.any(data.efc_force[rows] > 0))
        else:
            pushing += data.sensor("weight_impact").data[0] > 0
        wheel = max(wheel, data.sensor("contact_force").data[0])
    return -relative() / (sign * SPEED_M_S), pushing * h, wheel


@pytest.mark.parametrize("target", ["hanger", "frame", "foundation", "crossbar"])
def test_restitution_and_duration(target: str) -> None:
    measured = np.array([strike(target, phase) for phase in PHASES])
    e, duration, wheel = measured.T
    print(f"{target}: restitution {e.mean():.3f} ({e.min():.3f}-{e.max():.3f}), "
          f"duration {duration.mean() * 1e3:.2f} ms ({duration.min() * 1e3:.1f}-"
          f"{duration.max() * 1e3:.1f})")
    assert e.mean() == pytest.approx(P.WEIGHT_IMPACT_RESTITUTION, rel=0.04)
    np.testing.assert_allclose(e, P.WEIGHT_IMPACT_RESTITUTION, rtol=0.1)
    step = P.TIMESTEP_S
    assert abs(duration.mean() - P.WEIGHT_IMPACT_DURATION_S) <= step / 2
    assert np.all(np.abs(duration - P.WEIGHT_IMPACT_DURATION_S) <= step * 1.01)
    assert np.all(wheel == 0.0)  # the wheel's touch sensor never counts a strike


def test_bilateral_variants_keep_the_strikes() -> None:
    """A bilateral variant switches off the trolley's contact pair only."""
    for name, margin in (("linear", compiled.PAIR_OFF_MARGIN_M), ("nonlinear", 0.0)):
        rig = compiled.make_rig(variant=name)
        model = rig.model
        assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
        assert model.pair_margin[model.pair("trolley_contact").id] == margin
        for pair in ("weight_hanger", "weight_trolley_frame", "weight_foundation"):
            assert model.pair_margin[model.pair(pair).id] == 0.0
        # held, the wheel pressed in by micrometres: a contact only if the pair is on
        mujoco.mj_forward(model, rig.data)
        assert rig.data.sensor("gap_wheel_bridge").data[0] < 0.0
        assert rig.data.ncon == (1 if margin == 0.0 else 0)


def test_gaps_at_rest() -> None:
    """Held: the gaps are the geometry's, none negative but the wheel's few micrometres."""
    rig = compiled.make_rig()
    gap = {n: float(v[0]) for n, v in gaps.weight_gaps(rig.model, rig.data.qpos[None]).items()}
    gap["gap_wheel_bridge"] = float(rig.data.sensor("gap_wheel_bridge").data[0])
    # the weight's top is 300 + 142.3 mm of cord below the hanger, and 0.2-0.3 m above
    # the foundation: farther than the sensors' range, so both read it
    assert gap["gap_weight_trolley"] == mjcf_text.DISTANCE_CUTOFF_M
    assert gap["gap_weight_foundation"] == mjcf_text.DISTANCE_CUTOFF_M
    assert -1e-5 < gap["gap_wheel_bridge"] < 0.0
    assert rig.data.sensor("weight_impact").data[0] == 0.0


@pytest.mark.parametrize("variant,pga_g,component", [("nonlinear", 1.0, "vertical"),
                                                     ("linear", 2.0, "both")])
def test_the_weights_gaps_are_mujocos_distance_sensors(tmp_path, variant: str, pga_g: float,
                                                       component: str) -> None:
    """The closed forms against MuJoCo's own distance sensors, added back to the rig:
    6 s of a 2 Hz sine that throws the weight into the hanger (and, on both axes at
    2 g, swings it into the frame and onto the foundation), every sample within
    0.1 um (measured: 3e-8 m at most, the tolerance of MuJoCo's convex distance;
    1e-16 m while they interpenetrate)."""
    from crane_mj.seismic import excitation, synthetic

    def distance_sensors(spec: mujoco.MjSpec) -> None:
        geom = mujoco.mjtObj.mjOBJ_GEOM
        for name, reftype, refname in (("trolley_sensor", mujoco.mjtObj.mjOBJ_BODY, "trolley"),
                                       ("foundation_sensor", geom, "foundation_collision")):
            spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_GEOMDIST, objtype=geom,
                            objname="weight_collision", reftype=reftype, refname=refname,
                            cutoff=mjcf_text.DISTANCE_CUTOFF_M)

    rig = rig_with(tmp_path, variant, distance_sensors)
    motion = synthetic.sine(2.0, 1.0, 6.0, 0.005, ramp_s=0.5)
    base = excitation.base_motion(motion, component, 6.0, P.TIMESTEP_S, pga_g, 1.0)
    ground = base.acceleration_m_s2()
    rig.reset_hanging()
    samples = stepping.advance(rig.model, rig.data, ground.shape[0], 1, ground)
    ours = gaps.weight_gaps(rig.model, samples.qpos)
    for name, sensor in (("gap_weight_trolley", "trolley_sensor"),
                         ("gap_weight_foundation", "foundation_sensor")):
        theirs = samples.sensors[:, rig.model.sensor(sensor).adr[0]]
        assert np.max(np.abs(ours[name] - theirs)) < 1e-7, name
    assert np.min(ours["gap_weight_trolley"]) < 0.0  # it struck
    if component == "both":
        assert np.min(ours["gap_weight_foundation"]) < 0.0


def test_the_weights_gaps_need_the_rigs_layout() -> None:
    """A weight that could turn, or a box where the closed form needs a sphere, is refused."""
    from crane_mj.common.errors import CraneError

    rig = compiled.make_rig()
    rig.model.geom("weight_collision").quat[:] = [0.7071067811865476, 0.7071067811865476, 0, 0]
    with pytest.raises(CraneError, match="the weight's gaps need the geom 'weight_collision'"):
        gaps.weight_gaps(rig.model, rig.data.qpos[None])
    rig = compiled.make_rig()
    rig.model.geom_type[rig.model.geom("wheel_collision").id] = mujoco.mjtGeom.mjGEOM_BOX
    with pytest.raises(CraneError, match="'wheel_collision' to be an unturned sphere"):
        gaps.weight_gaps(rig.model, rig.data.qpos[None])
