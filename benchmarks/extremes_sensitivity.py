"""How much the shake results at the extremes depend on the weight's strikes and the cord's length.

Two motions that throw the weight into the trolley: a vertical sine at the
weight's mode (2 Hz, 1 g, 6 s) and FEMA P695 NORTHR/LOS270 at 1 g in both
directions (its full length). For each, the shake summary with the model's
values and with one parameter changed at a time:

- the strikes' restitution (0.3 and 0.65 around 0.5) and duration (1.2 and
  5 ms around 2 ms): the weight's contact solrefs set on the compiled model
  (at the 0.2 ms step a 2 ms strike cannot be more elastic than about 0.66,
  nor a 0.5 strike shorter than about 1.1 ms: ``generator.impact_solref``);
- the cord's natural length (0.2 and 0.4 m around 0.3 m): the model
  regenerated (keyframes and calibrations included) in a temporary folder.

Run: python benchmarks/extremes_sensitivity.py
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from crane_mj.rig import generator
from crane_mj.rig import params as P
from crane_mj.rig.compiled import Rig, make_rig
from crane_mj.rig.rigparams import PAPER
from crane_mj.seismic import excitation, response, sources, synthetic

KEYS = ("weight_impact_count", "peak_weight_impact_n", "max_weight_rise_mm",
        "max_taut_swing_deg", "uplift_count", "max_uplift_mm", "peak_bridge_dynamic_mm",
        "peak_strain_ue", "peak_trolley_acc_m_s2", "peak_weight_acc_m_s2")
IMPACT_PAIRS = ("weight_hanger", "weight_trolley_frame", "weight_foundation")


def motions() -> dict[str, excitation.BaseMotion]:
    """The two base motions, on the model's step."""
    h = P.TIMESTEP_S
    sine = synthetic.sine(2.0, 1.0, 6.0, 0.005, ramp_s=0.5)
    loaded = sources.load_motion(sources.Source(fema="NORTHR/LOS270"), h)
    return {
        "sine 2 Hz 1 g vertical": excitation.base_motion(sine, "vertical", 6.0, h, 1.0, 1.0),
        "NORTHR/LOS270 1 g both": excitation.base_motion(
            loaded.motion, "both", loaded.duration_s, h, 1.0, loaded.vertical_ratio,
            loaded.baseline),
    }


def with_strikes(restitution: float, duration_s: float) -> Callable[[], Rig]:
    """A rig whose weight strikes with this restitution and duration."""
    def build() -> Rig:
        rig = make_rig(variant="nonlinear")
        solref = generator.impact_solref(PAPER.replace(
            weight_impact_restitution=restitution, weight_impact_duration_s=duration_s))
        for pair in IMPACT_PAIRS:
            rig.model.pair_solref[rig.model.pair(pair).id] = solref
        return rig
    return build


def with_rest_length(length_m: float, folder: Path) -> Callable[[], Rig]:
    """A rig generated with this natural cord length, written under ``folder``."""
    scene = generator.write(folder, PAPER.replace(cord_rest_length_m=length_m))
    return lambda: make_rig(scene, variant="nonlinear")


def row(label: str, doc: dict[str, Any], ref: dict[str, Any] | None) -> str:
    """One line: the keys, and their change against ``ref``."""
    cells = []
    for k in KEYS:
        cell = f"{doc[k]:.4g}"
        if ref is not None and ref[k]:
            cell += f" ({doc[k] / ref[k] - 1:+.0%})"
        cells.append(f"{cell:>16s}")
    return f"{label:24s}" + "".join(cells)


def main() -> None:
    """Print each motion's summary under every variation, against the model's values."""
    with tempfile.TemporaryDirectory() as tmp:
        cases: dict[str, Callable[[], Rig]] = {"model": make_rig}
        cases.update({f"restitution {e:g}": with_strikes(e, P.WEIGHT_IMPACT_DURATION_S)
                      for e in (0.3, 0.65)})
        cases.update({f"strike {t * 1e3:g} ms": with_strikes(P.WEIGHT_IMPACT_RESTITUTION, t)
                      for t in (1.2e-3, 5e-3)})
        for length in (0.2, 0.4):
            folder = Path(tmp) / f"L{length:g}"
            folder.mkdir()
            cases[f"cord length {length:g} m"] = with_rest_length(length, folder)
        for name, base in motions().items():
            print(name)
            print(f"{'':24s}" + "".join(f"{k[:15]:>16s}" for k in KEYS))
            ref = None
            for label, build in cases.items():
                rig = build()
                doc = response.summary(rig, response.shake(rig, base))
                print(row(label, doc, ref))
                ref = ref or doc
            print()


if __name__ == "__main__":
    main()
