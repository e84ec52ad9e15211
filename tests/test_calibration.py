"""crane-mj calibrate: the measured file's checks, the fit's statistics, recovery on the replica."""

from __future__ import annotations

import contextlib
import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crane_mj import cli
from crane_mj.common.errors import CraneError
from crane_mj.paper import calibration, measured, surrogate, table
from crane_mj.rig import identify, rigfile
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER

BRIDGE, TROLLEY, WEIGHT, BOUNCE = P.CRITERIA


def _main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _errors(path: Path) -> list[str]:
    with pytest.raises(CraneError) as info:
        measured.load(path)
    return str(info.value).split("\n")


def _calibrate(tmp_path: Path, meas: Path, free: str) -> tuple[Path, dict, str]:
    """Run ``calibrate`` on 2 workers: the fitted rig file, the JSON report, the output."""
    out, doc = tmp_path / "fit.toml", tmp_path / "fit.json"
    code, text, err = _main(["calibrate", "--measured", str(meas), "--free", free,
                             "--workers", "2", "--out", str(out), "--json", str(doc)])
    assert code == 0, err
    return out, json.loads(doc.read_text()), text


def _measured_file(path: Path, values: dict[str, float], sigma: dict[str, float] | None = None
                   ) -> Path:
    lines = [f"{k} = {float(v)!r}" for k, v in values.items()]
    if sigma:
        lines += ["[uncertainty]", *(f"{k} = {float(v)!r}" for k, v in sigma.items())]
    return _write(path, "\n".join(lines) + "\n")


# -- the measured file ------------------------------------------------------------------


def test_published_file_loads(tmp_path: Path) -> None:
    m = measured.load(_measured_file(tmp_path / "m.toml", P.PUBLISHED_EXPERIMENT))
    assert m.criteria == P.PUBLISHED_EXPERIMENT and not m.uncertainty and m.history is None
    assert m.sigma(BRIDGE) == 86.3 and not m.stated  # relative residuals


def test_history_read_from_a_drop_csv(tmp_path: Path) -> None:
    """The replica's own CSV (many columns) serves; bridge_mm becomes metres."""
    _write(tmp_path / "mid.csv", "time_s,bridge_mm,trolley_mm\n0,-69.3,1\n0.0002,-69.2,1\n")
    m = measured.load(_write(tmp_path / "m.toml",
                             'history = "mid.csv"\nhistory_uncertainty_mm = 0.5\n'))
    assert m.history is not None and m.history.stated and m.stated
    assert np.allclose(m.history.time_s, [0.0, 2e-4])
    assert np.allclose(m.history.bridge_m, [-0.0693, -0.0692])
    assert m.history.uncertainty_m == pytest.approx(5e-4)


@pytest.mark.parametrize("text,needles", [
    ("bridge_amplitude_mm = 80\n", ["line 1", "unknown key", "did you mean", "allowed:"]),
    ('bounce_duration_s = "0.06"\n', ["line 1", "expected a number >= 0 in s", "string"]),
    (f"{BOUNCE} = 0.06\n[uncertainty]\n{BOUNCE} = -0.001\n",
     ["line 3", "uncertainty.bounce_duration_s", "must be a positive number"]),
    ('history = "missing.csv"\n', ["line 1", "missing.csv", "no such history file"]),
    ("# nothing measured\n", ["no measurements", "give at least one of", "history"]),
    (f"{BRIDGE} = 0\n", ["= 0", "relative residual", "uncertainty.bridge_displacement"]),
    (f"{BRIDGE} = nan\n", ["must be a number >= 0"]),
    (f"{BRIDGE} = 80\n[uncertainty]\n{TROLLEY} = 1\n", ["is not measured in this file"]),
    ("history_uncertainty_mm = 1\n", ["without history"]),
    (f"{BRIDGE} = [1, 2]\n", ["got an array"]),
    (f"{BRIDGE} = \n", ["not valid TOML", "line 1"]),
])
def test_each_problem_one_line(tmp_path: Path, text: str, needles: list[str]) -> None:
    path = _write(tmp_path / "m.toml", text)
    lines = _errors(path)
    assert len(lines) == 1 and lines[0].startswith(str(path)), lines
    for needle in needles:
        assert needle in lines[0], (needle, lines)


