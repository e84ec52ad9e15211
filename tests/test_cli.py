"""crane-mj drop and params: file schemas, the recording's content, bad input."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from crane_mj import cli
from crane_mj.common import runs
from crane_mj.rig import params as P


@pytest.fixture(scope="module")
def drop_files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("drop")
    files = {"rrd": out / "d.rrd", "csv": out / "d.csv", "json": out / "d.json"}
    argv = ["drop", "--duration", "0.5"] + [a for k, p in files.items() for a in (f"--{k}", str(p))]
    assert cli.main(argv) == 0
    return files


def test_json_schema(drop_files: dict[str, Path]) -> None:
    doc = json.loads(drop_files["json"].read_text())
    for key in ("sim_time_s", "wall_time_s", "steps", "timestep_s", "channels", "peaks"):
        assert key in doc
    assert doc["channels"] == list(runs.CHANNELS)
    assert set(doc["peaks"]) == set(runs.CHANNELS) - {"time_s"}
    assert doc["sim_time_s"] == pytest.approx(0.5)
    # every step to the last sample, and the one leaving it (its sensors)
    assert doc["steps"] == round(0.5 / doc["timestep_s"]) + 1
    assert doc["peaks"]["bridge_mm"] == pytest.approx(69.3, rel=0.01)


def test_csv_schema(drop_files: dict[str, Path]) -> None:
    with open(drop_files["csv"]) as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == list(runs.CHANNELS)
    assert len(rows) == 1 + round(0.5 * P.SAMPLE_RATE_HZ) + 1  # over 0.5 s, both ends
    first = dict(zip(rows[0], map(float, rows[1]), strict=True))
    assert first["bridge_mm"] == pytest.approx(-69.3, abs=0.01)
    # the held state is static: sample 0's acceleration (the first step's mean,
    # the cord unchanged) is the supports' micrometre settling, 1.2 m/s^2 for 0.2 ms
    assert abs(first["trolley_acc_m_s2"]) < 1.5


def test_recording_holds_channels_and_scene(drop_files: dict[str, Path]) -> None:
    store = RrdReader(str(drop_files["rrd"])).stream().collect()
    text = str(store.summary())
    for name in runs.CHANNELS[1:]:
        assert f"/{name} " in text, name
    for entity in ("/rig/trolley/trolley_frame_collision", "/rig/weight/weight_collision",
                   "/rig/seg_10/seg_10_collision", "/rig/cord", "/rig/world/guide_rope_0_visual",
                   "/rig/world/pin_support_visual"):
        assert entity in text, entity
    assert "Transform3D" in text and "sim_time" in text
    # the events: a text log and markers on the panels (tests/test_recordings.py reads them)
    assert "/events " in text and "TextLog:text" in text
    assert "/channels/force/events/liftoff " in text and "SeriesPoints:markers" in text


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "crane_mj.cli", *args],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args,needle", [
    (("drop", "--variant", "bogus"), "invalid choice"),
    (("drop", "--duration", "0"), "must be positive"),
    (("drop", "--rate", "-5"), "must be positive"),
    (("drop", "--rate", "3000"), "whole number of timesteps"),
    (("drop", "--model", "no/such.xml"), "model file not found"),
])
def test_bad_input_one_line_exit_2(args: tuple[str, ...], needle: str) -> None:
    result = _run(*args)
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert needle in result.stderr


@pytest.mark.slow
def test_malformed_model_and_unwritable_output(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    result = _run("drop", "--model", str(bad), "--rrd", str(tmp_path / "x.rrd"))
    assert result.returncode == 2 and "not a valid MJCF" in result.stderr
    assert list(tmp_path.iterdir()) == [bad]  # nothing written
    result = _run("drop", "--json", str(tmp_path / "missing" / "x.json"),
                  "--rrd", str(tmp_path / "y.rrd"))
    assert result.returncode == 2 and "does not exist" in result.stderr
    assert not (tmp_path / "y.rrd").exists()


def test_params_json(tmp_path: Path) -> None:
    """--json PATH writes the file, as in every other command; the table still prints."""
    result = _run("params", "--json", str(tmp_path / "params.json"))
    assert result.returncode == 0 and "EI_N_m2" in result.stdout
    doc = json.loads((tmp_path / "params.json").read_text())
    for key in ("EI_N_m2", "c1_N_m", "m1_kg", "segments", "timestep_s"):
        assert key in doc and doc[key]["source"] in ("paper", "identified", "chosen")
    assert doc["c1_N_m"]["value"] == pytest.approx(48 * doc["EI_N_m2"]["value"] / 1.52**3)
