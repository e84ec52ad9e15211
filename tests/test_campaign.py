"""``crane-mj campaign``: small campaigns of short synthetic motions (2 s), their
rows against the shake's own functions, determinism across worker counts and a
Dask cluster, resume after a kill, and one-line errors for bad input."""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crane_mj import cli
from crane_mj.campaign.definition import model_digest
from crane_mj.campaign.journal import run_key
from crane_mj.campaign.outdir import FRAGILITY_JSON, FRAGILITY_PNG, JOURNAL, MANIFEST, RESULTS
from crane_mj.campaign.runner import COLUMNS, PEAK_KEYS, first_period_s, intensity_g
from crane_mj.cli import campaign as campaign_cli
from crane_mj.rig.compiled import make_rig
from crane_mj.seismic import excitation, response, sources, spectra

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
        assert float(r["im_applied_g"]) == pytest.approx(float(r["im_g"]), rel=1e-12)
        assert int(r["exceeded"]) == (float(r["peak_strain_ue"]) >= 800.0)
    doc = json.loads((out / FRAGILITY_JSON).read_text())
    counts = [s["exceeded"] for s in doc["stripes"]]
    assert counts == [sum(int(r["exceeded"]) for r in rows if float(r["im_g"]) == x)
                      for x in (0.3, 0.6, 0.9)]
    assert (out / FRAGILITY_PNG).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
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
    for key in PEAK_KEYS:
        expected = doc[key]
        assert (row[key] == "" if expected is None else float(row[key]) == expected), key
    psa = spectra.response_spectrum(base.vertical_m_s2, dt, np.array([first_period_s()]), 0.05)
    assert intensity_g(base, "sa-t1") == pytest.approx(psa[0] / 9.80665, rel=1e-12)


@pytest.mark.slow
def test_same_results_with_one_worker(stripes_two_workers: Path, tmp_path: Path) -> None:
    assert _run(STRIPES, tmp_path, "--workers", "1") == 0
    assert _physics(tmp_path / RESULTS) == _physics(stripes_two_workers / RESULTS)
    assert (tmp_path / FRAGILITY_JSON).read_bytes() == \
        (stripes_two_workers / FRAGILITY_JSON).read_bytes()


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
    assert (out / FRAGILITY_JSON).read_bytes() == \
        (ida_reference / FRAGILITY_JSON).read_bytes()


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
    (("--levels", "0.3", "0.3", "0.9"), "strictly increasing"),
    (("--levels", "0.9", "0.3"), "strictly increasing"),
    (("--method", "cloud"), ("invalid choice", "'cloud'", "ida", "stripes")),
    (("--levels", "0.3,0.3", "0.9"), "strictly increasing"),
    (("--levels", "0.3,,0.9"), "empty item"),
    (("--workers", "0"), "must be >= 1"),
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