def test_every_problem_reported_at_once(tmp_path: Path) -> None:
    path = _write(tmp_path / "m.toml", f'{BRIDGE} = "x"\nbogus = 1\n{BOUNCE} = -1\n'
                  f'history = "none.csv"\n[uncertainty]\n{BRIDGE} = 0\n')
    lines = _errors(path)
    assert len(lines) == 5 and all(line.startswith(f"{path}, line ") for line in lines), lines
    assert [line.split(":")[0].rsplit(" ", 1)[1] for line in lines] == ["1", "2", "3", "6", "4"]


@pytest.mark.parametrize("csv_text,needle", [
    ("t,x\n0,1\n", "no column time_s or bridge_mm"),
    ("time_s,bridge_mm\n0,1\n0.1,abc\n", "line 3: expected finite numbers"),
    ("time_s,bridge_mm\n0,1\n0,2\n", "line 3: time_s must increase"),
    ("time_s,bridge_mm\n", "no samples"),
    ("", "empty"),
])
def test_bad_history(tmp_path: Path, csv_text: str, needle: str) -> None:
    _write(tmp_path / "h.csv", csv_text)
    lines = _errors(_write(tmp_path / "m.toml", 'history = "h.csv"\n'))
    assert len(lines) == 1 and needle in lines[0] and "line 1: history = 'h.csv'" in lines[0]


FRAGMENTS = [f"{k} = {v}" for k in (*P.CRITERIA, "bogus", "history_uncertainty_mm")
             for v in ("1", "0", "-2.5", "nan", "inf", '"x"', "true", "[1]", "{a = 1}",
                       "1979-05-27")] + [
    "[uncertainty]", "[uncertainty.x]", "[bogus]", "uncertainty = 3", 'history = "h.csv"',
    'history = "bad.csv"', 'history = "gone.csv"', 'history = "."', "history = 1",
    "= 1", "[[x]]", "\x00", "\ufeff", "key = 'unterminated"]


@settings(derandomize=True, deadline=None, max_examples=300,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(FRAGMENTS), max_size=8), st.text(max_size=20))
def test_fuzz_parser_raises_only_crane_errors(lines: list[str], junk: str) -> None:
    with tempfile.TemporaryDirectory() as name:
        work = Path(name)
        _write(work / "h.csv", "time_s,bridge_mm\n0,-69.3\n0.1,-60\n")
        _write(work / "bad.csv", "time_s,bridge_mm\n0,x\n")
        path = _write(work / "m.toml", "\n".join([*lines, junk]))
        try:
            m = measured.load(path)
        except CraneError as exc:
            assert all(line.startswith(str(path)) for line in str(exc).split("\n")), str(exc)
            return
        assert m.criteria or m.history is not None
        assert all(math.isfinite(v) and v >= 0.0 for v in m.criteria.values())
        assert all(s > 0.0 for s in m.uncertainty.values())


# -- the options ------------------------------------------------------------------------


@pytest.mark.parametrize("free,needle", [
    ("EI_N_m2,bogus", "--free bogus: unknown parameter; allowed: span_m"),
    ("segments", "an integer cannot be fitted"),
    ("EI_N_m2,,damping_kg_s", "an empty name"),
    ("damping_kg_s,damping_kg_s", "named twice"),
    ("EI_N_m2,held_bridge_deflection_m", "free one"),
])
def test_bad_free_names(free: str, needle: str) -> None:
    with pytest.raises(CraneError, match=needle):
        calibration.free_names(free)


def test_zero_start_refused(tmp_path: Path) -> None:
    meas = _measured_file(tmp_path / "m.toml", P.PUBLISHED_EXPERIMENT)
    rig = _write(tmp_path / "rig.toml", "damping_kg_s = 0.0\n")
    code, _, err = _main(["calibrate", "--measured", str(meas), "--rig", str(rig),
                          "--out", str(tmp_path / "o.toml")])
    assert code == 2 and err.count("\n") == 1
    assert "damping_kg_s: its start value is 0.0" in err and "positive start in --rig" in err
    assert not (tmp_path / "o.toml").exists()


