"""``crane-mj campaign``: small campaigns of short synthetic motions (2 s), their
rows against the shake's own functions, determinism across worker counts and a
Dask cluster, resume after a kill, the impact limit state, failed runs (the
shake replaced in-process), and one-line errors for bad input."""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import dataclasses
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crane_mj import cli
from crane_mj.campaign import definition, executors, outdir, preflight, runner
from crane_mj.campaign.definition import LimitState, RunSpec, model_digest, parse_limit_state
from crane_mj.campaign.journal import run_key
from crane_mj.campaign.outdir import (
    FRAGILITY_JSON,
    FRAGILITY_PNG,
    IDA_JSON,
    JOURNAL,
    MANIFEST,
    RESULTS,
    STRIPES_JSON,
    STRIPES_PNG,
)
from crane_mj.campaign.plan import make_plan
from crane_mj.campaign.runner import COLUMNS, PEAK_KEYS, first_period_s, intensity_g, run_one
from crane_mj.cli import campaign as campaign_cli
from crane_mj.common import memory
from crane_mj.common.errors import CraneError, InterpenetrationError
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation, huntfill, response, sources, spectra

DURATION = "2"
STRIPES = ["--suite", "synthetic:2", "--im", "pga", "--limit-state", "strain:800",
           "--method", "stripes", "--levels", "0.3", "0.6", "0.9", "--duration", DURATION]
IDA = ["--suite", "synthetic:2", "--im", "sa-t1", "--limit-state", "strain:800",
       "--im-start", "0.2", "--im-step", "0.2", "--im-growth", "0.1", "--resolution", "0.05",
       "--duration", DURATION]


def _run(args: list[str], out: Path, *extra: str) -> int:
    return cli.main(["campaign", *args, "--out", str(out), *extra])


def _physics(path: Path) -> list[list[str]]:
    """A results CSV's cells, every column but wall_time_s (the one not set by the inputs)."""
    rows = list(csv.reader(path.read_text().splitlines()))
    drop = rows[0].index("wall_time_s")
    return [r[:drop] + r[drop + 1:] for r in rows]


def _journal_keys(out: Path) -> list[tuple[str, str]]:
    with open(out / JOURNAL) as handle:
        return [run_key(r["record_key"], float(r["im_g"])) for r in csv.DictReader(handle)]


@pytest.fixture(scope="module")
def stripes_two_workers(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("stripes2")
    assert _run(STRIPES, out, "--workers", "2") == 0
    return out


@pytest.fixture(scope="module")
def ida_reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("ida")
    assert _run(IDA, out, "--workers", "2") == 0
    return out


@pytest.mark.slow
def test_stripes_rows_fit_and_outputs(stripes_two_workers: Path) -> None:
    out = stripes_two_workers
    with open(out / RESULTS) as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == COLUMNS and len(rows) == 2 * 3
    assert [(r["record_key"], float(r["im_g"])) for r in rows] == [
        (f"synthetic:{s}", x) for s in (0, 1) for x in (0.3, 0.6, 0.9)]
    for r in rows:
        assert r["status"] == "ok" and r["error"] == ""
        assert float(r["im_applied_g"]) == pytest.approx(float(r["im_g"]), rel=1e-12)
        assert int(r["exceeded"]) == (float(r["peak_strain_ue"]) >= 800.0)
    doc = json.loads((out / FRAGILITY_JSON).read_text())
    counts = [s["exceeded"] for s in doc["stripes"]]
    assert counts == [sum(int(r["exceeded"]) for r in rows if float(r["im_g"]) == x)
                      for x in (0.3, 0.6, 0.9)]
    assert (out / FRAGILITY_PNG).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / STRIPES_PNG).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    stripes = json.loads((out / STRIPES_JSON).read_text())["stripes"]
    assert [s["edp"] for s in stripes] == [[float(r["peak_strain_ue"]) for r in rows
                                            if float(r["im_g"]) == x] for x in (0.3, 0.6, 0.9)]
    assert json.loads((out / MANIFEST).read_text())["levels_g"] == [0.3, 0.6, 0.9]


