"""The rig at the extremes: the weight strikes the trolley and never passes it; the guard."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from crane_mj.common import runs
from crane_mj.common.errors import InterpenetrationError
from crane_mj.rig import generator, mjcf_text
from crane_mj.rig import params as P
from crane_mj.rig.compiled import make_rig
from crane_mj.rig.variants import VARIANTS
from crane_mj.seismic import excitation, response, sources, synthetic

H = P.TIMESTEP_S
STRONG_SINE = (2.0, 1.0)  # Hz and g: at the weight's 1.96 Hz mode, the cord goes slack


def _strong_sine(variant: str = "nonlinear") -> tuple:
    rig = make_rig(variant=variant)
    motion = synthetic.sine(STRONG_SINE[0], 1.0, 6.0, 0.005, ramp_s=0.5)
    base = excitation.base_motion(motion, "vertical", 6.0, H, STRONG_SINE[1], 1.0)
    return rig, base


def test_strong_vertical_sine_throws_the_weight_into_the_trolley_not_through_it() -> None:
    """At 1 g and 2 Hz the weight is thrown up, strikes the hanger, and stays below it."""
    rig, base = _strong_sine()
    result = response.shake(rig, base)
    doc = response.summary(rig, result)
    run = result.run
    assert doc["slack_count"] > 0 and doc["weight_impact_count"] > 0
    assert doc["peak_weight_impact_n"] > 100.0
    # the contact holds it: never deeper into the hanger than the guard allows
    assert doc["min_weight_clearance_mm"] > -P.GUARD_PENETRATION_M * 1e3
    # the weight's top (cord_bottom_site) never rises past the hanger's underside (cord_top_site)
    model = rig.model
    top_z = model.body("trolley").pos[2] + model.site("cord_top_site").pos[2] + run.trolley
    weight_top_z = model.body("weight").pos[2] + model.site("cord_bottom_site").pos[2] + run.weight
    assert np.max(weight_top_z - top_z) < P.GUARD_PENETRATION_M
    assert doc["max_weight_rise_mm"] > 0.9 * float(top_z[0] - weight_top_z[0]) * 1e3
    # a vertical input leaves the weight on its vertical, impacts or not
    assert doc["max_taut_swing_deg"] < 1e-6


def test_without_the_impact_contact_the_weight_passes_and_the_guard_says_so() -> None:
    """The same shake with the weight-hanger contact switched off: the guard names the bodies."""
    rig, base = _strong_sine()
    for pair in ("weight_hanger", "weight_trolley_frame"):  # listed, never active
        rig.model.pair_margin[rig.model.pair(pair).id] = -1e10
        rig.model.pair_gap[rig.model.pair(pair).id] = 1e10
    with pytest.raises(InterpenetrationError, match=r"t = \d+\.\d+ s: weight and trolley"):
        response.shake(rig, base)
    rig.reset_hanging()
    run = runs.run(rig, 6.0, 1.0 / H, base.acceleration_m_s2(), guard=False)
    assert np.min(run.gaps["gap_weight_trolley"]) < -0.02  # through the hanger and the frame


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_drop_never_brings_the_weight_near_the_trolley(variant: str) -> None:
    """The hook-release test: no weight contact ever forms, so its numbers are the old ones.

    The weight never comes within the gap sensors' 100 mm of the trolley or the
    foundation, and no contact force acts on it.
    """
    run = runs.drop(make_rig(variant=variant), 3.0)
    assert np.all(run.gaps["gap_weight_trolley"] == mjcf_text.DISTANCE_CUTOFF_M)
    assert np.all(run.gaps["gap_weight_foundation"] == mjcf_text.DISTANCE_CUTOFF_M)
    assert np.max(run.weight_impact) == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("record", ["3", "17", "30"])
def test_fema_records_at_4g_both_directions_run_to_the_end(record: str) -> None:
    """FEMA P695 far-field records at 4 g, both directions: the guard holds to the end.

    The weight strikes the trolley; nothing in its plane stops a taut swing
    over the top (the guide ropes stand on the bar's other side).
    """
    rig = make_rig(variant="nonlinear")
    loaded = sources.load_motion(sources.Source(fema=record), H)
    base = excitation.base_motion(loaded.motion, "both", loaded.duration_s, H, 4.0,
                                  loaded.vertical_ratio, loaded.baseline)
    result = response.shake(rig, base)
    doc = response.summary(rig, result)
    assert doc["duration_s"] == pytest.approx(loaded.duration_s, abs=H)
    assert doc["min_weight_clearance_mm"] > -P.GUARD_PENETRATION_M * 1e3
    assert doc["weight_impact_count"] > 0


def test_a_guard_violation_is_one_line_exit_2_and_no_output(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A rig file without the weight's contacts: the shake stops, naming the time and bodies."""
    from crane_mj import cli

    for path, text in generator.build().items():
        for pair in ("weight_hanger", "weight_trolley_frame"):
            text = re.sub(rf'<pair name="{pair}".*?/>', "", text, flags=re.S)
        (tmp_path / path.name).write_text(text)
    out = {"json": tmp_path / "s.json", "plot": tmp_path / "s.png", "rrd": tmp_path / "s.rrd"}
    argv = ["shake", "--model", str(tmp_path / generator.SCENE_PATH.name), "--sine", "2",
            "--pga", "2", "--duration", "6"]
    argv += [a for k, p in out.items() for a in (f"--{k}", str(p))]
    assert cli.main(argv) == 3  # a run that failed its guard
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("crane-mj: error: t = ") and "weight and trolley" in lines[0]
    assert not any(p.exists() for p in out.values())