def test_bounds_within_the_range() -> None:
    """1/5..5 of the start, cut by the parameter's range (restitution: 0.05..0.95)."""
    names = ("damping_kg_s", "weight_impact_restitution")
    p0 = calibration.start_values(PAPER, names)
    low, high = surrogate.bounds(names, p0)
    assert np.allclose(low, np.log([0.2, 0.2])) and high[0] == pytest.approx(math.log(5.0))
    assert p0[1] * math.exp(high[1]) == pytest.approx(0.95)
    ei = calibration.start_values(PAPER, ("EI_N_m2",))[0]
    assert ei == identify.identified(PAPER).EI_N_m2  # EI starts at the identified value


# -- the fit's statistics on a model of known form (no simulation) ----------------------


EXPONENTS = {"EI_N_m2": np.array([-1.0, 1.2, 0.0, -0.4]),
             "damping_kg_s": np.array([-0.05, 0.3, 0.1, -0.2]),
             "bridge_mass_kg": np.array([0.07, -0.14, 0.0, 0.04])}
SCALE = np.array([80.0, 20.0, 17.0, 0.15])


def _power_law(job: tuple) -> np.ndarray:
    """A stand-in for the runs: criteria as power laws of the free parameters.

    The replica is the reference times 1.1 (except the bounce, 0.9): the
    correction is exact everywhere, so one outer fit finds the optimum.
    """
    source, _, rig, keys, _ = job
    ei = rig.EI_N_m2 or identify.identified(rig).EI_N_m2
    ratios = {"EI_N_m2": ei / identify.identified(PAPER).EI_N_m2,
              "damping_kg_s": rig.damping_kg_s / PAPER.damping_kg_s,
              "bridge_mass_kg": rig.bridge_mass_kg / PAPER.bridge_mass_kg}
    out = SCALE * np.prod([r ** EXPONENTS[k] for k, r in ratios.items()], axis=0)
    if source == "replica":
        out = out * np.array([1.1, 1.1, 1.1, 0.9])
    return np.array([out[P.CRITERIA.index(k)] for k in keys])


def _truth(ei: float, mu: float) -> dict[str, float]:
    out = SCALE * ei ** EXPONENTS["EI_N_m2"] * mu ** EXPONENTS["damping_kg_s"]
    return dict(zip(P.CRITERIA, out * np.array([1.1, 1.1, 1.1, 0.9]), strict=True))


def test_power_law_recovered_with_first_order_errors(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """Exact data: the fit is the truth; with stated sigmas the errors are (J^T J)^-1's."""
    monkeypatch.setattr(surrogate, "run_job", _power_law)
    truth = _truth(1.08, 1.3)
    sigma = {k: 0.01 * v for k, v in truth.items()}
    m = measured.load(_measured_file(tmp_path / "m.toml", truth, sigma))
    cal = calibration.calibrate(m, PAPER, ("EI_N_m2", "damping_kg_s"), workers=1)
    ei0 = identify.identified(PAPER).EI_N_m2
    assert cal.values["EI_N_m2"]["fitted"] == pytest.approx(1.08 * ei0, rel=1e-5)
    assert cal.values["damping_kg_s"]["fitted"] == pytest.approx(6.5, rel=1e-5)
    assert cal.converged and len(cal.iterations) == 2  # the second fit does not move
    # the forward-difference Jacobian of relative residuals 1 % of exp(B x) at the truth
    B = np.column_stack([EXPONENTS["EI_N_m2"], EXPONENTS["damping_kg_s"]])
    J = np.expm1(surrogate.STEP * B) / surrogate.STEP / 0.01
    cov = np.linalg.inv(J.T @ J)
    se = np.sqrt(np.diag(cov)) * np.array([1.08 * ei0, 6.5])
    assert [cal.values[k]["std_error"] for k in ("EI_N_m2", "damping_kg_s")] == pytest.approx(
        se, rel=0.01)
    assert cal.correlations[0, 1] == pytest.approx(cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1]),
                                                   rel=0.01)
    assert cal.covariance == "from the stated uncertainties"


