"""The recordings: events found exactly, at the rates asked for, within their size, the Table's.

Events are checked on channels built with events at known samples (exact
times), on the real drop (the lift-off the drop prints) and on a shake that
throws the weight into the hanger (the counts of its summary); the recordings
are read back with rerun's RrdReader: the event log, the markers, the
channels' and the scene's sample counts, and the size.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from crane_mj import cli
from crane_mj.common import events, recording
from crane_mj.paper import table as T
from crane_mj.paper import table_recording
from crane_mj.rig import params as P
from crane_mj.rig import variants

DT = 1e-3


def _rows(path: Path) -> dict[str, list[dict]]:
    """Every non-static row of a recording, by entity path."""
    out: dict[str, list[dict]] = {}
    for chunk in RrdReader(str(path)).stream().collect().stream():
        if not chunk.is_static:
            out.setdefault(chunk.entity_path, []).extend(chunk.to_record_batch().to_pylist())
    return out


def _seconds(row: dict) -> float:
    return row["sim_time"].total_seconds()


def _log(rows: dict[str, list[dict]], entity: str = "/events") -> list[tuple[float, str, str]]:
    return [(_seconds(r), r["TextLog:level"][0], r["TextLog:text"][0]) for r in rows[entity]]


# --- extraction on channels with events placed by construction ----------------------------

def _synthetic() -> dict[str, np.ndarray]:
    t = np.arange(1001) * DT  # 1 s at 1 kHz
    bounce = np.zeros(t.size, bool)
    bounce[200:350] = True  # a flight of 0.15 s
    bounce[500:502] = True  # 2 ms: chatter
    bounce[900:] = True  # off the bridge at the end: no landing
    cord = np.full(t.size, 20.0)
    cord[100:400] = 0.0  # slack 0.1 - 0.4 s
    cord[700:750] = -1e-9  # slack, numerically below zero
    impact = np.zeros(t.size)
    impact[600:603] = 50.0
    impact[605:607] = 80.0  # 2 ms later: the same strike
    impact[800:810] = 10.0  # a second strike
    return {"time_s": t, "bounce": bounce, "cord_tension_n": cord, "weight_impact_n": impact}


def test_events_at_the_samples_placed() -> None:
    c = _synthetic()
    t = c["time_s"]
    found = events.extract(c["time_s"], c["bounce"], c["cord_tension_n"], c["weight_impact_n"],
                           release=True)
    assert [(e.time_s, e.kind) for e in found] == [
        (t[0], "release"), (t[100], "slack"), (t[200], "liftoff"), (t[350], "landing"),
        (t[400], "retension"), (t[500], "liftoff"), (t[502], "landing"), (t[600], "strike"),
        (t[700], "slack"), (t[750], "retension"), (t[800], "strike"), (t[900], "liftoff"),
    ]
    levels = {(e.kind, e.time_s): e.level for e in found}
    assert levels["liftoff", t[500]] == levels["landing", t[502]] == "DEBUG"  # 2 ms < 5 ms
    assert levels["liftoff", t[200]] == "INFO" and levels["strike", t[600]] == "WARN"
    strike = next(e for e in found if e.kind == "strike")
    assert "peak 80.0 N" in strike.text  # the merged episode's peak
    assert "after 0.1500 s" in next(e for e in found if e.kind == "landing").text


def test_no_events_in_a_quiet_run_and_no_strike_without_a_hanger() -> None:
    t = np.arange(100) * DT
    assert events.extract(t, np.zeros(100, bool), np.ones(100)) == []
    c = _synthetic()
    found = events.extract(c["time_s"], c["bounce"], c["cord_tension_n"], None)
    assert "strike" not in {e.kind for e in found} and "release" not in {e.kind for e in found}


def test_events_marked_on_the_channels(tmp_path: Path) -> None:
    """log_events: every event in the log, the non-DEBUG ones as points at the channel's value."""
    import rerun.blueprint as rrb

    c = _synthetic()
    found = events.extract(c["time_s"], c["bounce"], c["cord_tension_n"], c["weight_impact_n"])
    path = tmp_path / "e.rrd"
    rec = recording.open_recording(path, rrb.Blueprint(), "test")
    ramp = np.linspace(0.0, 10.0, c["time_s"].size)  # 10 per second
    recording.log_events(rec, found, "/log", c["time_s"], {"liftoff": ("/ch", ramp)})
    rec.flush()
    rec.disconnect()
    rows = _rows(path)
    assert len(rows["/log"]) == len(found)
    points = [(_seconds(r), r["Scalars:scalars"][0]) for r in rows["/ch/liftoff"]]
    assert points == [pytest.approx((0.2, 2.0)), pytest.approx((0.9, 9.0))]  # not 0.5: DEBUG


