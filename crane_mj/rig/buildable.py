"""Whether a rig's parameters make a rig that can be built and held: one line per problem.

A rig file's values are each in range (:mod:`crane_mj.rig.rigfile`), but together
they may not make a rig: a bridge too soft to carry the held load, a contact so
soft the wheel sinks into the bar, a weight that would start inside the floor,
a crossbar below the trolley. :func:`check` finds these before a model is
generated, naming the parameters and the bound. Units: SI.
"""

from __future__ import annotations

from crane_mj.common.errors import CraneError
from crane_mj.rig import identify, mjcf_bodies
from crane_mj.rig.rigparams import RigParams

MAX_DEFLECTION_OF_SPAN = 0.1
"""The largest held midspan deflection, as a fraction of the span, of a bridge
the chain's statics (and a crane engineer's beam) stand for."""
MAX_WHEEL_PRESS_OF_RADIUS = 0.1
"""The deepest the held load may press the wheel into the bar (load / C2), as a
fraction of the wheel's radius: the contact's geometry stays a sphere on a box."""
MIN_CLEARANCE_M = 0.01
"""The least clearance of the weight over the foundation in every start state,
and of the trolley's frame under the crossbar, unloaded [m]."""


def _held_deflection_m(rig: RigParams) -> float | None:
    """The held midspan deflection [m], or None if the chain cannot carry the held load."""
    try:
        return identify.identified(rig).held_bridge_deflection_m
    except (RuntimeError, ValueError, ArithmeticError):
        return None


def check(rig: RigParams) -> None:
    """Raise one CraneError with a line per reason ``rig`` cannot be built and held."""
    problems: list[str] = []
    limit = MAX_DEFLECTION_OF_SPAN * rig.span_m
    given = rig.held_bridge_deflection_m
    if given is not None and given > limit:
        problems.append(f"held_bridge_deflection_m = {given:g}: more than {limit:g} m "
                        f"({MAX_DEFLECTION_OF_SPAN:g} of span_m = {rig.span_m:g})")
    deflection = None if problems else _held_deflection_m(rig)
    if deflection is None and not problems:
        problems.append(f"EI_N_m2 = {rig.EI_N_m2:g}: the bridge cannot carry the held load "
                        "(its statics do not converge)")
    elif deflection is not None and deflection > limit:
        problems.append(f"EI_N_m2 = {rig.EI_N_m2:g}: the held deflection would be "
                        f"{deflection:.3g} m, more than {limit:g} m "
                        f"({MAX_DEFLECTION_OF_SPAN:g} of span_m); at least "
                        f"{rig.EI_N_m2 * deflection / limit:.3g} N m^2")
    load = identify.held_point_load_N(identify.held_cord_tension_N(rig), rig)
    press = load / rig.contact_stiffness_N_m
    if press > MAX_WHEEL_PRESS_OF_RADIUS * rig.wheel_radius_m:
        need = load / (MAX_WHEEL_PRESS_OF_RADIUS * rig.wheel_radius_m)
        problems.append(f"contact_stiffness_N_m = {rig.contact_stiffness_N_m:g}: the held load "
                        f"({load:.3g} N) presses the wheel {press * 1e3:.3g} mm into the bar, "
                        f"more than {MAX_WHEEL_PRESS_OF_RADIUS:g} of wheel_radius_m; at least "
                        f"{need:.3g} N/m")
    top = rig.section_height_m / 2 + rig.wheel_radius_m  # the trolley's origin, unloaded
    frame_top = top + mjcf_bodies.FRAME_Z_M + mjcf_bodies.FRAME_HALF_SIZE_M[2]
    crossbar_under = rig.guide_rope_top_z_m - 2 * mjcf_bodies.CROSSBAR_HALF_M
    if crossbar_under - frame_top < MIN_CLEARANCE_M:
        problems.append(f"guide_rope_top_z_m = {rig.guide_rope_top_z_m:g}: the crossbar stops "
                        f"the trolley's frame before it rises {MIN_CLEARANCE_M:g} m above the "
                        f"unloaded bridge; at least "
                        f"{frame_top + MIN_CLEARANCE_M + 2 * mjcf_bodies.CROSSBAR_HALF_M:.3g} m")
    try:
        hanging = identify.free_hanging_cord_elongation_m(rig)
    except ValueError:
        hanging = None
        problems.append(f"weight_mass_kg = {rig.weight_mass_kg:g}: the cord's law does not "
                        "carry the weight within 1 m of elongation")
    stretch = max(rig.held_cord_elongation_law_m, rig.held_cord_elongation_linear_m,
                  hanging or 0.0, rig.weight_mass_kg * rig.gravity_m_s2 / rig.cord_linear_N_m)
    lowest = (top - (deflection or 0.0) - rig.cord_rest_length_m - stretch
              - 2 * mjcf_bodies.WEIGHT_HALF_HEIGHT_M)
    plate = 2 * mjcf_bodies.FOUNDATION_HALF_SIZE_M[2]
    if lowest - (rig.floor_z_m + plate) < MIN_CLEARANCE_M:
        gap = lowest - rig.floor_z_m - plate
        where = f"{-gap:.3g} m into" if gap < 0 else f"only {gap:.3g} m above"
        problems.append(f"floor_z_m = {rig.floor_z_m:g}: the weight would start {where} the "
                        "foundation (cord_rest_length_m, the held elongations and the "
                        f"deflection set its start); the floor must lie at or below "
                        f"{lowest - MIN_CLEARANCE_M - plate:.3g} m")
    if problems:
        raise CraneError("\n".join(problems))
