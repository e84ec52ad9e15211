"""A rig's measurements for ``crane-mj calibrate``: a TOML file, and a midspan history.

The file's top-level keys are any of the paper's four criteria
(:data:`crane_mj.rig.params.CRITERIA`, in the units their names say: mm,
m/s^2, s), an ``[uncertainty]`` table of one standard deviation per criterion
(same units), and ``history = "midspan.csv"``: a CSV with the columns
``time_s`` and ``bridge_mm`` (the format ``crane-mj drop --csv`` writes), with
``history_uncertainty_mm``. Inside, SI: :class:`Measured` holds seconds and
metres. Entry point: :func:`load` (docs/calibration.md).
"""

from __future__ import annotations

import csv
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crane_mj.common import tomlfile
from crane_mj.common.errors import CraneError
from crane_mj.rig import params as P

HISTORY_KEYS = ("history", "history_uncertainty_mm")
DEFAULT_HISTORY_UNCERTAINTY_M = 1e-3
"""One standard deviation of a history sample without ``history_uncertainty_mm`` [m]."""
_MAX_ROW_PROBLEMS = 5
"""Bad rows of a history reported one by one; the rest are counted."""


@dataclass(frozen=True)
class History:
    """A measured midspan history: times [s] from the release, displacement [m], up positive.

    ``uncertainty_m``: one standard deviation of a sample [m]; ``stated``: the
    file gave it (else the default 1 mm).
    """

    path: Path
    time_s: np.ndarray
    bridge_m: np.ndarray
    uncertainty_m: float
    stated: bool


@dataclass(frozen=True)
class Measured:
    """A measured file: criteria in their names' units, their uncertainties, a history."""

    path: Path
    criteria: dict[str, float]
    uncertainty: dict[str, float] = field(default_factory=dict)
    history: History | None = None

    def sigma(self, key: str) -> float:
        """One standard deviation of criterion ``key``: the stated one, else |measured|."""
        return self.uncertainty.get(key, abs(self.criteria[key]))

    @property
    def stated(self) -> bool:
        """Every residual's scale is a stated uncertainty (none is relative or a default)."""
        return (all(k in self.uncertainty for k in self.criteria)
                and (self.history is None or self.history.stated))


def unit(key: str) -> str:
    """The unit a criterion's or uncertainty's name says."""
    return "mm" if key.endswith("_mm") else "m/s^2" if key.endswith("_m_s2") else "s"


def _number(key: str, value: Any, positive: bool) -> tuple[float | None, str | None]:
    """``value`` as a finite number >= 0 (> 0 if ``positive``), or what is wrong with it."""
    rule = "a positive number" if positive else "a number >= 0"
    if not isinstance(value, int | float) or isinstance(value, bool):
        return None, f"{key}: expected {rule} in {unit(key)}, got {tomlfile.kind(value)}"
    x = float(value)
    if not math.isfinite(x) or x < 0.0 or (positive and x == 0.0):
        return None, f"{key} = {value!r}: must be {rule} (finite, in {unit(key)})"
    return x, None


def _unknown(key: str, allowed: tuple[str, ...]) -> str:
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f"did you mean {close[0]}? " if close else ""
    return f"{key}: unknown key; {hint}allowed: {', '.join(allowed)}"


def load(path: Path) -> Measured:
    """Read and validate a measured file and its history [criteria in their units; SI history].

    Raises:
        CraneError: one line per problem, each naming the file, line and key.
    """
    path = Path(path)
    text = tomlfile.read_text(path, "measured file")
    doc = tomlfile.parse(path, text)
    problems: list[str] = []

    def where(key: str, table: str | None = None) -> str:
        """The file and the line of ``key`` (in ``[table]`` if given)."""
        start = 0 if table is None else tomlfile.line_of(text, table) or 0
        offset = len("".join(text.splitlines(keepends=True)[:max(start - 1, 0)]))
        line = tomlfile.line_of(text[offset:], key)
        return f"{path}" if line is None else f"{path}, line {line + max(start - 1, 0)}"

    allowed = (*P.CRITERIA, "uncertainty", *HISTORY_KEYS)
    values: dict[str, float] = {}
    for key, value in doc.items():
        if key in P.CRITERIA:
            x, problem = _number(key, value, positive=False)
            if problem is None:
                values[key] = x
            else:
                problems.append(f"{where(key)}: {problem}")
        elif key not in allowed:
            problems.append(f"{where(key)}: {_unknown(key, allowed)}")
    sigma = _uncertainties(doc.get("uncertainty", {}), where, problems)
    for key, s in sigma.items():
        if key not in doc:
            problems.append(f"{where('uncertainty')}: uncertainty.{key} = {s!r}: {key} is "
                            "not measured in this file")
    for key, x in values.items():
        if x == 0.0 and key not in sigma:
            problems.append(f"{where(key)}: {key} = 0: a relative residual needs a non-zero "
                            f"value; give uncertainty.{key} (one standard deviation, {unit(key)})")
    history = _history(path, doc, where, problems)
    if not problems and not values and history is None:
        problems.append(f"{path}: no measurements; give at least one of "
                        f"{', '.join(P.CRITERIA)} or history = \"midspan.csv\"")
    if problems:
        raise CraneError("\n".join(problems))
    return Measured(path, values, sigma, history)


