"""Rig parameter files: round trip, one error line per bad field, and no other exception."""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from crane_mj.common.errors import CraneError
from crane_mj.rig.rigfile import RigFile, load, to_toml
from crane_mj.rig.rigparams import PAPER, RigParams, specs

SETTINGS = settings(derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


def _write(tmp_path: Path, text: str, name: str = "rig.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _error_lines(path: Path) -> list[str]:
    with pytest.raises(CraneError) as info:
        load(path)
    lines = str(info.value).split("\n")
    assert all(line.startswith(str(path)) for line in lines), lines
    return lines


def _value(name: str) -> st.SearchStrategy:
    spec = specs()[name]
    if name == "segments":
        return st.integers(2, 200).map(lambda k: 2 * k + 1)
    return st.floats(spec.low, spec.high, exclude_min=spec.low_open,
                     allow_nan=False, allow_infinity=False)


@st.composite
def valid_rigs(draw: st.DrawFn) -> RigParams:
    names = [n for n in specs() if n not in ("held_bridge_deflection_m", "EI_N_m2")]
    values = {n: draw(_value(n)) for n in names}
    stiffness = draw(st.sampled_from(["held_bridge_deflection_m", "EI_N_m2"]))
    values[stiffness] = draw(_value(stiffness))
    rig = PAPER.replace(**values)
    assume(rig.weight_impact_duration_s >= 4 * rig.timestep_s)
    return rig


# -- round trip -----------------------------------------------------------------------


def test_paper_round_trips(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, to_toml()))
    assert isinstance(rig, RigFile)
    assert rig.params == PAPER
    assert rig.keys == frozenset(PAPER.as_dict())
    assert "EI_N_m2" not in rig.keys


def test_template_documents_every_field() -> None:
    text = to_toml()
    assert text.startswith("#")
    for name, spec in specs().items():
        assert re.search(rf"^# {re.escape(spec.unit)}, {spec.source}: .*; allowed .*\n"
                         rf"(#.*\n)?(# )?{name} = ", text, re.M), name
    assert "\n# EI_N_m2 = ...\n" in text
    assert "replaces held_bridge_deflection_m" in text


@settings(SETTINGS, max_examples=50)
@given(rig=valid_rigs())
def test_valid_rigs_round_trip_exactly(tmp_path: Path, rig: RigParams) -> None:
    loaded = load(_write(tmp_path, to_toml(rig))).params
    assert loaded == rig
    assert type(loaded.segments) is int


def test_ei_file_round_trips_with_deflection_commented_out(tmp_path: Path) -> None:
    rig = PAPER.replace(EI_N_m2=95.0)
    text = to_toml(rig)
    assert "\n# held_bridge_deflection_m = ...\n" in text
    assert load(_write(tmp_path, text)).params == rig


def test_empty_file_is_the_paper_rig(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, ""))
    assert rig.params == PAPER and rig.keys == frozenset()


def test_a_subset_keeps_the_paper_values(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, "# lab rig\nspan_m = 2\nsegments = 31\n"))
    assert rig.params == PAPER.replace(span_m=2.0, segments=31)
    assert type(rig.params.span_m) is float
    assert rig.keys == {"span_m", "segments"}


def test_ei_replaces_the_held_deflection(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, "EI_N_m2 = 95.0\n")).params
    assert rig.EI_N_m2 == 95.0 and rig.held_bridge_deflection_m is None
    rig = load(_write(tmp_path, "held_bridge_deflection_m = 0.05\n")).params
    assert rig.held_bridge_deflection_m == 0.05 and rig.EI_N_m2 is None


def test_bounds_are_inclusive_unless_open(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, "damping_kg_s = 0\nspan_m = 50.0\nsegments = 401\n")).params
    assert (rig.damping_kg_s, rig.span_m, rig.segments) == (0.0, 50.0, 401)
    [line] = _error_lines(_write(tmp_path, "bridge_mass_kg = 0.0\n"))
    assert "bridge_mass_kg = 0.0: out of range; allowed above 0 up to 1e+04 kg" in line


# -- one error line per bad field -----------------------------------------------------

ERRORS = [
    ("\n\nspan_mm = 1.6\n", "line 3: span_mm: unknown key; did you mean span_m (m)? "
     "(`crane-mj params --toml FILE` writes every key)"),
    ("zzz = 1.6\n", "line 1: zzz: unknown key; allowed: span_m, bridge_mass_kg, "),
    ("span_m = '1520 mm'\n", "line 1: span_m: expected a number in m, got the string '1520 mm'"),
    ("# a = 1\nspan_m = true\n", "line 2: span_m: expected a number in m, got the boolean true"),
    ("cord_a_N_m = [1.0]\n", "line 1: cord_a_N_m: expected a number in N/m, got an array"),
    ("cord_a_N_m = {x = 1}\n", "line 1: cord_a_N_m: expected a number in N/m, got a table"),
    ("floor_z_m = 1979-05-27\n", "line 1: floor_z_m: expected a number in m, got the date-time"),
    ("damping_kg_s = -1\n", "line 1: damping_kg_s = -1: out of range; allowed 0 to 1e+04 kg/s"),
    ("span_m = inf\n", "line 1: span_m = inf: not a finite number; allowed 0.2 to 50 m"),
    ("gravity_m_s2 = nan\n", "line 1: gravity_m_s2 = nan: not a finite number"),
    ("segments = 20\n", "line 1: segments = 20: must be an odd integer from 5 to 401"),
    ("segments = 21.0\n", "line 1: segments = 21.0: must be an odd integer from 5 to 401"),
    ("segments = 403\n", "line 1: segments = 403: must be an odd integer from 5 to 401"),
    ("segments = '21'\n", "line 1: segments: expected an odd integer from 5 to 401, "
     "got the string '21'"),
    ("weight_impact_duration_s = 1e-4\n", "line 1: weight_impact_duration_s = 0.0001: a strike "
     "must last at least 4 timesteps (4 x timestep_s = 0.0008 s)"),
    ("span_m = 1.6\ntimestep_s = 1e-3\n", "line 2: timestep_s = 0.001: a strike must last at "
     "least 4 timesteps (4 x timestep_s = 0.004 s); the paper's weight_impact_duration_s"),
    ("span_m = 1.6\n[rig]\nspan_m = 1.6\n", "line 2: rig: expected flat key = value lines"),
    ("span_m = 1.6\nspan_m = = 2\n", "line 2: not valid TOML: Invalid value (column 10)"),
    ("span_m = 1\nspan_m = 2\n", "line 2: not valid TOML: "),
]