@pytest.mark.slow
def test_a_row_is_the_shake_of_that_record_at_that_intensity(stripes_two_workers: Path) -> None:
    """One row against crane-mj shake's public functions, called here directly."""
    with open(stripes_two_workers / RESULTS) as handle:
        row = next(r for r in csv.DictReader(handle) if r["record_key"] == "synthetic:1"
                   and float(r["im_g"]) == 0.6)
    rig = make_rig(variant="nonlinear")
    dt = float(rig.model.opt.timestep)
    loaded = sources.load_motion(sources.Source(synthetic=1), dt, float(DURATION))
    base = excitation.base_motion(loaded.motion, "vertical", loaded.duration_s, dt, 0.6,
                             loaded.vertical_ratio, loaded.baseline)
    doc = response.summary(rig, response.shake(rig, base))
    assert row["status"] == "ok" and row["error"] == ""
    for key in PEAK_KEYS:
        expected = doc[key]
        assert (row[key] == "" if expected is None else float(row[key]) == expected), key
    psa = spectra.response_spectrum(base.vertical_m_s2, dt, np.array([first_period_s()]), 0.05)
    assert intensity_g(base, "sa-t1") == pytest.approx(psa[0] / 9.80665, rel=1e-12)


@pytest.mark.slow
def test_same_results_with_one_worker(stripes_two_workers: Path, tmp_path: Path) -> None:
    assert _run(STRIPES, tmp_path, "--workers", "1") == 0
    assert _physics(tmp_path / RESULTS) == _physics(stripes_two_workers / RESULTS)
    for name in (FRAGILITY_JSON, STRIPES_JSON):  # the bootstrap and the curves too
        assert (tmp_path / name).read_bytes() == (stripes_two_workers / name).read_bytes()


@pytest.mark.slow
def test_ida_capacities_are_bracketed_to_the_resolution(ida_reference: Path) -> None:
    doc = json.loads((ida_reference / FRAGILITY_JSON).read_text())
    with open(ida_reference / RESULTS) as handle:
        rows = list(csv.DictReader(handle))
    assert doc["fit"]["n"] == 2 and len(doc["records"]) == 2
    for rec in doc["records"]:
        mine = {float(r["im_g"]): int(r["exceeded"]) for r in rows
                if r["record_key"] == rec["record_key"]}
        cap = rec["capacity_g"]
        assert mine[cap] == 1 and rec["runs"] == len(mine)
        below = [x for x, e in mine.items() if not e and x < cap]
        assert below and cap - max(below) <= 0.05  # the last survivor within the resolution
        assert all(e for x, e in mine.items() if x > cap)
    caps = np.log([r["capacity_g"] for r in doc["records"]])
    assert doc["fit"]["theta_g"] == pytest.approx(np.exp(caps.mean()), rel=1e-12)
    assert doc["fit"]["beta"] == pytest.approx(caps.std(ddof=0), rel=1e-12)


@pytest.mark.slow
def test_resume_after_a_kill(ida_reference: Path, tmp_path: Path) -> None:
    """Kill a campaign (and its workers) mid-way, rerun it: no lost or duplicate runs,
    the same final table as the uninterrupted campaign."""
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "crane_mj.cli", "campaign", *IDA, "--workers", "1",
           "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    journal = out / JOURNAL
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and journal.read_text().count("\n") >= 1 + 3:
                break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done_before = len(_journal_keys(out))
    total = len(_journal_keys(ida_reference))
    assert 3 <= done_before < total and not (out / FRAGILITY_JSON).exists()
    assert _run(IDA, out, "--workers", "2") == 0
    keys = _journal_keys(out)
    assert len(keys) == len(set(keys)) == total
    assert _physics(out / RESULTS) == _physics(ida_reference / RESULTS)
    for name in (FRAGILITY_JSON, IDA_JSON):
        assert (out / name).read_bytes() == (ida_reference / name).read_bytes()


