"""The paper's four models of the rig, as solver-neutral switches.

Gavrilov (2016) compares four variants of one three-mass model. They differ
in two independent choices, held here so that every solver (the lumped reference of
:mod:`crane_mj.paper.reference`, the MuJoCo replica) reads them from one place:

- ``one_sided_contact``: the trolley-bridge contact pushes only (the paper's
  "geometric nonlinearity"); otherwise it is a bilateral spring of C2;
- ``cord_law``: the cord follows the stiffness law of Eq. 1
  (:mod:`crane_mj.rig.cordlaw`, the "physical nonlinearity"); otherwise it is the
  equivalent linear spring of 0.68 N/mm.

A one-sided contact goes with a one-sided cord (the cord law is zero when
slack; the linear cord of "linear-stiffness" is switched off in compression);
a bilateral contact goes with a bilateral cord (the law of "linear-geometry" is
applied to the absolute elongation, so that the cord pushes in compression).

The variant also fixes the held state's cord elongation of the paper's
initial conditions: 142.3 mm with the cord law, 118.9 mm with the linear cord.
"""

from __future__ import annotations

from dataclasses import dataclass

from crane_mj.rig.rigparams import PAPER, RigParams

VARIANTS: tuple[str, ...] = ("nonlinear", "linear-geometry", "linear-stiffness", "linear")
"""Names of the paper's models 4, 2, 3 and 1, in that order."""


@dataclass(frozen=True)
class Variant:
    """One of the paper's four models.

    ``name``: one of :data:`VARIANTS`; ``one_sided_contact``: the contact and
    the cord carry no force when the trolley lifts off or the cord goes slack;
    ``cord_law``: the cord follows Eq. 1 instead of the linear 680 N/m.
    """

    name: str
    one_sided_contact: bool
    cord_law: bool


_TABLE: dict[str, Variant] = {
    "nonlinear": Variant("nonlinear", one_sided_contact=True, cord_law=True),
    "linear-geometry": Variant("linear-geometry", one_sided_contact=False, cord_law=True),
    "linear-stiffness": Variant("linear-stiffness", one_sided_contact=True, cord_law=False),
    "linear": Variant("linear", one_sided_contact=False, cord_law=False),
}


def get(name: str) -> Variant:
    """The variant called ``name``; ValueError for an unknown name."""
    try:
        return _TABLE[name]
    except KeyError:
        allowed = ", ".join(VARIANTS)
        raise ValueError(f"unknown variant {name!r}; allowed: {allowed}") from None


def held_cord_elongation_m(variant: str | Variant, rig: RigParams = PAPER) -> float:
    """Cord elongation of ``rig``'s held initial state for ``variant`` [m].

    The paper's: 142.3 mm with the cord law (models 2 and 4), 118.9 mm with the
    linear cord (models 1 and 3).
    """
    v = get(variant) if isinstance(variant, str) else variant
    return rig.held_cord_elongation_law_m if v.cord_law else rig.held_cord_elongation_linear_m
