"""The bridge's segment count: the generator builds a valid rig of any odd N >= 5, and the
default N's drop criteria and shake peaks are within 1 % of N = 41's
(benchmarks/segment_convergence.py measures every N; docs/model.md, "How many segments")."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_mj.common import runs
from crane_mj.common.errors import CraneError
from crane_mj.paper import criteria
from crane_mj.rig import compiled, cordlaw, generator, mjcf_text, variants
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER
from crane_mj.seismic import excitation, response, sources

REFERENCE = 41
BOUND = 0.01  # measured at N = 11: 0.24 % at most (a bounce one step longer), strain 0.75 %


@pytest.mark.parametrize("segments", [3, 4, 22, 0, -5, 7.0, True])
def test_the_generator_refuses_a_bridge_it_cannot_build(tmp_path: Path, segments: object) -> None:
    with pytest.raises(CraneError, match="odd number of segments, at least 5") as err:
        generator.write(tmp_path, PAPER.replace(segments=segments))  # type: ignore[arg-type]
    assert "\n" not in str(err.value)
    assert list(tmp_path.iterdir()) == []


@settings(derandomize=True, max_examples=60, deadline=None)
@given(st.integers(2, 100).map(lambda k: 2 * k + 1))
def test_gauges_read_the_hinges_either_side_of_the_quarter_spans(segments: int) -> None:
    """Both gauges interpolate two interior hinges to x = L/4 and 3L/4, mirrored."""
    seg = P.SPAN_M / segments
    rig = PAPER.replace(segments=segments)
    left1, w1 = mjcf_text.gauge_hinges(rig, P.SPAN_M / 4)
    left2, w2 = mjcf_text.gauge_hinges(rig, 3 * P.SPAN_M / 4)
    for left, w, x in ((left1, w1, P.SPAN_M / 4), (left2, w2, 3 * P.SPAN_M / 4)):
        assert 1 <= left and left + 1 <= segments - 1
        assert 0.0 < w < 1.0
        assert (left + w) * seg == pytest.approx(x, rel=1e-12)
    assert left2 + 1 == segments - left1  # the mirror image of gauge 1's hinges
    assert w2 == pytest.approx(1.0 - w1, abs=1e-12)


def test_a_rig_of_7_segments_is_valid_and_held_static(tmp_path: Path) -> None:
    """N = 7: the commands' checks pass; the chain, its contact and sensors sit at midspan;
    held, nothing moves by more than 0.1 mm over 1 s, the bridge at 69.3 mm, the
    contact's measured stiffness C2 within 2 %, both gauges reading alike."""
    n = 7
    scene = generator.write(tmp_path, PAPER.replace(segments=n))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["crane_rig.xml", "scene.xml"]
    model = compiled.load_model(scene)
    assert int(model.numeric("segments").data[0]) == n
    assert model.nv == n + 4  # pin, 6 bends, roller, trolley, weight x and z
    pair = model.pair("trolley_contact").id
    assert {model.geom(model.pair_geom1[pair]).name, model.geom(model.pair_geom2[pair]).name} == {
        "wheel_collision", "seg_3_collision"}
    scratch = mujoco.MjData(model)
    mujoco.mj_kinematics(model, scratch)
    assert scratch.site("midspan_site").xpos[0] == pytest.approx(P.SPAN_M / 2, abs=1e-12)

    rig = compiled.make_rig(scene, "nonlinear")
    run = runs.run(rig, 1.0)
    for name in ("bridge", "trolley", "weight"):
        assert np.abs(getattr(run, name) - getattr(run, name)[0]).max() < 1e-4, name
    assert run.bridge[-1] == pytest.approx(-P.HELD_BRIDGE_DEFLECTION_M, abs=5e-5)
    assert abs(run.trolley_acc[-100:]).max() < 0.01
    assert run.strain_gauge_1[-1] == pytest.approx(run.strain_gauge_2[-1], rel=0.01)
    load = P.TROLLEY_MASS_KG * P.GRAVITY_M_S2 + cordlaw.CordLaw.from_params().tension_array(
        P.HELD_CORD_ELONGATION_LAW_M, cordlaw.Mode.LAW_SLACK)
    force = float(rig.data.sensor("contact_force").data[0])
    assert force == pytest.approx(load, rel=1e-3)
    assert force / -rig.data.contact[0].dist == pytest.approx(P.CONTACT_STIFFNESS_N_M, rel=0.02)


def _drop_criteria(scene: Path, variant: str) -> dict[str, float]:
    rig = compiled.make_rig(scene, variant)
    run = runs.drop(rig, 3.0, 1.0 / rig.model.opt.timestep)
    return criteria.criteria(run.time, run.bridge, run.trolley_acc, run.weight_acc,
                             run.bounce > 0)


def _sine_peaks(scene: Path) -> dict[str, float]:
    rig = compiled.make_rig(scene, "nonlinear")
    dt = float(rig.model.opt.timestep)
    loaded = sources.load_motion(sources.Source(sine_hz=1.96), dt)
    base = excitation.base_motion(loaded.motion, "vertical", loaded.duration_s, dt, 0.2,
                                  loaded.vertical_ratio, loaded.baseline)
    return response.summary(rig, response.shake(rig, base))


@pytest.mark.slow
def test_the_default_segments_are_converged(tmp_path: Path) -> None:
    """The Table's four criteria of every variant, and the bridge and strain peaks of a
    first-mode sine (1.96 Hz, 0.2 g, vertical; the strain is the peak most sensitive to
    N), at params.SEGMENTS within BOUND of N = 41."""
    fine = generator.write(tmp_path, PAPER.replace(segments=REFERENCE))
    for v in variants.VARIANTS:
        ours, ref = _drop_criteria(generator.SCENE_PATH, v), _drop_criteria(fine, v)
        for c in P.CRITERIA:
            assert ours[c] == pytest.approx(ref[c], rel=BOUND), (v, c)
    ours, ref = _sine_peaks(generator.SCENE_PATH), _sine_peaks(fine)
    for key in ("peak_bridge_mm", "peak_strain_ue"):
        assert ours[key] == pytest.approx(ref[key], rel=BOUND), key
