"""A rig is data: rig files on the commands, the model generated for them, identified again."""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from crane_mj import cli
from crane_mj.common.errors import CraneError
from crane_mj.paper import criteria, reference
from crane_mj.rig import (
    buildable,
    compiled,
    generator,
    identify,
    registry,
    rigfile,
    rigparams,
    scenes,
)
from crane_mj.rig.rigparams import PAPER

LAB = "span_m = 1.8\ntrolley_mass_kg = 2.2\nsegments = 15\n"
"""A lab's rig: a longer span, a heavier trolley, a coarser chain; the rest the paper's."""


def _file(tmp_path: Path, text: str, name: str = "rig.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _held_midspan_m(rig: compiled.Rig, hold_s: float) -> float:
    """Midspan deflection [m] below the unloaded bridge after ``hold_s`` held (hook on)."""
    unloaded = rig.unloaded_sites_z()["midspan"]
    for _ in range(round(hold_s / rig.model.opt.timestep)):
        mujoco.mj_step(rig.model, rig.data)
    return unloaded - float(rig.data.site("midspan_site").xpos[2])


def test_a_lab_rig_is_generated_identified_again_and_held_static(tmp_path: Path) -> None:
    """Span 1.8 m, trolley 2.2 kg, 15 segments: the model carries the file's parameters,
    EI is identified again for that chain (within 1.5 % of linear beam theory, as the
    paper's rig), and the held rig sits still at the measured 69.3 mm (0.05 mm over 0.3 s)."""
    params = rigfile.load(_file(tmp_path, LAB)).params
    rig = compiled.make_rig(scenes.scene(params), "nonlinear")
    assert rigparams.of_model(rig.model) == params
    assert int(rig.model.numeric("segments").data[0]) == 15
    ident = identify.identified(params)
    assert float(rig.model.numeric("EI").data[0]) == pytest.approx(ident.chain_EI_N_m2, rel=1e-9)
    assert ident.EI_N_m2 == pytest.approx(identify.beam_theory_EI(params), rel=0.015)
    # the longer span and heavier trolley need a stiffer bridge for the same deflection
    assert ident.EI_N_m2 > 1.5 * identify.identified().EI_N_m2
    assert _held_midspan_m(rig, 0.3) == pytest.approx(0.0693, abs=5e-5)


def test_a_rig_giving_EI_holds_at_its_own_statics(tmp_path: Path) -> None:
    """EI = 120 N m^2 in place of the held deflection: the held state is the chain's
    statics under it (shallower than 69.3 mm: stiffer than identified), c1 = 48 EI / L^3,
    and the replica holds there (0.05 mm) as the reference starts there."""
    loaded = rigfile.load(_file(tmp_path, "EI_N_m2 = 120.0\n"))
    params = loaded.params
    assert params.held_bridge_deflection_m is None
    ident = identify.identified(params)
    assert ident.c1_N_m == pytest.approx(48 * 120.0 / params.span_m**3, rel=1e-12)
    assert 0.04 < ident.held_bridge_deflection_m < 0.0693
    rig = compiled.make_rig(scenes.scene(params), "nonlinear")
    assert _held_midspan_m(rig, 0.3) == pytest.approx(ident.held_bridge_deflection_m, abs=5e-5)
    x0 = reference.initial_state("nonlinear", params)
    assert -x0[0] == pytest.approx(ident.held_bridge_deflection_m, rel=1e-12)
    rows = {r.key: r for r in registry.registry(params, loaded.keys)}
    assert rows["EI_N_m2"].source == "file" and rows["held_bridge_deflection_m"].source == (
        "identified")


def test_the_papers_values_in_a_file_are_the_packaged_rig(tmp_path: Path) -> None:
    """`params --toml` writes the paper's rig; loaded back it is the packaged model."""
    start = tmp_path / "start.toml"
    assert cli.main(["params", "--toml", str(start)]) == 0
    loaded = rigfile.load(start)
    assert loaded.params == PAPER
    assert scenes.scene(loaded.params) == generator.SCENE_PATH


def test_drop_records_its_rig_in_the_json(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """The drop's JSON names the file, the keys it set and every parameter with the
    identified ones; its first sample is the held 69.3 mm of the lab's bridge."""
    rig_path = _file(tmp_path, LAB)
    out = tmp_path / "d.json"
    csv = tmp_path / "d.csv"
    assert cli.main(["drop", "--rig", str(rig_path), "--duration", "0.2", "--json", str(out),
                     "--csv", str(csv), "--rrd", str(tmp_path / "d.rrd")]) == 0
    doc = json.loads(out.read_text())["rig"]
    assert doc["file"] == str(rig_path)
    assert doc["from_file"] == ["segments", "span_m", "trolley_mass_kg"]
    assert doc["params"]["span_m"] == 1.8 and doc["params"]["weight_mass_kg"] == 2.63
    assert doc["identified"]["EI_N_m2"] == pytest.approx(
        identify.identified(rigfile.load(rig_path).params).EI_N_m2, rel=1e-12)
    first = np.genfromtxt(csv, delimiter=",", names=True, max_rows=1)
    assert float(first["bridge_mm"]) == pytest.approx(-69.3, abs=0.01)
    capsys.readouterr()


def test_bad_rig_files_exit_2_one_line_per_field_writing_nothing(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """Three bad fields: three lines naming the file, the line and the field; then a
    rig whose values are each in range but together cannot be held; --rig with --model."""
    bad = _file(tmp_path, "span_mm = 1.8\ndamping_kg_s = -1\nsegments = 20\n", "bad.toml")
    rrd = tmp_path / "d.rrd"
    for command in (["drop", "--rrd", str(rrd)], ["shake", "--sine", "2", "--rrd", str(rrd)],
                    ["table"], ["view"], ["params"]):
        assert cli.main([*command, "--rig", str(bad)]) == 2
        lines = capsys.readouterr().err.splitlines()
        assert [line.split(": ")[3] for line in lines] == ["span_mm", "damping_kg_s = -1",
                                                           "segments = 20"], command
        assert all(line.startswith(f"crane-mj: error: {bad}, line ") for line in lines)
    assert not rrd.exists()
    soft = _file(tmp_path, "contact_stiffness_N_m = 1000\nfloor_z_m = -0.3\n", "soft.toml")
    assert cli.main(["drop", "--rig", str(soft), "--rrd", str(rrd)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(": ")[3].split(" = ")[0] for line in lines] == ["contact_stiffness_N_m",
                                                                      "floor_z_m"]
    assert "at least 5.85e+04 N/m" in lines[0] and "must lie at or below" in lines[1]
    assert cli.main(["drop", "--rig", str(soft), "--model", str(generator.SCENE_PATH)]) == 2
    assert "give one" in capsys.readouterr().err
    assert not rrd.exists()


def test_params_shows_each_values_source(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "p.json"
    assert cli.main(["params", "--rig", str(_file(tmp_path, LAB)), "--json", str(out)]) == 0
    capsys.readouterr()
    doc = json.loads(out.read_text())
    assert {k for k, v in doc.items() if v["source"] == "file"} == {"span_m", "trolley_mass_kg",
                                                                   "segments"}
    assert doc["bridge_mass_kg"]["source"] == "paper"
    assert doc["timestep_s"]["source"] == "chosen"
    assert doc["EI_N_m2"]["source"] == "identified"


def test_shake_records_its_rig(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "s.json"
    assert cli.main(["shake", "--sine", "3", "--pga", "0.05", "--duration", "0.5", "--rig",
                     str(_file(tmp_path, LAB)), "--json", str(out)]) == 0
    capsys.readouterr()
    assert json.loads(out.read_text())["rig"]["params"]["segments"] == 15


def test_a_campaign_resumes_only_with_its_rig(tmp_path: Path,
                                              capsys: pytest.CaptureFixture) -> None:
    """The manifest holds the rig; the same command resumes, the paper's rig is refused."""
    rig_path = _file(tmp_path, LAB)
    out = tmp_path / "c"
    args = ["campaign", "--method", "stripes", "--im", "pga", "--suite", "synthetic:1",
            "--levels", "0.05", "--limit-state", "strain:5000", "--duration", "0.5",
            "--bootstrap", "0", "--workers", "1", "--out", str(out)]
    assert cli.main([*args, "--rig", str(rig_path)]) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["rig"] == rigfile.load(rig_path).params.as_dict()
    assert cli.main([*args, "--rig", str(rig_path)]) == 0
    capsys.readouterr()
    assert cli.main(args) == 2
    assert "differs in model_sha256, rig" in capsys.readouterr().err


@pytest.mark.slow
def test_the_table_of_a_rig_file(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """`table --rig`: both solvers run the file's rig (here more damping, 7 kg/s): its
    reference row is the reference's of that rig, the replica's first wave falls below the
    paper rig's 77.0 mm (pinned in tests/test_table.py), and the JSON records the rig."""
    rig_path = _file(tmp_path, "damping_kg_s = 7.0\n")
    out = tmp_path / "t.json"
    assert cli.main(["table", "--rig", str(rig_path), "--json", str(out), "--workers", "2"]) == 0
    assert f"rig: {rig_path} (damping_kg_s" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["rig"]["from_file"] == ["damping_kg_s"]
    ref = reference.simulate("nonlinear", rig=rigfile.load(rig_path).params)
    expected = criteria.criteria(ref.time_s, ref.bridge_m, ref.trolley_acc_m_s2,
                                 ref.weight_acc_m_s2, ref.bounce)
    rows = {(r.pop("source"), r.pop("variant")): r for r in doc["rows"]}
    # the same equations in another process: to 1e-6, the reference's own tolerance
    # (a library that process has loaded may change its floating-point state)
    assert rows["reference", "nonlinear"] == pytest.approx(expected, rel=1e-6)
    assert rows["replica", "nonlinear"]["bridge_displacement_amplitude_mm"] < 76.5


@pytest.mark.parametrize(("change", "key", "bound"), [
    ({"held_bridge_deflection_m": 0.2}, "held_bridge_deflection_m", "more than 0.152 m"),
    ({"span_m": 0.5}, "held_bridge_deflection_m", "more than 0.05 m"),
    ({"EI_N_m2": 2.0}, "EI_N_m2", "cannot carry the held load"),
    ({"EI_N_m2": 20.0}, "EI_N_m2", "at least"),
    ({"contact_stiffness_N_m": 1e4}, "contact_stiffness_N_m", "at least 5.85e+04 N/m"),
    ({"guide_rope_top_z_m": 0.06}, "guide_rope_top_z_m", "at least 0.094 m"),
    ({"weight_mass_kg": 9000.0}, "weight_mass_kg", "within 1 m of elongation"),
    ({"held_cord_elongation_law_m": 1.0}, "floor_z_m", "must lie at or below"),
    ({"cord_rest_length_m": 0.8}, "floor_z_m", "into the foundation"),
])
def test_a_rig_that_cannot_be_held_is_refused_naming_why(
        change: dict[str, float], key: str, bound: str) -> None:
    """Each value in range, together no rig: the first line names the key and the bound."""
    with pytest.raises(CraneError) as err:
        buildable.check(PAPER.replace(**change))
    first = str(err.value).splitlines()[0]
    assert first.startswith(f"{key} = ") and bound in first


def test_the_papers_rig_and_the_lab_rig_can_be_held(tmp_path: Path) -> None:
    buildable.check(PAPER)
    buildable.check(rigfile.load(_file(tmp_path, LAB)).params)