# --- the real drop and shake -------------------------------------------------------------

@pytest.fixture(scope="module")
def drop(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("drop")
    files = {"rrd": out / "d.rrd", "json": out / "d.json", "full": out / "f.rrd"}
    assert cli.main(["drop", "--duration", "0.5", "--rrd", str(files["rrd"]),
                     "--json", str(files["json"])]) == 0
    assert cli.main(["drop", "--duration", "0.5", "--rrd", str(files["full"]),
                     "--rrd-rate", "5000"]) == 0
    return files


def test_drop_events_and_rates(drop: dict[str, Path]) -> None:
    doc = json.loads(drop["json"].read_text())
    rows = _rows(drop["rrd"])
    log = _log(rows)
    assert log[0] == (0.0, "INFO", "hook released at 0.0000 s")
    liftoffs = [t for t, _, text in log if text.startswith("trolley lifts off")]
    assert liftoffs[0] == pytest.approx(doc["first_liftoff_s"], abs=1e-9)
    assert liftoffs[0] == pytest.approx(0.198, abs=0.001)
    kinds = [text.split(" at ")[0] for _, _, text in log]
    assert "cord goes slack" in kinds and "trolley lands on the bridge" in kinds
    # markers: the lift-off on the contact force, which is zero there
    marker = rows["/channels/force/events/liftoff"][0]
    assert _seconds(marker) == pytest.approx(liftoffs[0]) and marker["Scalars:scalars"] == [0.0]
    # the channels at 500 Hz and the scene at 120 Hz, over 0.5 s with both ends
    assert len(rows["/channels/displacement/bridge_mm"]) == 0.5 * recording.CHANNEL_RATE_HZ + 1
    assert len(rows["/rig/weight/weight_collision"]) == 0.5 * recording.SCENE_RATE_HZ + 1
    assert len(rows["/rig/cord"]) == 0.5 * recording.SCENE_RATE_HZ + 1
    frames = np.array([_seconds(r) for r in rows["/rig/cord"]])  # the steps nearest k / 120 s
    nominal = np.arange(frames.size) / recording.SCENE_RATE_HZ
    assert np.max(np.abs(frames - nominal)) <= 0.5 / P.SAMPLE_RATE_HZ + 1e-9


def test_drop_at_full_rate(drop: dict[str, Path]) -> None:
    rows = _rows(drop["full"])
    assert len(rows["/channels/force/contact_force_n"]) == 0.5 * P.SAMPLE_RATE_HZ + 1
    assert len(rows["/rig/cord"]) == 0.5 * recording.SCENE_RATE_HZ + 1  # the scene unchanged
    assert _log(rows) == _log(_rows(drop["rrd"]))  # events from every step either way
    assert drop["rrd"].stat().st_size < drop["full"].stat().st_size / 2


@pytest.mark.parametrize("rate", ["3000", "10000"])
def test_rrd_rate_must_divide_the_step_rate(rate: str, tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["drop"], ["shake", "--sine", "2"]):
        assert cli.main([*argv, "--duration", "0.1", "--rrd", str(tmp_path / "x.rrd"),
                         "--rrd-rate", rate]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--rrd-rate" in err[0] and "whole number" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_shake_events_agree_with_its_summary(tmp_path: Path) -> None:
    """A 2 Hz 1 g sine throws the weight into the hanger: every count matches the JSON's."""
    rrd, out = tmp_path / "s.rrd", tmp_path / "s.json"
    assert cli.main(["shake", "--sine", "2", "--pga", "1", "--duration", "3",
                     "--rrd", str(rrd), "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    log = _log(_rows(rrd))
    count = {k: sum(text.startswith(w) for _, _, text in log) for k, w in events.KINDS.items()}
    assert count["release"] == 0
    assert count["liftoff"] == doc["uplift_count"] > 0
    assert count["slack"] == doc["slack_count"] > 0
    assert count["strike"] == doc["weight_impact_count"] >= 1
    strike = next(line for line in log if "strikes" in line[2])
    assert strike[1] == "WARN" and "hanger" in strike[2]
    peak = float(strike[2].split("peak ")[1].split(" N")[0])
    assert peak == pytest.approx(doc["peak_weight_impact_n"], abs=0.05)
    rows = _rows(rrd)
    assert len(rows["/channels/ground/ground_acc_z_m_s2"]) == 3 * recording.CHANNEL_RATE_HZ + 1
    assert len(rows["/channels/acceleration/events/strike"]) == count["strike"]


def test_shake_size_per_second_within_the_bound(tmp_path: Path) -> None:
    """2 s and 4 s shakes at the default rates: 60 s, extrapolated linearly, under 20 MB."""
    size = {}
    for seconds in (2, 4):
        rrd = tmp_path / f"s{seconds}.rrd"
        argv = ["shake", "--sine", "2", "--duration", f"{seconds}", "--rrd", f"{rrd}"]
        assert cli.main(argv) == 0
        size[seconds] = rrd.stat().st_size
    per_second = (size[4] - size[2]) / 2
    assert per_second > 0 and size[2] + 58 * per_second < 20e6


@pytest.mark.slow
def test_minute_long_shake_under_20_mb(tmp_path: Path) -> None:
    rrd = tmp_path / "s.rrd"
    assert cli.main(["shake", "--sine", "2", "--duration", "60", "--rrd", str(rrd)]) == 0
    assert rrd.stat().st_size < 20e6
    rows = _rows(rrd)
    assert len(rows["/channels/strain/strain_gauge_1_ue"]) == 60 * recording.CHANNEL_RATE_HZ + 1
    assert len(rows["/rig/trolley/trolley_frame_collision"]) >= 60 * recording.SCENE_RATE_HZ + 1


# --- the Table's recording ------------------------------------------------------------------

def _fake_run(source: str, variant: str) -> T.SolverRun:
    """A 0.5 s run at 5 kHz with one flight (0.2 - 0.26 s) and one slack (0.15 - 0.3 s)."""
    t = np.arange(2501) / P.SAMPLE_RATE_HZ
    bounce = (t >= 0.2) & (t < 0.26)
    cord = np.where((t >= 0.15) & (t < 0.3), 0.0, 30.0)
    return T.SolverRun(source, variant, t, -0.07 + 0.08 * np.sin(5 * t), 10 * np.sin(40 * t),
                       12 * np.sin(30 * t), bounce, {}, 0.0, cord,
                       np.zeros(t.size) if source == "replica" else None)


def test_table_recording_side_by_side(tmp_path: Path) -> None:
    runs = [_fake_run(s, v) for v in variants.VARIANTS for s in T.SOURCES]
    path = tmp_path / "t.rrd"
    table_recording.write(T.Table(runs, 0.5, 0.0, 1), path)
    rows = _rows(path)
    for v in variants.VARIANTS:
        for source in T.SOURCES:
            for channel in table_recording.CHANNELS:
                assert len(rows[f"/{source}/{v}/{channel}"]) == 0.5 * recording.CHANNEL_RATE_HZ + 1
            assert [text.split(" at ")[0] for _, _, text in _log(rows, f"/{source}/{v}/events")] \
                == ["hook released", "cord goes slack", "trolley lifts off the bridge",
                    "trolley lands on the bridge", "cord taut again"]
        crest = rows[f"/published/{v}/bridge_mm/experiment"]
        assert [r["Scalars:scalars"] for r in crest] == [
            [pytest.approx(-70.0 + P.PUBLISHED_EXPERIMENT["bridge_displacement_amplitude_mm"])]] * 2
        amp = P.PUBLISHED_EXPERIMENT["weight_acceleration_amplitude_m_s2"]
        assert rows[f"/published/{v}/weight_acc_m_s2/experiment"][0]["Scalars:scalars"] == [
            amp, -amp]
        flight = [_seconds(r) for r in rows[f"/published/{v}/bounce/experiment"]]
        assert flight == pytest.approx([0.2, 0.2 + P.PUBLISHED_EXPERIMENT["bounce_duration_s"]])
    paper = rows["/published/nonlinear/trolley_acc_m_s2/paper"][0]["Scalars:scalars"]
    amp = P.PUBLISHED_NONLINEAR_MODEL["trolley_acceleration_amplitude_m_s2"]
    assert paper == [amp, -amp]
    assert "/published/linear/bridge_mm/paper" not in rows  # the paper gives model 4's only
    # the blueprint: a column per variant, a panel per channel with both solvers in it
    root = table_recording.blueprint().root_container
    columns = root.contents[0].contents
    assert [c.name for c in columns] == list(variants.VARIANTS)
    assert all(len(c.contents) == len(table_recording.CHANNELS) for c in columns)


@pytest.mark.slow
def test_table_cli_writes_the_recording(tmp_path: Path) -> None:
    path = tmp_path / "t.rrd"
    assert cli.main(["table", "--rrd", str(path)]) == 0
    rows = _rows(path)
    liftoffs = [t for t, _, text in _log(rows, "/replica/nonlinear/events")
                if text.startswith("trolley lifts off")]
    assert liftoffs[0] == pytest.approx(0.198, abs=0.001)
    assert len(rows["/reference/linear/bridge_mm"]) == 3 * recording.CHANNEL_RATE_HZ + 1