def _uncertainties(table: Any, where: Any, problems: list[str]) -> dict[str, float]:
    """The ``[uncertainty]`` table: one positive standard deviation per criterion."""
    if not isinstance(table, dict):
        problems.append(f"{where('uncertainty')}: uncertainty: expected a table "
                        f"[uncertainty] of {', '.join(P.CRITERIA)}, got {tomlfile.kind(table)}")
        return {}
    sigma: dict[str, float] = {}
    for key, value in table.items():
        if key not in P.CRITERIA:
            problems.append(f"{where(key, 'uncertainty')}: "
                            f"uncertainty.{_unknown(key, P.CRITERIA)}")
            continue
        s, problem = _number(key, value, positive=True)
        if problem is None:
            sigma[key] = s
        else:
            problems.append(f"{where(key, 'uncertainty')}: uncertainty.{problem}")
    return sigma


def _history(path: Path, doc: dict[str, Any], where: Any, problems: list[str]
             ) -> History | None:
    """The history the file names, read and checked, or None."""
    name = doc.get("history")
    given = "history_uncertainty_mm" in doc
    sigma = DEFAULT_HISTORY_UNCERTAINTY_M
    if given:
        s, problem = _number("history_uncertainty_mm", doc["history_uncertainty_mm"], True)
        if problem is not None:
            problems.append(f"{where('history_uncertainty_mm')}: {problem}")
        else:
            sigma = s * 1e-3
        if name is None:
            problems.append(f"{where('history_uncertainty_mm')}: history_uncertainty_mm "
                            "without history = \"midspan.csv\"")
    if name is None:
        return None
    if not isinstance(name, str) or not name.strip():
        problems.append(f"{where('history')}: history: expected the name of a CSV file "
                        f"(time_s, bridge_mm), got {tomlfile.kind(name)}")
        return None
    csv_path = path.parent / name
    try:
        time_s, bridge_m = _read_csv(csv_path)
    except CraneError as e:
        problems.extend(f"{where('history')}: history = {name!r}: {line}"
                        for line in str(e).splitlines())
        return None
    return History(csv_path, time_s, bridge_m, sigma, given)


def _read_csv(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The columns ``time_s`` [s] and ``bridge_mm`` (as metres) of a history CSV."""
    rows = list(csv.reader(tomlfile.read_text(path, "history file").splitlines()))
    if not rows:
        raise CraneError(f"{path}: empty; expected a header with time_s and bridge_mm")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in ("time_s", "bridge_mm") if c not in header]
    if missing:
        raise CraneError(f"{path}, line 1: no column {' or '.join(missing)}; "
                         "expected time_s and bridge_mm (as `crane-mj drop --csv` writes)")
    columns = (header.index("time_s"), header.index("bridge_mm"))
    bad: list[str] = []
    data: list[tuple[float, float]] = []
    for line, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        try:
            t, x = (float(row[i]) for i in columns)
            if not (math.isfinite(t) and math.isfinite(x)):
                raise ValueError
            data.append((t, x))
        except (ValueError, IndexError):
            bad.append(f"{path}, line {line}: expected finite numbers in time_s and bridge_mm")
    if len(bad) > _MAX_ROW_PROBLEMS:
        bad = [*bad[:_MAX_ROW_PROBLEMS], f"{path}: and {len(bad) - _MAX_ROW_PROBLEMS} more "
               "bad rows"]
    if bad:
        raise CraneError("\n".join(bad))
    if not data:
        raise CraneError(f"{path}: no samples below the header")
    t, x = np.array(data).T
    if np.any(np.diff(t) <= 0.0):
        line = int(np.flatnonzero(np.diff(t) <= 0.0)[0]) + 3
        raise CraneError(f"{path}, line {line}: time_s must increase from row to row")
    return t, x * 1e-3
