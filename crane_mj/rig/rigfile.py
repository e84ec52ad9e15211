"""Rig parameter files: a lab's own rig as flat TOML ``key = value`` lines [SI units].

Keys are :class:`~crane_mj.rig.rigparams.RigParams` field names (``span_m = 1.6``);
any subset may be given, the rest keep the paper rig's values. :func:`load` reads and
validates a file, reporting every bad field at once in one
:class:`~crane_mj.common.errors.CraneError`; :func:`to_toml` writes a starting file.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crane_mj.common import tomlfile
from crane_mj.common.errors import CraneError
from crane_mj.rig.rigparams import PAPER, RigParams, Spec, specs

_EITHER = ("held_bridge_deflection_m", "EI_N_m2")
"""The bridge's stiffness is given by exactly one of these."""
_STRIKE_STEPS = 4
"""A strike (weight_impact_duration_s) lasts at least this many timesteps."""


@dataclass(frozen=True)
class RigFile:
    """A loaded rig file: its path, the parameters it gives and the keys it set."""

    path: Path
    params: RigParams
    keys: frozenset[str]


def _num(x: float) -> str:
    """A bound or value, short where that is exact."""
    short = f"{x:.3g}"
    return short if float(short) == x else repr(x)


def _range(spec: Spec) -> str:
    """The allowed range in words, with the unit."""
    unit = "" if spec.unit == "-" else f" {spec.unit}"
    low = f"above {_num(spec.low)} up" if spec.low_open else _num(spec.low)
    return f"{low} to {_num(spec.high)}{unit}"


def _odd_rule(spec: Spec) -> str:
    return f"an odd integer from {_num(spec.low)} to {_num(spec.high)}"


def _check(key: str, value: Any, spec: Spec) -> tuple[float | int | None, str | None]:
    """The field's value [SI] and None, or None and what is wrong with it (from the key on)."""
    is_number = isinstance(value, int | float) and not isinstance(value, bool)
    if key == "segments":  # the one integer field: the chain needs a midspan joint
        if not is_number:
            return None, f"{key}: expected {_odd_rule(spec)}, got {tomlfile.kind(value)}"
        if not (isinstance(value, int) and value % 2 == 1 and spec.low <= value <= spec.high):
            return None, f"{key} = {value!r}: must be {_odd_rule(spec)}"
        return value, None
    if not is_number:
        unit = "" if spec.unit == "-" else f" in {spec.unit}"
        return None, f"{key}: expected a number{unit}, got {tomlfile.kind(value)}"
    x = float(value)
    if not math.isfinite(x):
        return None, f"{key} = {value!r}: not a finite number; allowed {_range(spec)}"
    if x > spec.high or x < spec.low or (spec.low_open and x == spec.low):
        return None, f"{key} = {value!r}: out of range; allowed {_range(spec)}"
    return x, None


def _strike(doc: dict[str, Any], values: dict[str, Any]) -> tuple[str, str] | None:
    """The key to blame and the problem, if a strike is shorter than 4 timesteps.

    Checked only when the file sets one of the two keys and those it sets are valid.
    """
    keys = ("weight_impact_duration_s", "timestep_s")
    given = [k for k in keys if k in doc]
    if not given or any(k not in values for k in given):
        return None
    duration = values.get(keys[0], PAPER.weight_impact_duration_s)
    step = values.get(keys[1], PAPER.timestep_s)
    if duration >= _STRIKE_STEPS * step:
        return None
    rule = (f"a strike must last at least {_STRIKE_STEPS} timesteps "
            f"({_STRIKE_STEPS} x timestep_s = {_STRIKE_STEPS * step:.6g} s)")
    if keys[0] in doc:
        return keys[0], f"{keys[0]} = {duration!r}: {rule}"
    return keys[1], f"{keys[1]} = {step!r}: {rule}; the paper's {keys[0]} is {duration!r} s"


def load(path: Path) -> RigFile:
    """Read and validate a rig file; missing keys keep the paper rig's values [SI].

    Raises:
        CraneError: one line per bad field, each naming the file, line and field.
    """
    path = Path(path)
    text = tomlfile.read_text(path, "rig file")
    doc = tomlfile.parse(path, text)
    allowed = specs()
    values: dict[str, float | int | None] = {}
    problems: list[str] = []

    def where(key: str) -> str:
        line = tomlfile.line_of(text, key)
        return f"{path}" if line is None else f"{path}, line {line}"

    for key, value in doc.items():
        spec = allowed.get(key)
        if spec is None and isinstance(value, dict):
            problems.append(f"{where(key)}: {key}: expected flat key = value lines, not a table")
        elif spec is None:
            close = difflib.get_close_matches(key, list(allowed), n=1)
            hint = (f"did you mean {close[0]} ({allowed[close[0]].unit})? "
                    "(`crane-mj params --toml FILE` writes every key)" if close
                    else f"allowed: {', '.join(allowed)}")
            problems.append(f"{where(key)}: {key}: unknown key; {hint}")
        elif (checked := _check(key, value, spec))[1] is None:
            values[key] = checked[0]
        else:
            problems.append(f"{where(key)}: {checked[1]}")
    if all(k in doc for k in _EITHER):
        problems.append(f"{path}: give one of {_EITHER[0]} and {_EITHER[1]}, not both")
    strike = _strike(doc, values)
    if strike is not None:
        problems.append(f"{where(strike[0])}: {strike[1]}")
    if problems:
        raise CraneError("\n".join(problems))
    return RigFile(path, PAPER.replace(**values), frozenset(doc))


_HEADER = """\
# A rig parameter file for crane_mj (TOML): the physical parameters of a crane test rig.
# Units are SI throughout (m, kg, s, N). Any subset of the keys may be given; a key left
# out keeps the paper rig's value (Gavrilov 2016). The bridge's stiffness is given by
# one of held_bridge_deflection_m (EI is identified from it) and EI_N_m2, not both.
"""


def to_toml(params: RigParams = PAPER) -> str:
    """The parameters as a rig file that :func:`load` reads back exactly [SI]."""
    lines = [_HEADER]
    for f in dataclasses.fields(params):
        spec: Spec = f.metadata["spec"]
        value = getattr(params, f.name)
        lines.append(f"# {spec.unit}, {spec.source}: {spec.note}; allowed {_range(spec)}")
        if value is None:
            other = next(k for k in _EITHER if k != f.name)
            lines.append(f"# (replaces {other}; uncomment and give a value)\n# {f.name} = ...")
        else:
            lines.append(f"{f.name} = {int(value) if f.name == 'segments' else repr(float(value))}")
        lines.append("")
    return "\n".join(lines)