def test_relative_residuals_scaled_and_m_equal_n(tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    """Without uncertainties the covariance is scaled by SSR/(m - n); m = n: not estimable."""
    monkeypatch.setattr(surrogate, "run_job", _power_law)
    values = {k: v * f for (k, v), f in zip(_truth(1.05, 1.1).items(), (1.02, 0.99, 1.0, 1.01),
                                            strict=True)}
    cal = calibration.calibrate(measured.load(_measured_file(tmp_path / "m.toml", values)),
                                PAPER, ("EI_N_m2", "damping_kg_s"), workers=1)
    ssr = cal.residuals["replica_ssr"]
    assert ssr > 0 and f"s^2 = SSR/(m - n) = {ssr / 2:.4g}" in cal.covariance
    two = {k: values[k] for k in (BRIDGE, TROLLEY)}
    cal = calibration.calibrate(measured.load(_measured_file(tmp_path / "m2.toml", two)),
                                PAPER, ("EI_N_m2", "damping_kg_s"), workers=1)
    assert "not estimable" in cal.covariance
    assert all(v["std_error"] is None for v in cal.values.values())


def test_product_of_parameters_poorly_separable(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """Two parameters that act only as their product: a singular J^T J, poorly separable.

    The pseudo-inverse keeps the determined direction (the product), along
    which the two move together: correlation +1.
    """
    def product(job: tuple) -> np.ndarray:
        rig = job[2]
        both = (rig.EI_N_m2 or identify.identified(rig).EI_N_m2) * rig.bridge_mass_kg
        base = identify.identified(PAPER).EI_N_m2 * PAPER.bridge_mass_kg
        return SCALE[:len(job[3])] * (both / base) ** EXPONENTS["EI_N_m2"][:len(job[3])]

    monkeypatch.setattr(surrogate, "run_job", product)
    m = measured.load(_measured_file(tmp_path / "m.toml",
                                     dict(zip(P.CRITERIA, SCALE * 1.03, strict=True))))
    cal = calibration.calibrate(m, PAPER, ("EI_N_m2", "bridge_mass_kg"), workers=1)
    assert "pseudo-inverse" in cal.covariance
    assert cal.poorly_separable and cal.poorly_separable[0][2] == pytest.approx(1.0, abs=1e-6)


def test_history_alone_fits(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A midspan history alone determines EI: a cosine whose frequency goes as sqrt(EI).

    EI 2 % off drifts the phase a fifth of a cycle over the 3 s: within the
    basin of this local method (10 % off would be 0.9 cycles, another minimum).
    The replica's history is the reference's plus 1 mm: the additive correction
    is exact.
    """
    ei0 = identify.identified(PAPER).EI_N_m2

    def midspan(job: tuple) -> np.ndarray:
        source, _, rig, keys, times = job
        f = 6.0 * math.sqrt((rig.EI_N_m2 or ei0) / ei0)
        return np.array([*SCALE[:len(keys)], *(0.07 * np.cos(2 * math.pi * f * times)
                                               + (1e-3 if source == "replica" else 0.0))])

    monkeypatch.setattr(surrogate, "run_job", midspan)
    t = np.arange(0.0, 3.5, 0.01)  # the samples after 3 s are not used
    x = 0.07 * np.cos(2 * math.pi * 6.0 * math.sqrt(1.02) * t) + 1e-3
    _write(tmp_path / "h.csv", "time_s,bridge_mm\n" + "".join(
        f"{a:.9g},{b * 1e3:.9g}\n" for a, b in zip(t, x, strict=True)))
    m = measured.load(_write(tmp_path / "m.toml", 'history = "h.csv"\n'
                             "history_uncertainty_mm = 0.5\n"))
    cal = calibration.calibrate(m, PAPER, ("EI_N_m2",), workers=1)
    assert cal.values["EI_N_m2"]["fitted"] == pytest.approx(1.02 * ei0, rel=1e-4)
    assert cal.residuals["history"]["samples"] == 301
    assert cal.residuals["history"]["replica_rms_mm"] < 0.05  # a tenth of sigma


# -- on the replica (slow) --------------------------------------------------------------


def _replica_criteria(rig: object) -> dict[str, float]:
    return table.run_job(("replica", "nonlinear", table.DURATION_S, rig)).criteria


@pytest.mark.slow
def test_recovers_known_parameters(tmp_path: Path) -> None:
    """The replica's own criteria at EI x 1.08 and mu x 1.3 give those back.

    Uncertainties 0.5 % of each amplitude and 0.2 ms (one sample) for the
    bounce. Tolerance 1 % on each parameter: the bounce is quantised to 0.2 ms
    and one sample is 0.3 % of EI or 0.5 % of mu (the replica's bounce moves
    67 ms and 40 ms per unit of ln EI and ln mu, docs/calibration.md), so the
    fit settles within a sample or two of the truth and its last outer fit
    still moves by a few tenths of a percent.
    """
    ei = identify.identified(PAPER).EI_N_m2
    truth = PAPER.replace(EI_N_m2=1.08 * ei, damping_kg_s=1.3 * PAPER.damping_kg_s)
    values = _replica_criteria(truth)
    sigma = {k: 2e-4 if k == BOUNCE else 0.005 * v for k, v in values.items()}
    meas = _measured_file(tmp_path / "m.toml", values, sigma)
    out, report, text = _calibrate(tmp_path, meas, "EI_N_m2,damping_kg_s")
    for key, want in (("EI_N_m2", 1.08 * ei), ("damping_kg_s", 6.5)):
        got = report["parameters"][key]
        assert abs(got["fitted"] - want) < 3 * got["std_error"], (key, got, want)
        assert got["fitted"] == pytest.approx(want, rel=0.01), (key, got)
    for row in report["residuals"]["criteria"].values():
        assert abs(row["residual_sigmas"]) < 2.0, row
    fitted = rigfile.load(out).params
    assert fitted.EI_N_m2 == report["fitted"]["EI_N_m2"] and fitted.held_bridge_deflection_m is None
    head = out.read_text().splitlines()
    assert "NOT the paper's rig" in head[0] and str(meas) in head[2]
    assert "Free: EI_N_m2, damping_kg_s" in out.read_text()
    assert "EI_N_m2" in text and "correlations" in text


@pytest.mark.slow
def test_geometry_not_identifiable(tmp_path: Path) -> None:
    """The section's width changes no criterion: reported, held at its start, alone refused.

    The measurements are a drop's own: its criteria (--json) and its midspan
    history (--csv, read as written), so the paper's rig is their exact fit.
    """
    drop = tmp_path / "drop.json"
    code, _, err = _main(["drop", "--duration", "3", "--csv", str(tmp_path / "drop.csv"),
                          "--json", str(drop), "--rrd", str(tmp_path / "drop.rrd")])
    assert code == 0, err
    meas = _measured_file(tmp_path / "m.toml", json.loads(drop.read_text())["metrics"])
    meas.write_text(meas.read_text() + 'history = "drop.csv"\n')
    out, report, text = _calibrate(tmp_path, meas, "EI_N_m2,section_width_m")
    assert list(report["non_identifiable"]) == ["section_width_m"]
    assert "not identifiable by these measurements: section_width_m" in text
    assert rigfile.load(out).params.section_width_m == PAPER.section_width_m
    assert report["parameters"]["EI_N_m2"]["fitted"] == pytest.approx(
        identify.identified(PAPER).EI_N_m2, rel=1e-6)
    history = report["residuals"]["history"]
    assert history["samples"] == 15001 and history["replica_max_mm"] < 1e-4
    alone = tmp_path / "alone.toml"
    code, _, err = _main(["calibrate", "--measured", str(meas), "--free", "section_width_m",
                          "--workers", "2", "--out", str(alone)])
    assert code == 2 and err.count("\n") == 1 and "no free parameter is identifiable" in err
    assert not alone.exists()