@pytest.mark.slow
def test_rerun_of_a_finished_campaign_runs_nothing_and_drops_a_torn_line(
    ida_reference: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "copy"
    out.mkdir()
    for name in (MANIFEST, JOURNAL):
        (out / name).write_bytes((ida_reference / name).read_bytes())
    with open(out / JOURNAL, "a") as handle:
        handle.write("synthetic:0,kanai-tajimi seed 0,0.9")  # a write cut by a kill
    assert _run(IDA, out, "--workers", "1") == 0
    assert (out / JOURNAL).read_bytes() == (ida_reference / JOURNAL).read_bytes()
    assert _physics(out / RESULTS) == _physics(ida_reference / RESULTS)
    assert "theta" in capsys.readouterr().out


def test_progress_bar_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert _run(["--suite", "synthetic:1", "--im", "pga", "--limit-state", "slack", "--method",
                 "stripes", "--levels", "0.2", "3", "--duration", "1"], tmp_path,
                "--workers", "1") == 0
    captured = capsys.readouterr()
    assert "2/2 runs" in captured.err and "ETA" in captured.err
    assert "kanai-tajimi seed 0" in captured.err


@pytest.mark.slow
def test_dask_local_cluster_gives_the_same_results(stripes_two_workers: Path,
                                                   tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        assert _run(STRIPES, tmp_path, "--scheduler", cluster.scheduler_address) == 0
    assert _physics(tmp_path / RESULTS) == _physics(stripes_two_workers / RESULTS)
    assert (tmp_path / FRAGILITY_JSON).read_bytes() == \
        (stripes_two_workers / FRAGILITY_JSON).read_bytes()


# --- the impact limit state and failed runs -------------------------------------------------


@pytest.mark.parametrize(("text", "threshold", "label", "words"), [
    ("impact", 0.0, "impact", "weight impact"),
    (" impact ", 0.0, "impact", "weight impact"),
    ("impact:250", 250.0, "impact:250", "weight impact force >= 250 N"),
    ("impact:0.5", 0.5, "impact:0.5", "weight impact force >= 0.5 N"),
])
def test_impact_limit_state_parsing(text: str, threshold: float, label: str, words: str) -> None:
    limit = parse_limit_state(text)
    assert limit == LimitState("impact", threshold)
    assert limit.label == label and limit.describe() == words
    assert parse_limit_state(limit.label) == limit


@pytest.mark.parametrize("text", ["impact:0", "impact:-3", "impact:x", "impact:inf",
                                  "impact:nan", "impacts", "impact:1:2"])
def test_bad_impact_limit_states(text: str) -> None:
    with pytest.raises(CraneError, match="unknown limit state.*impact:N"):
        parse_limit_state(text)


@pytest.mark.parametrize(("count", "peak_n", "expected"), [
    (0, 0.0, {"impact": False, "impact:100": False}),
    (1, 99.9, {"impact": True, "impact:100": False}),
    (2, 100.0, {"impact": True, "impact:100": True, "impact:100.5": False}),
    (0, 150.0, {"impact": False, "impact:100": False}),  # no episode: no impact
])
def test_impact_reached(count: int, peak_n: float, expected: dict[str, bool]) -> None:
    doc = {"weight_impact_count": count, "peak_weight_impact_n": peak_n, "uplift_count": 0,
           "max_uplift_mm": 0.0, "slack_count": 0, "peak_strain_ue": 0.0}
    assert {k: parse_limit_state(k).reached(doc) for k in expected} == expected


MESSAGE = "1.234 s: weight and trolley interpenetrate by 12.0 mm, deeper than the guard"
FAKE = ["--suite", "synthetic:2", "--im", "pga", "--limit-state", "impact:100",
        "--duration", "1"]
FAKE_STRIPES = [*FAKE, "--method", "stripes", "--levels", "0.2", "0.4", "0.6"]
FAKE_IDA = [*FAKE, "--im-start", "0.1", "--im-step", "0.2", "--im-growth", "0",
            "--resolution", "0.1", "--im-max", "1"]


class _InProcess(executors.Executor):
    """Runs in this process, so that the monkeypatched shake is the one called."""

    workers = 1

    def submit(self, spec: RunSpec) -> cf.Future:
        future: cf.Future = cf.Future()
        try:
            future.set_result(run_one(spec))
        except Exception as exc:
            future.set_exception(exc)
        return future

    def wait_any(self, futures: Iterable[cf.Future]) -> set[cf.Future]:
        return set(futures)

    def close(self) -> None:
        pass


class FakeShake:
    """No simulation: the weight strikes with 300 N x PGA/g x (1 + seed), an impact
    once that is >= 100 N; the run ``failing`` (record name, design PGA [g]) raises
    the guard's error (every run, with ``fail_all``). ``calls``: the shakes run, as
    (record, PGA)."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, float]] = []
        self.failing = ("", 0.0)
        self.fail_all = False

    def shake(self, rig: object, base: excitation.BaseMotion) -> excitation.BaseMotion:
        self.calls.append((base.name, base.pga_g))
        if self.fail_all or (base.name == self.failing[0]
                             and base.pga_g == pytest.approx(self.failing[1])):
            raise InterpenetrationError(MESSAGE)
        return base

    def summary(self, rig: object, base: excitation.BaseMotion) -> dict[str, object]:
        force = 300.0 * base.pga_g * (1 + int(base.name.split()[-1]))
        doc: dict[str, object] = dict.fromkeys(PEAK_KEYS, 0.0)
        doc.update(record=base.name, uplift_count=0, slack_count=0,
                   weight_impact_count=int(force >= 100.0),
                   peak_weight_impact_n=force if force >= 100.0 else 0.0, wall_time_s=0.0)
        return doc


@pytest.fixture
def fake(monkeypatch: pytest.MonkeyPatch) -> FakeShake:
    faked = FakeShake()
    monkeypatch.setattr(response, "shake", faked.shake)
    monkeypatch.setattr(response, "summary", faked.summary)
    monkeypatch.setattr(executors, "factory", lambda workers, scheduler: _InProcess)
    return faked


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def test_a_failed_run_is_journalled_and_the_stripes_leave_it_out(
    fake: FakeShake, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fake.failing = ("kanai-tajimi seed 1", 0.4)
    assert _run(FAKE_STRIPES, tmp_path) == 0
    captured = capsys.readouterr()
    assert len(fake.calls) == 6
    journal = _rows(tmp_path / JOURNAL)
    failed = [r for r in journal if r["status"] == "failed"]
    assert len(journal) == 6 and len(failed) == 1
    row = failed[0]
    assert (row["record_key"], float(row["im_g"])) == ("synthetic:1", 0.4)
    assert row["error"] == MESSAGE and row["record"] == "kanai-tajimi seed 1"
    assert float(row["im_applied_g"]) == pytest.approx(0.4, rel=1e-12)
    assert all(row[k] == "" for k in (*PEAK_KEYS, "exceeded", "wall_time_s"))
    assert all(r["status"] == "ok" and r["error"] == "" for r in journal if r is not row)
    results = _rows(tmp_path / RESULTS)
    assert [r["status"] for r in results] == ["ok"] * 4 + ["failed", "ok"]
    assert results[4]["error"] == MESSAGE
    doc = json.loads((tmp_path / FRAGILITY_JSON).read_text())
    assert doc["failed_runs"] == 1 and doc["runs"] == 6
    # forces: seed 0 60, 120, 180 N; seed 1 120, (failed), 360 N
    assert [(s["runs"], s["exceeded"], s["failed"]) for s in doc["stripes"]] == [
        (2, 1, 0), (1, 1, 1), (2, 2, 0)]
    assert doc["fit"] is not None and doc["fit"]["n"] == 5
    assert "6 runs, 1 failed" in captured.out and "left out of the counts" in captured.out
    assert f"run failed (journalled): synthetic:1 at pga 0.4 g: {MESSAGE}" in captured.err

    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    fake.calls.clear()
    assert _run(FAKE_STRIPES, tmp_path) == 0  # the resume repeats nothing, the failure included
    assert fake.calls == []
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    del before[FRAGILITY_PNG], after[FRAGILITY_PNG]
    assert after == before


def test_ida_counts_a_failed_run_as_reaching_the_limit_state(
    fake: FakeShake, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Seed 0 strikes with 30, 90, 150 N at 0.1, 0.3, 0.5 g: its run at 0.3 g fails,
    so its capacity is 0.3 g (the fill's 0.2 and 0.25 g do not reach it), not 0.35 g."""
    fake.failing = ("kanai-tajimi seed 0", 0.3)
    assert _run(FAKE_IDA, tmp_path) == 0
    doc = json.loads((tmp_path / FRAGILITY_JSON).read_text())
    assert doc["failed_runs"] == 1
    seed0, seed1 = doc["records"]
    assert seed0["capacity_g"] == pytest.approx(0.3) and seed0["failed"] == 1
    assert seed0["runs"] == 4
    assert seed1["capacity_g"] == pytest.approx(0.2) and seed1["failed"] == 0
    assert doc["fit"]["n"] == 2
    out = capsys.readouterr().out
    assert "1 failed" in out and "counted as reaching the limit state" in out
    journal = (tmp_path / JOURNAL).read_bytes()
    assert journal.count(b",failed,") == 1
    fake.calls.clear()
    assert _run(FAKE_IDA, tmp_path) == 0
    assert fake.calls == [] and (tmp_path / JOURNAL).read_bytes() == journal


def test_an_old_campaign_directory_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    parser = argparse.ArgumentParser()
    campaign_cli.add_parser(parser.add_subparsers())
    manifest = campaign_cli.campaign_from_args(
        parser.parse_args(["campaign", *STRIPES, "--out", str(tmp_path)])).manifest()
    manifest["schema"] = 2  # the journal without its CRC-32 column
    (tmp_path / MANIFEST).write_text(json.dumps(manifest))
    (tmp_path / JOURNAL).write_text(",".join(COLUMNS) + "\n")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    line = _one_line_error(capsys, [*STRIPES, "--out", str(tmp_path)])
    assert "schema 2" in line and "schema 3" in line and "another --out" in line
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


# --- bad input ----------------------------------------------------------------------------


def _one_line_error(capsys: pytest.CaptureFixture[str], args: list[str]) -> str:
    try:
        code = cli.main(["campaign", *args])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("crane-mj: error: "), err
    return lines[0]


@pytest.mark.parametrize(("change", "message"), [
    (("--suite", "peer-nga"), "unknown suite"),
    (("--suite", "synthetic:0"), "unknown suite"),
    (("--im", "pgv"), ("invalid choice", "'pgv'", "pga", "sa-t1")),
    (("--limit-state", "collapse"), "unknown limit state"),
    (("--limit-state", "strain:-5"), "unknown limit state"),
    (("--limit-state", "impact:0"), ("unknown limit state", "impact:N (N > 0 newtons)")),
    (("--limit-state", "impact:heavy"), "unknown limit state"),
    (("--levels", "0.3", "0.3", "0.9"), "strictly increasing"),
    (("--levels", "0.9", "0.3"), "strictly increasing"),
    (("--method", "cloud"), ("invalid choice", "'cloud'", "ida", "stripes")),
    (("--levels", "0.3,0.3", "0.9"), "strictly increasing"),
    (("--levels", "0.3,,0.9"), "empty item"),
    (("--workers", "-1"), "must be a positive integer (1, 2, ...) or 0 for one per core"),
    (("--workers", "two"), "not an integer"),
    (("--scheduler", "localhost"), "bad scheduler address"),
])
def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                   change: tuple[str, ...], message: str | tuple[str, ...]) -> None:
    args = list(STRIPES)
    i = args.index(change[0]) if change[0] in args else len(args)
    if change[0] == "--levels":
        args = args[:i] + list(change) + args[i + 4:]  # STRIPES gives three levels
    elif i < len(args):
        args[i + 1] = change[1]
    else:
        args += list(change)
    line = _one_line_error(capsys, [*args, "--out", str(tmp_path / "x")])
    assert all(m in line for m in ((message,) if isinstance(message, str) else message)), line
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("form", [["0.3", "0.6", "0.9"], ["0.3,0.6,0.9"], ["0.3,0.6", "0.9"]])
def test_levels_spaced_or_comma_separated(form: list[str]) -> None:
    parser = argparse.ArgumentParser()
    campaign_cli.add_parser(parser.add_subparsers())
    i = STRIPES.index("--levels")
    args = parser.parse_args(["campaign", *STRIPES[:i], "--levels", *form, *STRIPES[i + 4:],
                              "--out", "x"])
    assert args.levels == [0.3, 0.6, 0.9]


@pytest.mark.slow
def test_unreachable_scheduler(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("distributed")
    line = _one_line_error(capsys, [*STRIPES, "--scheduler", "tcp://127.0.0.1:9",
                                    "--out", str(tmp_path / "x")])
    assert "cannot reach Dask scheduler" in line
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_foreign_out_dir_is_refused_untouched(stripes_two_workers: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    before = {p.name: p.read_bytes() for p in stripes_two_workers.iterdir()}
    other = [*STRIPES[:-2], "--duration", "1.5"]
    line = _one_line_error(capsys, [*other, "--out", str(stripes_two_workers)])
    assert "different campaign" in line and "duration_s" in line
    assert {p.name: p.read_bytes() for p in stripes_two_workers.iterdir()} == before


@pytest.mark.slow
def test_campaign_of_another_model_is_refused(stripes_two_workers: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """The manifest records the model file's digest: the same command on a changed
    model (another solver, step or parameter) is a different campaign."""
    out = tmp_path / "old"
    out.mkdir()
    manifest = json.loads((stripes_two_workers / MANIFEST).read_text())
    assert manifest["model_sha256"] == model_digest()
    manifest["model_sha256"] = "0" * 64
    (out / MANIFEST).write_text(json.dumps(manifest))
    line = _one_line_error(capsys, [*STRIPES, "--out", str(out)])
    assert "different campaign" in line and "model_sha256" in line


def test_campaign_files_without_manifest_are_refused(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / JOURNAL).write_text("somebody's results\n")
    assert "no manifest" in _one_line_error(capsys, [*STRIPES, "--out", str(tmp_path)])
    assert (tmp_path / JOURNAL).read_text() == "somebody's results\n"


# --- bounds, the lock, the directory left behind -------------------------------------------


@pytest.mark.parametrize(("change", "message"), [
    (("--resolution", "1e-300"), ("--resolution 1e-300 g is finer than allowed",
                                  "at least 1e-05 g (1e-06 x --im-max 10 g)")),
    (("--im-step", "1e-300"), "--im-step 1e-300 g is finer than allowed"),
    (("--im-step", "0.01", "--im-growth", "0"), "more than 500 runs per record"),
    (("--duration", "1e12"), ("--duration 1e+12 s: 5e+15 steps need about", "of memory")),
    (("--duration", "0.001"), "duration must be >= dt"),
    (("--suite", "synthetic:10001"), "1 <= N <= 10000"),
])
def test_runaway_values_are_refused_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: tuple[str, ...],
    message: str | tuple[str, ...]
) -> None:
    i = IDA.index("--duration")
    args = [*IDA[:i], *IDA[i + 2:], "--im-max", "10", *change]
    if "--duration" not in change:
        args += ["--duration", DURATION]
    if "--im-growth" in change:
        j = args.index("--im-growth")
        del args[j:j + 2]
        args += ["--im-growth", "0"]
    line = _one_line_error(capsys, [*args, "--workers", "1", "--out", str(tmp_path / "x")])
    assert all(m in line for m in ((message,) if isinstance(message, str) else message)), line
    assert not (tmp_path / "x").exists()


def test_memory_check_counts_the_workers(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 60 s run is 300 001 steps of 576 bytes (34 recorded doubles and 22 channels a
    sample, 16 doubles of base motion), 173 MB: one fits in half of 500 MiB, two do not."""
    monkeypatch.setattr(memory, "available_bytes", lambda: 500 * 2**20)
    campaign = _campaign([*STRIPES[:-1], "60"])
    per_step = preflight.run_bytes_per_step(make_rig().model)
    assert per_step == 576
    preflight.check_memory(campaign, per_step, 60.0, 1, "--duration 60 s")
    with pytest.raises(CraneError, match=r"^--duration 60 s, 2 runs at once: 3e\+05 steps need "
                       r"about 346 MB of memory; 262 MB can be used here"):
        preflight.check_memory(campaign, per_step, 60.0, 2, "--duration 60 s")


def _campaign(args: list[str]) -> definition.Campaign:
    parser = argparse.ArgumentParser()
    campaign_cli.add_parser(parser.add_subparsers())
    return campaign_cli.campaign_from_args(parser.parse_args(["campaign", *args, "--out", "x"]))


class _CountingRows(dict):
    """The journal's rows as the plan sees them; fails (not spins) past ``limit`` reads."""

    def __init__(self, limit: int) -> None:
        super().__init__()
        self.reads, self.limit = 0, limit

    def get(self, key: object, default: object = None) -> object:
        self.reads += 1
        assert self.reads <= self.limit, "the plan keeps replaying the same runs"
        return super().get(key, default)


def _drive(campaign: definition.Campaign, exceeds: Callable[[str, float], bool],
           limit: int = 100_000) -> dict[str, list[float]]:
    """Run an IDA plan on a synthetic response ``exceeds(record, im)``, as the driver does
    (the row journalled, then told); the intensities each record ran, in order."""
    rows = _CountingRows(limit)
    plan = make_plan(campaign, rows)
    ran: dict[str, list[float]] = {r.key: [] for r in campaign.records}
    queue = plan.next_runs()
    while queue:
        spec = queue.pop(0)
        ran[spec.record.key].append(spec.level_g)
        assert len(ran[spec.record.key]) <= 10 * definition.MAX_RUNS_PER_RECORD
        row = {"record_key": spec.record.key, "im_g": spec.level_g, "status": "ok",
               "exceeded": int(exceeds(spec.record.key, spec.level_g))}
        rows[run_key(spec.record.key, spec.level_g)] = row
        plan.record(spec, row)
        queue += plan.next_runs()
    assert plan.done
    return ran


def test_a_resolution_below_the_float_spacing_stops_the_plan_in_one_line() -> None:
    """Before the bound, the bisection reached adjacent floats and replayed the same
    journalled midpoint for ever; the plan now refuses the repeat (check_hunt refuses
    such a resolution up front, this is the plan's own guarantee)."""
    campaign = _campaign(IDA)
    tiny = dataclasses.replace(campaign, hunt=dataclasses.replace(campaign.hunt,
                                                                   resolution=1e-300))
    with pytest.raises(CraneError, match=r"asks again for .* which it has run"):
        _drive(tiny, lambda key, im: im >= 0.3)


@settings(derandomize=True, max_examples=60, deadline=None)
@given(start=st.floats(0.01, 2.0), step=st.floats(1e-3, 2.0), growth=st.floats(0.0, 1.0),
       resolution=st.floats(1e-5, 0.5), maximum=st.floats(0.5, 20.0),
       capacity=st.floats(1e-3, 25.0), monotone=st.booleans())
def test_every_hunt_and_fill_finishes_within_its_bound(
    start: float, step: float, growth: float, resolution: float, maximum: float,
    capacity: float, monotone: bool
) -> None:
    """Any settings check_hunt accepts, any response (a capacity, or verdicts that come and
    go with the intensity): each record runs distinct intensities, at most
    ida_runs_bound of them, and its capacity is bracketed to the resolution."""
    hunt = huntfill.HuntParams(start, step, growth, resolution, maximum)
    try:
        definition.check_hunt(hunt)
    except CraneError:
        return
    campaign = dataclasses.replace(_campaign(IDA), hunt=hunt)

    def exceeds(key: str, im: float) -> bool:
        if monotone:
            return im >= capacity * (1 + 0.5 * int(key.split(":")[1]))
        return math.sin(im * 97.0 / capacity) > 0.3  # resurrection: on and off

    ran = _drive(campaign, exceeds)
    bound = definition.ida_runs_bound(hunt)
    for levels in ran.values():
        assert len(set(levels)) == len(levels) <= bound
    plan = make_plan(campaign, {run_key(k, x): {"status": "ok", "exceeded":
                                                int(exceeds(k, x))}
                                for k, levels in ran.items() for x in levels})
    for hunt_fill in plan.hunts.values():
        assert hunt_fill.censored or hunt_fill.hi - hunt_fill.lo <= resolution


def test_a_campaign_in_use_is_refused_in_one_line(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "busy"
    with outdir.locked(out):
        assert (out / outdir.LOCK).read_text().strip() == str(os.getpid())
        line = _one_line_error(capsys, [*STRIPES, "--workers", "1", "--out", str(out)])
        assert line.endswith(f"{out} is in use by another crane-mj campaign (pid {os.getpid()})")
        assert sorted(p.name for p in out.iterdir()) == [outdir.LOCK]
    assert not out.exists()  # the lock made it, nothing was written in it: removed


@pytest.mark.slow
def test_a_second_process_is_refused_while_the_first_holds_the_directory(
    tmp_path: Path
) -> None:
    """A real second process: the first holds the lock (and is then killed, which frees it)."""
    out = tmp_path / "shared"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from crane_mj.campaign.outdir import locked\n"
         f"with locked(Path({str(out)!r})):\n    print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        cmd = [sys.executable, "-m", "crane_mj.cli", "campaign", "--suite", "synthetic:1",
               "--im", "pga", "--limit-state", "slack", "--method", "stripes", "--levels",
               "0.2", "--duration", "0.5", "--workers", "1", "--out", str(out)]
        second = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        assert second.stderr.strip().splitlines() == [
            f"crane-mj: error: {out} is in use by another crane-mj campaign (pid {holder.pid})"]
    finally:
        holder.kill()
        holder.wait()
    third = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert third.returncode == 0, third.stderr
    assert len(_journal_keys(out)) == 1 and not (out / outdir.LOCK).exists()


def test_a_campaign_failing_before_its_first_row_leaves_nothing(
    fake: FakeShake, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
    capsys: pytest.CaptureFixture[str]
) -> None:
    """The manifest is written with the first row: a first run that raises (not a failed
    shake, which is a row) leaves no manifest, in a new directory or in an existing one."""
    def broken(rig: object, base: excitation.BaseMotion) -> dict[str, object]:
        raise CraneError("cannot summarise")

    monkeypatch.setattr(response, "summary", broken)
    new = tmp_path / "a" / "new"
    line = _one_line_error(capsys, [*FAKE_STRIPES, "--out", str(new)])
    assert re.search(r"error: synthetic:[01] at pga 0\.[246] g: cannot summarise$", line), line
    assert not (tmp_path / "a").exists()
    existing = tmp_path / "existing"
    existing.mkdir()
    _one_line_error(capsys, [*FAKE_STRIPES, "--out", str(existing)])
    assert list(existing.iterdir()) == []


def test_a_manifest_without_journal_is_a_campaign_with_nothing_done(
    fake: FakeShake, tmp_path: Path
) -> None:
    """A kill between the manifest and the first row: the directory resumes from scratch."""
    assert _run(FAKE_STRIPES, tmp_path / "whole") == 0
    part = tmp_path / "part"
    part.mkdir()
    (part / MANIFEST).write_bytes((tmp_path / "whole" / MANIFEST).read_bytes())
    fake.calls.clear()
    assert _run(FAKE_STRIPES, part) == 0
    assert len(fake.calls) == 6
    whole = (tmp_path / "whole" / FRAGILITY_JSON).read_bytes()
    assert (part / FRAGILITY_JSON).read_bytes() == whole


def test_a_campaign_whose_every_run_fails_exits_3(
    fake: FakeShake, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fake.fail_all = True
    assert _run(FAKE_STRIPES, tmp_path) == 3
    captured = capsys.readouterr()
    assert "(stripes, 6 runs, 6 failed" in captured.out and "no lognormal fit" in captured.out
    assert captured.err.strip().splitlines()[-1] == (
        f"crane-mj: error: every run of the campaign failed (6 runs); their errors are in "
        f"{tmp_path / RESULTS}")
    assert [r["status"] for r in _rows(tmp_path / RESULTS)] == ["failed"] * 6
    fake.calls.clear()
    assert _run(FAKE_STRIPES, tmp_path) == 3 and fake.calls == []  # the same on a resume


def test_a_record_without_intensity_is_refused_before_any_run(
    fake: FakeShake, monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
    capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(runner, "intensity_g", lambda base, im, rig: 0.0)
    line = _one_line_error(capsys, [*FAKE_STRIPES, "--out", str(tmp_path / "x")])
    assert "synthetic:0 (kanai-tajimi seed 0): its pga is 0 g, so it cannot be scaled" in line
    assert fake.calls == [] and not (tmp_path / "x").exists()


def test_an_empty_out_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    line = _one_line_error(capsys, [*STRIPES, "--out", ""])
    assert line == "crane-mj: error: argument --out: must name a directory, got ''"
    assert list(tmp_path.iterdir()) == []


def test_workers_zero_is_one_per_core() -> None:
    parser = argparse.ArgumentParser()
    campaign_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["campaign", *STRIPES, "--workers", "0", "--out", "x"])
    assert args.workers == 0 and executors.local_workers(0) == (os.cpu_count() or 1)
    assert executors.local_workers(3) == 3


@pytest.mark.parametrize(("damage", "message"), [
    (lambda raw: raw.replace(b",ok,", b",0k,", 1), "line 2: damaged (its CRC-32 does not match)"),
    (lambda raw: raw[:-30] + b"\xff\xfe" + raw[-28:], "line 7: damaged"),
    (lambda raw: raw + b"\xc3\x28 garbage\n", "line 8: damaged"),
    (lambda raw: b"record_key" + raw[10:].replace(b"\n", b"\r\n", 1), "line 1: not the header"),
])
def test_a_damaged_journal_is_refused_in_one_line_naming_the_line(
    fake: FakeShake, tmp_path: Path, capsys: pytest.CaptureFixture[str],
    damage: Callable[[bytes], bytes], message: str
) -> None:
    assert _run(FAKE_STRIPES, tmp_path) == 0
    capsys.readouterr()
    journal = tmp_path / JOURNAL
    journal.write_bytes(damage(journal.read_bytes()))
    before = journal.read_bytes()
    fake.calls.clear()
    line = _one_line_error(capsys, [*FAKE_STRIPES, "--out", str(tmp_path)])
    assert line.startswith(f"crane-mj: error: {journal}: {message}"), line
    assert journal.read_bytes() == before and fake.calls == []


def test_a_torn_last_line_of_any_bytes_is_dropped_and_run_again(
    fake: FakeShake, tmp_path: Path
) -> None:
    assert _run(FAKE_STRIPES, tmp_path) == 0
    journal = tmp_path / JOURNAL
    whole = journal.read_bytes()
    results = (tmp_path / FRAGILITY_JSON).read_bytes()
    cut = whole.rstrip(b"\n").rfind(b"\n") + 1
    journal.write_bytes(whole[:cut + 40] + b"\xff\x00\xfe")  # the last row torn mid-way
    fake.calls.clear()
    assert _run(FAKE_STRIPES, tmp_path) == 0
    assert len(fake.calls) == 1 and journal.read_bytes() == whole
    assert (tmp_path / FRAGILITY_JSON).read_bytes() == results