@pytest.mark.parametrize(("text", "expected"), ERRORS)
def test_each_error_names_file_line_and_field(tmp_path: Path, text: str, expected: str) -> None:
    path = _write(tmp_path, text)
    [line] = _error_lines(path)
    assert line.startswith(f"{path}, {expected}"), line


def test_both_stiffness_keys_are_refused(tmp_path: Path) -> None:
    path = _write(tmp_path, "EI_N_m2 = 95.0\nheld_bridge_deflection_m = 0.05\n")
    assert _error_lines(path) == [
        f"{path}: give one of held_bridge_deflection_m and EI_N_m2, not both"]


def test_a_strike_of_exactly_four_steps_is_allowed(tmp_path: Path) -> None:
    rig = load(_write(tmp_path, "timestep_s = 2.5e-4\nweight_impact_duration_s = 1e-3\n"))
    assert rig.params.weight_impact_duration_s == 4 * rig.params.timestep_s


def test_several_bad_fields_give_one_line_each(tmp_path: Path) -> None:
    path = _write(tmp_path, "span_m = 1.6\nspan_mm = 1\ndamping_kg_s = -1\nsegments = 20\n"
                  "cord_a_N_m = 'x'\nwheel_radius_m = 0.01\ngravity_m_s2 = inf\n")
    lines = _error_lines(path)
    fields = [re.match(rf"{re.escape(str(path))}, line (\d+): (\w+)", s).groups() for s in lines]
    assert fields == [("2", "span_mm"), ("3", "damping_kg_s"), ("4", "segments"),
                      ("5", "cord_a_N_m"), ("7", "gravity_m_s2")]


def test_a_bad_duration_is_not_also_a_short_strike(tmp_path: Path) -> None:
    path = _write(tmp_path, "weight_impact_duration_s = -1.0\ntimestep_s = 1e-3\n")
    [line] = _error_lines(path)
    assert "weight_impact_duration_s = -1.0: out of range" in line


def test_end_of_document_syntax_error_names_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, 'span_m = "1.6')
    assert _error_lines(path) == [f"{path}: not valid TOML: Unterminated string "
                                  f"(at end of document)"]


def test_unreadable_files_name_the_file(tmp_path: Path) -> None:
    missing = tmp_path / "missing.toml"
    assert _error_lines(missing) == [f"{missing}: no such rig file"]
    assert _error_lines(tmp_path) == [f"{tmp_path}: is a directory, not a rig file"]
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"span_m = 1.6\n\xff\n")
    assert _error_lines(binary) == [f"{binary}: not UTF-8 text (byte 0xff at offset 13)"]


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbfspan_m = 1.6\n")
    assert load(path).params.span_m == 1.6


# -- fuzz: a file loads or raises CraneError, never anything else -----------------------

_LITERALS = ["1", "-1", "0", "21", "21.0", "1e-4", "nan", "-inf", "true", "'x'", '"1520 mm"',
             "[1, 2]", "{a = 1}", "1979-05-27T07:32:00Z", "07:32:00", "0x1f", "1_000.5", "=",
             "", '"""a\nb"""']
_KEYS = [*specs(), "span_mm", "rig", "a.b", "'span_m'", '"segments"', "[rig]", "[[x]]"]


@st.composite
def toml_like(draw: st.DrawFn) -> str:
    values = st.one_of(st.sampled_from(_LITERALS), st.floats().map(repr),
                       st.integers(-10**6, 10**6).map(str), st.text(max_size=8).map(
                           lambda t: json.dumps(t, ensure_ascii=False)))
    lines = draw(st.lists(st.tuples(st.sampled_from(_KEYS), values), max_size=12,
                          unique_by=lambda kv: kv[0]))
    return "\n".join(k if k.startswith("[") else f"{k} = {v}" for k, v in lines)


def _loads_or_crane_error(path: Path) -> None:
    try:
        rig = load(path)
    except CraneError as e:
        assert str(e) and all(line.startswith(str(path)) for line in str(e).split("\n"))
    else:
        assert isinstance(rig.params, RigParams)
        assert rig.keys <= {f.name for f in dataclasses.fields(RigParams)}


@settings(SETTINGS, max_examples=300)
@given(text=st.one_of(toml_like(), st.text(max_size=200)))
def test_fuzz_text(tmp_path: Path, text: str) -> None:
    _loads_or_crane_error(_write(tmp_path, text))


@settings(SETTINGS, max_examples=150)
@given(data=st.binary(max_size=200))
def test_fuzz_bytes(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "rig.toml"
    path.write_bytes(data)
    _loads_or_crane_error(path)
