"""The registry of a rig's parameters: each with its SI value, unit, source and note.

Sources are those of :mod:`crane_mj.rig.params`: ``paper``, ``identified``
(evaluated now by :mod:`crane_mj.rig.identify`) and ``chosen``, and ``file``
for a value a rig file set (:mod:`crane_mj.rig.rigfile`). Entry point:
:func:`registry` (printed by ``crane-mj params``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from crane_mj.rig import identify, rigparams
from crane_mj.rig import params as P
from crane_mj.rig.rigparams import PAPER, RigParams


@dataclass(frozen=True)
class Parameter:
    """One parameter: its value in SI units, unit, source and a short note."""

    key: str
    value: float
    unit: str
    source: str
    note: str


def registry(rig: RigParams = PAPER, from_file: frozenset[str] = frozenset()) -> list[Parameter]:
    """All parameters of ``rig``, identified ones evaluated now.

    ``from_file``: the keys a rig file set; their source is ``file``.
    """
    ident = identify.identified(rig)
    rows = []
    for key, spec in rigparams.specs().items():
        value = getattr(rig, key)
        if value is None:
            continue
        source = "file" if key in from_file else spec.source
        rows.append(Parameter(key, value, spec.unit, source, spec.note))
    held = f"{ident.held_bridge_deflection_m * 1e3:.4g} mm"
    p = Parameter
    identified = [
        p("EI_N_m2", ident.EI_N_m2, "N m^2", "identified",
          f"the bar's: held state static at {held} (geometrically exact converged chain)"),
        p("held_bridge_deflection_m", ident.held_bridge_deflection_m, "m", "identified",
          "the bar's statics under the file's EI"),
        p("chain_EI_N_m2", ident.chain_EI_N_m2, "N m^2", "identified",
          f"the replica's chain of {rig.segments} segments: held static at {held}"),
        p("c1_N_m", ident.c1_N_m, "N/m", "identified", "48 EI / L^3, midspan point stiffness"),
        p("m1_kg", ident.m1_kg, "kg", "identified", "17/35 of the bridge mass (Rayleigh)"),
        p("held_cord_tension_N", ident.held_cord_tension_N, "N", "identified",
          f"cord law at {rig.held_cord_elongation_law_m * 1e3:g} mm"),
    ]
    given = {r.key for r in rows}
    recording = [
        p("sample_rate_Hz", P.SAMPLE_RATE_HZ, "Hz", "chosen", "recording rate"),
        p("accelerometer_cutoff_Hz", P.ACCELEROMETER_CUTOFF_HZ, "Hz", "chosen",
          "accelerometer bandwidth, crane_mj.paper.criteria"),
    ]
    return rows + [r for r in identified if r.key not in given] + recording


def document(rig: RigParams = PAPER, rig_file: Path | None = None,
             from_file: frozenset[str] = frozenset()) -> dict[str, Any]:
    """What a JSON output records of its rig: the parameters, their file and the identified.

    ``rig_file``: the rig file they came from (None: the paper's rig, or a
    ``--model`` file's own); ``from_file``: the keys it set.
    """
    ident = identify.identified(rig)
    return {
        "file": None if rig_file is None else str(rig_file),
        "from_file": sorted(from_file),
        "params": rig.as_dict(),
        "identified": {"EI_N_m2": ident.EI_N_m2, "chain_EI_N_m2": ident.chain_EI_N_m2,
                       "c1_N_m": ident.c1_N_m, "m1_kg": ident.m1_kg,
                       "held_cord_tension_N": ident.held_cord_tension_N,
                       "held_bridge_deflection_m": ident.held_bridge_deflection_m},
    }
