"""The campaign's journal ``runs.csv``: one row per finished run, appended durably.

Cells are written so that they read back exactly (floats by ``repr``). Entry
points: :class:`Journal` (read what a previous attempt finished, append, fsync),
:func:`run_key` (a run's identity), :func:`csv_line`. See ``docs/campaign.md``.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Any, TextIO

from crane_mj.campaign.runner import COLUMNS
from crane_mj.common.errors import CraneError

RunKey = tuple[str, str]
"""A run's identity: the suite entry and the exact intensity's ``repr``."""

_INTEGER_COLUMNS = ("uplift_count", "slack_count", "weight_impact_count", "exceeded")
_TEXT_COLUMNS = ("record_key", "record", "status", "error")


def run_key(record_key: str, level: float) -> RunKey:
    """A run's identity in the journal: the suite entry and the exact intensity [g]."""
    return record_key, repr(float(level))


def _cell(value: Any) -> str:
    """A CSV cell that reads back exactly: repr for floats, '' for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _parse_cell(name: str, text: str) -> Any:
    """The value of column ``name`` written as ``text`` by :func:`_cell`."""
    if name in _TEXT_COLUMNS:
        return text
    if text == "":
        return None
    if name in _INTEGER_COLUMNS:
        return int(text)
    return float(text)


def header_line() -> str:
    """The CSV header of the journal and of the results."""
    return ",".join(COLUMNS) + "\n"


def csv_line(row: dict[str, Any]) -> str:
    """One row as a CSV line, in :data:`~crane_mj.campaign.runner.COLUMNS` order."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_cell(row[c]) for c in COLUMNS])
    return buf.getvalue()


class Journal:
    """``runs.csv``: the rows finished so far (:attr:`rows`); append one per run, fsynced."""

    def __init__(self, path: Path) -> None:
        """Open the journal at ``path``, reading the rows it holds (dropping a torn line)."""
        self.path = path
        self.rows: dict[RunKey, dict[str, Any]] = {}
        if path.exists():
            self._read()
        self._handle: TextIO | None = None

    def _read(self) -> None:
        raw = self.path.read_bytes()
        complete = raw[: raw.rfind(b"\n") + 1]
        if len(complete) != len(raw):  # a torn last line: the run is redone
            with open(self.path, "r+b") as handle:
                handle.truncate(len(complete))
        lines = complete.decode().splitlines()
        if not lines:
            return
        reader = csv.reader(lines)
        header = next(reader)
        if tuple(header) != COLUMNS:
            raise CraneError(f"{self.path}: not this version's journal (other columns)")
        for number, cells in enumerate(reader, start=2):
            if len(cells) != len(COLUMNS):
                raise CraneError(f"{self.path}: line {number}: {len(cells)} fields, "
                                 f"expected {len(COLUMNS)}")
            row = {c: _parse_cell(c, v) for c, v in zip(COLUMNS, cells, strict=True)}
            self.rows[run_key(row["record_key"], row["im_g"])] = row

    def append(self, row: dict[str, Any]) -> None:
        """Write ``row`` at the end, flushed and fsynced (the header first in a new file)."""
        if self._handle is None:
            new = not self.path.exists() or self.path.stat().st_size == 0
            self._handle = open(self.path, "a", newline="")
            if new:
                self._handle.write(header_line())
        self._handle.write(csv_line(row))
        self._handle.flush()
        os.fsync(self._handle.fileno())
        self.rows[run_key(row["record_key"], row["im_g"])] = row

    def close(self) -> None:
        """Close the file (appending again reopens it)."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
