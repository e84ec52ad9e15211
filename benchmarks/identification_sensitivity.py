"""Sensitivity of the nonlinear model's criteria to the identified c1 and m1.

The paper publishes neither c1 nor m1; the project identifies them from the
held state's statics (c1) and beam theory (m1), and fits nothing to the
table. This script shows what the four criteria of the lumped reference
(the paper's equations, arctan switches) would be with c1 or m1 scaled, so
that the table's deviations from the experiment can be read against what the
identification controls. It is a sensitivity study, not a fit: nothing here
changes a parameter of the project.
Run: python benchmarks/identification_sensitivity.py
"""

from __future__ import annotations

import dataclasses
from unittest import mock

from crane_mj.paper import criteria, reference
from crane_mj.rig import identify
from crane_mj.rig import params as P

SCALES = (0.5, 0.75, 1.0, 1.5, 2.0)


def criteria_with(c1_scale: float, m1_scale: float) -> dict[str, float]:
    """The nonlinear reference's criteria with c1 and m1 scaled."""
    base = identify.identified()
    scaled = dataclasses.replace(base, c1_N_m=base.c1_N_m * c1_scale,
                                 m1_kg=base.m1_kg * m1_scale)
    with mock.patch.object(identify, "identified", return_value=scaled):
        r = reference.simulate("nonlinear", 3.0)
    return criteria.criteria(r.time_s, r.bridge_m, r.trolley_acc_m_s2, r.weight_acc_m_s2,
                            r.bounce)


def main() -> None:
    """Print the criteria over the scalings of c1 and m1."""
    base = identify.identified()
    print(f"identified: c1 = {base.c1_N_m:.1f} N/m, m1 = {base.m1_kg:.4f} kg; "
          "experiment: " + ", ".join(f"{v:g}" for v in P.PUBLISHED_EXPERIMENT.values()))
    print(f"{'c1 x':>5s} {'m1 x':>5s} " + " ".join(f"{k[:24]:>25s}" for k in P.CRITERIA))
    for c1_scale, m1_scale in [(s, 1.0) for s in SCALES] + [(1.0, s) for s in SCALES if s != 1]:
        c = criteria_with(c1_scale, m1_scale)
        print(f"{c1_scale:5.2f} {m1_scale:5.2f} " + " ".join(f"{c[k]:25.4g}" for k in P.CRITERIA))


if __name__ == "__main__":
    main()
