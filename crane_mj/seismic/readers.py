"""Ground-motion record files: PEER NGA ``.AT2`` and two-column CSV, read and written.

:func:`read_at2`, :func:`read_csv`, :func:`load_record` (by suffix) return a
:class:`~crane_mj.seismic.motion.GroundMotion` in m/s^2; :func:`write_at2`
writes the AT2 format back (in g). Every reading problem raises a one-line
:class:`~crane_mj.seismic.motion.GroundMotionError` naming the file, the line,
the problem and what was expected. The formats: ``docs/ground-motions.md``.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np

from crane_mj.seismic.motion import STANDARD_GRAVITY_M_S2, GroundMotion, fail

CSV_TIME_NAMES = ("t", "time")
"""Accepted names of the CSV time column (case-insensitive); its unit must be s."""

CSV_ACC_NAMES = ("a", "acc", "accel", "acceleration")
"""Accepted names of the CSV acceleration column (case-insensitive)."""

_ACC_UNITS_M_S2: dict[str, float] = {
    "g": STANDARD_GRAVITY_M_S2,
    "m/s^2": 1.0,
    "cm/s^2": 0.01,
    "gal": 0.01,
}
"""Acceleration units of files, in canonical spelling, and their size [m/s^2]."""

_ACC_UNITS_EXPECTED = "G, m/s^2 or cm/s^2 (also written m_s2, cm/sec/sec, gal)"


def _acc_unit_factor(unit: str) -> float | None:
    """Size [m/s^2] of an acceleration unit as written in a file, None if unknown.

    Spellings are normalised: case, blanks, "sec" -> "s", "_" -> "/",
    "/s/s", "/s2", "/s**2" -> "/s^2"; so "G", "g", "CM/SEC/SEC", "cm/s2",
    "m_s2", "m/s^2" and "gal" are recognised.
    """
    s = "".join(unit.split()).lower().rstrip(".,;").replace("sec", "s").replace("_", "/")
    s = s.replace("**", "^").replace("/s/s", "/s^2")
    s = re.sub(r"/s2$", "/s^2", s)
    return _ACC_UNITS_M_S2.get(s)


_KEYWORD_NPTS = re.compile(r"\bNPTS\s*[=:]\s*([^\s,;]+)", re.IGNORECASE)
_KEYWORD_DT = re.compile(r"\bDT\s*[=:]\s*([^\s,;]+)", re.IGNORECASE)
_OLD_NPTS_DT = re.compile(r"^\s*([^\s,;]+)[\s,;]+([^\s,;]+)[\s,;]+NPTS\s*[,;]?\s*DT\b", re.I)
_UNITS = re.compile(r"\bUNITS\s*(?:OF|:|=)\s*(\S+)", re.IGNORECASE)

_AT2_HEADER_EXPECTED = "'NPTS= <count>, DT= <step> SEC' or '<count> <step> NPTS, DT'"


def _at2_header(path: str | os.PathLike[str], line: str) -> tuple[int, float]:
    """NPTS and DT [s] from the fourth header line of an AT2 file (line 4)."""
    npts_m, dt_m = _KEYWORD_NPTS.search(line), _KEYWORD_DT.search(line)
    if npts_m and dt_m:
        npts_text, dt_text = npts_m.group(1), dt_m.group(1)
    elif old := _OLD_NPTS_DT.match(line):
        npts_text, dt_text = old.group(1), old.group(2)
    else:
        fail(path, 4, f"malformed header, no NPTS and DT in {line.strip()!r}",
             _AT2_HEADER_EXPECTED)
    try:
        npts_float = float(npts_text)
        dt = float(dt_text)
    except ValueError:
        fail(path, 4, f"malformed header, NPTS {npts_text!r} or DT {dt_text!r} is not a number",
             _AT2_HEADER_EXPECTED)
    if not (npts_float.is_integer() and npts_float >= 2):
        fail(path, 4, f"NPTS {npts_text!r} is not a whole number >= 2", _AT2_HEADER_EXPECTED)
    if not (math.isfinite(dt) and dt > 0.0):
        fail(path, 4, f"non-positive DT {dt_text!r}", "a time step DT > 0 s")
    return int(npts_float), dt


def _parse_float(path: str | os.PathLike[str], lineno: int, token: str) -> float:
    """One finite number of a data line, or a :class:`GroundMotionError` at ``lineno``."""
    try:
        value = float(token)
    except ValueError:
        fail(path, lineno, f"non-numeric value {token!r}", "a number")
    if not math.isfinite(value):
        fail(path, lineno, f"non-finite value {token!r}", "a finite number")
    return value


def read_at2(path: str | os.PathLike[str]) -> GroundMotion:
    """Read a PEER NGA ``.AT2`` accelerogram (format: ``docs/ground-motions.md``).

    Four header lines (title; event; units, e.g. "... IN UNITS OF G"; NPTS and
    DT), then NPTS values. Units G, m/s^2 or cm/s^2, in any case.

    Returns:
        The record in m/s^2, named by the file stem, with header lines 2 and 4
        in its source.

    Raises:
        GroundMotionError: malformed or missing header line, unknown units, a
            non-numeric or non-finite value, DT <= 0, NPTS not matching the
            number of values; the message names the file and the line.
    """
    lines = Path(path).read_text(encoding="utf-8", errors="replace").splitlines()
    if len(lines) < 4:
        fail(path, len(lines) or None, f"malformed header, the file has only {len(lines)} lines",
             "4 header lines (title; event; units; NPTS and DT) then the values")
    unit_m = _UNITS.search(lines[2])
    if unit_m is None:
        fail(path, 3, f"no units stated in {lines[2].strip()!r}",
             f"'... IN UNITS OF <unit>' with unit {_ACC_UNITS_EXPECTED}")
    factor = _acc_unit_factor(unit_m.group(1))
    if factor is None:
        fail(path, 3, f"unknown units {unit_m.group(1)!r}", _ACC_UNITS_EXPECTED)
    npts, dt = _at2_header(path, lines[3])
    values = [
        _parse_float(path, lineno, token)
        for lineno, line in enumerate(lines[4:], start=5)
        for token in line.replace(",", " ").split()
    ]
    if len(values) != npts:
        fail(path, 4,
             f"NPTS={npts} in the header but {len(values)} values in lines 5-{len(lines)}",
             "NPTS equal to the number of values")
    return GroundMotion(
        Path(path).stem, dt, np.asarray(values) * factor,
        f"PEER AT2 {os.fspath(path)}: {lines[1].strip()} ({lines[3].strip()})",
    )


def write_at2(motion: GroundMotion, path: str | os.PathLike[str]) -> None:
    """Write a motion as a PEER NGA ``.AT2`` file, in units of g, 5 values a line.

    Values carry 17 significant digits and DT its shortest exact repr, so
    :func:`read_at2` gives the motion back to the rounding of the g <-> m/s^2
    conversion (a relative 1e-16).
    """
    values = motion.acc_m_s2 / STANDARD_GRAVITY_M_S2
    rows = [
        " ".join(f"{v: .16E}" for v in values[i : i + 5]) for i in range(0, values.size, 5)
    ]
    header = [
        f"{motion.name} (written by crane_mj)",
        " ".join(motion.source.split()),
        "ACCELERATION TIME SERIES IN UNITS OF G",
        f"NPTS= {values.size:7d}, DT= {motion.dt_s!r} SEC",
    ]
    Path(path).write_text("\n".join(header + rows) + "\n", encoding="utf-8")


_CSV_LABEL = re.compile(
    r"^\s*(?P<name>[A-Za-z]+)\s*(?:_(?P<u1>.+)|\[(?P<u2>[^\]]+)\]|\((?P<u3>[^)]+)\))\s*$"
)

_CSV_HEADER_EXPECTED = (
    "a header 'time_s,acc_g': a time column named t or time with unit s, and an "
    "acceleration column named a, acc, accel or acceleration with unit g, m_s2 or cm_s2, "
    "the unit after '_' or in [] or ()"
)


def _csv_label(label: str) -> tuple[str, str] | None:
    """(name, unit) of a CSV column label such as "acc_g", "a [m/s^2]", "t (s)"."""
    m = _CSV_LABEL.match(label)
    if m is None:
        return None
    unit = m.group("u1") or m.group("u2") or m.group("u3")
    return m.group("name").lower(), unit.strip()


def read_csv(path: str | os.PathLike[str]) -> GroundMotion:
    """Read an accelerogram from a two-column CSV file (format: ``docs/ground-motions.md``).

    A header such as ``time_s,acc_g`` (time in s; acceleration in g, m/s^2 or
    cm/s^2), then one sample a line at a uniform step (within dt/1000); blank
    and ``#`` lines are skipped. The first time is the record's start.

    Raises:
        GroundMotionError: bad header, a row without two fields, a non-numeric
            or non-finite value, fewer than 2 samples, non-increasing or
            non-uniform time; the message names the file and the line.
    """
    rows: list[tuple[int, list[str]]] = [
        (lineno, [field.strip() for field in line.split(",")])
        for lineno, line in enumerate(
            Path(path).read_text(encoding="utf-8", errors="replace").splitlines(), start=1
        )
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not rows:
        fail(path, None, "empty file", _CSV_HEADER_EXPECTED)
    header_line, header = rows[0]
    labels = [_csv_label(field) for field in header]
    if len(labels) != 2 or labels[0] is None or labels[1] is None:
        fail(path, header_line, f"bad header {','.join(header)!r}", _CSV_HEADER_EXPECTED)
    (t_name, t_unit), (a_name, a_unit) = labels
    t_unit_ok = t_unit.lower() in ("s", "sec")
    if t_name not in CSV_TIME_NAMES or a_name not in CSV_ACC_NAMES or not t_unit_ok:
        fail(path, header_line, f"bad header {','.join(header)!r}", _CSV_HEADER_EXPECTED)
    factor = _acc_unit_factor(a_unit)
    if factor is None:
        fail(path, header_line, f"unknown units {a_unit!r}", _ACC_UNITS_EXPECTED)
    data = rows[1:]
    if len(data) < 2:
        fail(path, header_line, f"only {len(data)} samples", "at least 2 samples after the header")
    for lineno, fields in data:
        if len(fields) != 2:
            fail(path, lineno, f"{len(fields)} fields", "2 fields: time, acceleration")
    t = np.array([_parse_float(path, lineno, fields[0]) for lineno, fields in data])
    acc = np.array([_parse_float(path, lineno, fields[1]) for lineno, fields in data])
    if np.any(np.diff(t) <= 0.0):
        i = int(np.argmax(np.diff(t) <= 0.0)) + 1
        fail(path, data[i][0], f"time {t[i]!r} s does not increase", "increasing times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    off = np.abs(t - (t[0] + np.arange(t.size) * dt)) > 1e-3 * dt
    if np.any(off):
        i = int(np.argmax(off))
        fail(path, data[i][0],
             f"non-uniform time step: t={t[i]!r} s, uniform mean step {dt:.6g} s gives "
             f"{t[0] + i * dt:.6g} s", "a uniform time step (resample before export)")
    return GroundMotion(Path(path).stem, dt, acc * factor, f"CSV {os.fspath(path)}")


_READERS: dict[str, Callable[[str | os.PathLike[str]], GroundMotion]] = {
    ".at2": read_at2,
    ".csv": read_csv,
}


def load_record(spec: str | os.PathLike[str]) -> GroundMotion:
    """Read a record file, choosing the reader by suffix: .AT2 (any case) or .csv."""
    suffix = Path(spec).suffix
    reader = _READERS.get(suffix.lower())
    if reader is None:
        fail(spec, None, f"unknown record format {suffix or '(no suffix)'!r}",
             "a file ending in .AT2 (PEER NGA) or .csv")
    try:
        return reader(spec)
    except OSError as exc:
        fail(spec, None, f"cannot read record: {exc.strerror or exc}", "a readable file")
