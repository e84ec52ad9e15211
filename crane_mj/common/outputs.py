"""Writing result files: checked before a run, written atomically after it.

A file is first written as ``<name>.partial`` beside its destination and
renamed when complete, so an interrupted or failed command never leaves a
file that looks complete.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from crane_mj.common.errors import CraneError


def check_writable(path: Path | None, what: str) -> None:
    """Fail early, before any simulation, if ``path`` cannot be written."""
    if path is None:
        return
    parent = path.resolve().parent
    if not parent.is_dir():
        raise CraneError(f"{path}: cannot write {what}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise CraneError(f"{path}: cannot write {what}: permission denied")
    if path.is_dir():
        raise CraneError(f"{path}: cannot write {what}: is a directory")


def write_atomic(path: Path, write: Callable[[Any], None], mode: str = "w") -> None:
    """Call ``write(file)`` on a temporary file, then rename it to ``path``."""
    tmp = path.with_name(path.name + ".partial")
    try:
        with open(tmp, mode, newline="" if "b" not in mode else None) as handle:
            write(handle)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise CraneError(f"{path}: cannot write: {exc.strerror}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Columns of equal length as CSV with a header row."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])

    def write(handle: Any) -> None:
        writer = csv.writer(handle)
        writer.writerow(names)
        writer.writerows([[f"{v:.9g}" for v in row] for row in table])

    write_atomic(path, write)


def write_json(path: Path, payload: dict[str, Any]) -> None:
    """A JSON document, indented."""
    write_atomic(path, lambda handle: json.dump(payload, handle, indent=2))


def figure_format(path: Path) -> str:
    """Matplotlib's format for a figure file's suffix (png if none).

    A suffix matplotlib cannot write is a one-line CraneError.
    """
    from matplotlib.backend_bases import FigureCanvasBase

    fmt = path.suffix.lstrip(".").lower() or "png"
    if fmt not in FigureCanvasBase.get_supported_filetypes():
        raise CraneError(f"{path}: unknown plot format {fmt!r}; use .png, .pdf or .svg")
    return fmt


def save_figure(fig: Any, path: Path) -> None:
    """Write a matplotlib figure atomically, in the format of the file's suffix."""
    fmt = figure_format(path)
    write_atomic(path, lambda handle: fig.savefig(handle, format=fmt), mode="wb")
