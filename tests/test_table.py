"""The paper's Table: regression of every variant on both solvers against the
published values, replica-reference agreement, ``crane-mj table`` and the drop's
metrics.

Regression: the measured deviation from the experiment of each (solver,
variant, criterion) is written below (docs/identification.md, "The table");
the tolerance is 1 percentage point (bounce duration: 1.5 points, a few
samples at 5 kHz of a 0.06 s reference). A change of the physics moves them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from crane_mj import cli
from crane_mj.paper import criteria, table
from crane_mj.rig import params as P
from crane_mj.rig import variants
from crane_mj.rig.rigparams import PAPER

pytestmark = pytest.mark.slow  # every test reads the whole table (about 10 s to build)

# deviation from the experiment [%], measured: bridge, trolley, weight, bounce
MEASURED_DEVIATION_PERCENT = {
    ("replica", "nonlinear"): (-10.8, -3.7, -6.7, 194.0),
    ("reference", "nonlinear"): (-7.6, 21.6, -6.8, 156.3),
    ("replica", "linear-geometry"): (9.2, 14.3, -4.1, 96.3),
    ("reference", "linear-geometry"): (10.0, 15.3, -3.1, 95.0),
    ("replica", "linear-stiffness"): (-16.7, -10.5, -42.2, 55.7),
    ("reference", "linear-stiffness"): (-14.2, -6.7, -42.3, 30.0),
    ("replica", "linear"): (-13.1, -31.3, -14.3, 41.7),
    ("reference", "linear"): (-12.2, -30.4, -13.7, 35.3),
}
TOLERANCE_POINTS = (1.0, 1.0, 1.0, 1.5)


@pytest.fixture(scope="module")
def the_table() -> table.Table:
    return table.build(workers=2)


@pytest.mark.parametrize("key", list(MEASURED_DEVIATION_PERCENT), ids=lambda k: "-".join(k))
def test_regression_against_published(the_table: table.Table, key: tuple[str, str]) -> None:
    record = the_table.get(*key)
    for name, measured, tol in zip(P.CRITERIA, MEASURED_DEVIATION_PERCENT[key],
                                   TOLERANCE_POINTS, strict=True):
        deviation = table.deviation_percent(record.criteria[name], P.PUBLISHED_EXPERIMENT[name])
        assert deviation == pytest.approx(measured, abs=tol), name


@pytest.mark.parametrize("variant", ["linear", "linear-geometry"])
def test_bilateral_variants_agree_across_solvers(the_table: table.Table, variant: str) -> None:
    """With the trolley held to the bridge the replica (distributed bridge) and
    the lumped reference agree: every criterion within 5 % (measured: 4.7 % on
    the linear model's bounce, i.e. contact-tension duration; the rest under
    2 %) and the midspan history within 1.5 % RMS of its range (0.7, 0.8 %)."""
    cv = the_table.cross_validation(variant)
    for name in P.CRITERIA:
        assert abs(cv[f"{name}_relative_difference"]) < 0.055, name
    assert cv["midspan_rms_fraction_first_s"] < 0.015


@pytest.mark.parametrize("variant,rms", [("nonlinear", 0.046), ("linear-stiffness", 0.021)])
def test_one_sided_variants_part_from_the_arctan_reference(the_table: table.Table, variant: str,
                                                           rms: float) -> None:
    """With a one-sided contact the replica and the paper's reference part after
    the first landing: midspan RMS difference over the first second 4.6 % and
    2.1 % of its range; trolley acceleration -20.8 % and -4.1 %, bounce +14.7 %
    and +19.7 % (measured, kept visible)."""
    cv = the_table.cross_validation(variant)
    assert cv["midspan_rms_fraction_first_s"] == pytest.approx(rms, abs=0.005)


@pytest.mark.parametrize("variant", ["nonlinear", "linear-stiffness"])
def test_one_sided_variants_agree_with_the_sharp_switch(the_table: table.Table,
                                                        variant: str) -> None:
    """The measurement that explains the difference: the same lumped equations
    with sharp one-sided switches (the replica's contact and cord laws) agree
    with the replica on every criterion within 2 % (measured: 1.3 % at most) and
    on the midspan history within 1.5 % (0.7 %, 0.9 %). So the parting is the
    paper's arctan switch (its pull in separation, its half stiffness at first
    touch), not the distributed bridge and not the MuJoCo contact."""
    cv = the_table.cross_validation(variant, table.SHARP)
    for name in P.CRITERIA:
        assert abs(cv[f"{name}_relative_difference"]) < 0.02, name
    assert cv["midspan_rms_fraction_first_s"] < 0.015


def test_results_do_not_depend_on_the_process(the_table: table.Table) -> None:
    """A job run in this process equals the pool's record bit for bit."""
    here = table.run_job(("replica", "linear", the_table.duration_s, PAPER))
    pooled = the_table.get("replica", "linear")
    assert here.criteria == pooled.criteria
    assert np.array_equal(here.bridge_m, pooled.bridge_m)


def test_json_rows_and_plot(the_table: table.Table, tmp_path: Path) -> None:
    doc = the_table.document()
    assert len(doc["rows"]) == 2 * len(variants.VARIANTS)  # the sharp runs are no rows
    for row in doc["rows"]:
        assert set(row) == {"source", "variant", *P.CRITERIA}
        assert row["source"] in table.SOURCES and row["variant"] in variants.VARIANTS
    assert doc["published"]["experiment"] == P.PUBLISHED_EXPERIMENT
    json.dumps(doc)  # serialisable
    path = tmp_path / "table.png"
    table.plot(the_table, path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = table.format_table(the_table)
    for v in variants.VARIANTS:
        assert f"\n{v}\n" in text


def test_cli_bad_plot_suffix(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["table", "--plot", str(tmp_path / "t.xyz")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--plot writes a .png, .pdf or .svg file" in err[0]
    assert not list(tmp_path.iterdir())


def test_drop_json_metrics_match_the_channels(tmp_path: Path) -> None:
    """``crane-mj drop --variant NAME --json`` carries the four criteria, the
    same numbers as the criteria of its own CSV channels (5 kHz)."""
    out = {k: tmp_path / f"d.{k}" for k in ("json", "csv", "rrd")}
    argv = ["drop", "--variant", "linear-stiffness", "--duration", "3.0"]
    argv += [a for k, p in out.items() for a in (f"--{k}", str(p))]
    assert cli.main(argv) == 0
    doc = json.loads(out["json"].read_text())
    assert set(doc["metrics"]) == set(P.CRITERIA)
    data = np.genfromtxt(out["csv"], delimiter=",", names=True)
    again = criteria.criteria(data["time_s"], data["bridge_mm"] / 1e3, data["trolley_acc_m_s2"],
                             data["weight_acc_m_s2"], data["bounce"] > 0)
    for name in P.CRITERIA:
        assert doc["metrics"][name] == pytest.approx(again[name], rel=1e-6), name
