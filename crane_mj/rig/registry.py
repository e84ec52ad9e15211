"""The registry of the rig's parameters: each with its SI value, unit, source and note.

Sources are those of :mod:`crane_mj.rig.params`: ``paper``, ``identified``
(evaluated now by :mod:`crane_mj.rig.identify`) and ``chosen``. Entry point:
:func:`registry` (printed by ``crane-mj params``).
"""

from __future__ import annotations

from dataclasses import dataclass

from crane_mj.rig import identify
from crane_mj.rig import params as P


@dataclass(frozen=True)
class Parameter:
    """One parameter: its value in SI units, unit, source and a short note."""

    key: str
    value: float
    unit: str
    source: str
    note: str


def registry() -> list[Parameter]:
    """All parameters of the rig, identified ones evaluated now."""
    ident = identify.identified()
    p = Parameter
    return [
        p("span_m", P.SPAN_M, "m", "paper", "pin to roller"),
        p("bridge_mass_kg", P.BRIDGE_MASS_KG, "kg", "paper", "distributed along the span"),
        p("trolley_mass_kg", P.TROLLEY_MASS_KG, "kg", "paper", "with accelerometer"),
        p("weight_mass_kg", P.WEIGHT_MASS_KG, "kg", "paper", "with accelerometer"),
        p("contact_stiffness_N_m", P.CONTACT_STIFFNESS_N_M, "N/m", "paper", "C2"),
        p("damping_kg_s", P.DAMPING_KG_S, "kg/s", "paper", "mu, on each relative velocity"),
        p("cord_a_N_m", P.CORD_A_N_M, "N/m", "paper", "Eq. 1"),
        p("cord_b_N_m", P.CORD_B_N_M, "N/m", "paper", "Eq. 1"),
        p("cord_c_1_m", P.CORD_C_1_M, "1/m", "paper", "Eq. 1"),
        p("cord_d_m", P.CORD_D_M, "m", "paper", "Eq. 1"),
        p("cord_C3_N_m", P.CORD_C3_N_M, "N/m", "paper", "Eq. 1"),
        p("cord_linear_N_m", P.CORD_LINEAR_N_M, "N/m", "paper", "equivalent linear"),
        p("switch_k_1_m", P.SWITCH_K_1_M, "1/m", "paper", "arctan switch sharpness"),
        p("held_bridge_deflection_m", P.HELD_BRIDGE_DEFLECTION_M, "m", "paper", "X1(0)"),
        p("held_cord_elongation_law_m", P.HELD_CORD_ELONGATION_LAW_M, "m", "paper", "models 2, 4"),
        p("held_cord_elongation_linear_m", P.HELD_CORD_ELONGATION_LINEAR_M, "m", "paper",
          "models 1, 3"),
        p("EI_N_m2", ident.EI_N_m2, "N m^2", "identified",
          "held state static at 69.3 mm (geometrically exact chain)"),
        p("c1_N_m", ident.c1_N_m, "N/m", "identified", "48 EI / L^3, midspan point stiffness"),
        p("m1_kg", ident.m1_kg, "kg", "identified", "17/35 of the bridge mass (Rayleigh)"),
        p("held_cord_tension_N", ident.held_cord_tension_N, "N", "identified",
          "cord law at 142.3 mm"),
        p("gravity_m_s2", P.GRAVITY_M_S2, "m/s^2", "chosen", "MuJoCo default"),
        p("segments", P.SEGMENTS, "-", "chosen", "tests/test_beam.py"),
        p("section_width_m", P.SECTION_WIDTH_M, "m", "chosen", "10 x 12 mm bar"),
        p("section_height_m", P.SECTION_HEIGHT_M, "m", "chosen", "strain = curvature h/2"),
        p("timestep_s", P.TIMESTEP_S, "s", "chosen", "benchmarks/timestep_convergence.py"),
        p("sample_rate_Hz", P.SAMPLE_RATE_HZ, "Hz", "chosen", "recording rate"),
        p("accelerometer_cutoff_Hz", P.ACCELEROMETER_CUTOFF_HZ, "Hz", "chosen",
          "accelerometer bandwidth, crane_mj.paper.criteria"),
        p("cord_rest_length_m", P.CORD_REST_LENGTH_M, "m", "chosen",
          "sets the weight's free rise to the hanger; benchmarks/extremes_sensitivity.py"),
        p("floor_z_m", P.FLOOR_Z_M, "m", "chosen", "foundation plate: the weight's lowest fall"),
        p("guide_rope_top_z_m", P.GUIDE_ROPE_TOP_Z_M, "m", "chosen",
          "crossbar: bounds the trolley's upward travel"),
        p("weight_impact_restitution", P.WEIGHT_IMPACT_RESTITUTION, "-", "chosen",
          "steel through bolted brackets: 0.3-0.8; tests/test_impacts.py"),
        p("weight_impact_duration_s", P.WEIGHT_IMPACT_DURATION_S, "s", "chosen",
          "a few ms, 10 steps; tests/test_impacts.py"),
        p("guard_penetration_m", P.GUARD_PENETRATION_M, "m", "chosen",
          "deepest allowed interpenetration of two bodies"),
        p("wheel_radius_m", P.WHEEL_RADIUS_M, "m", "chosen", "geometry only"),
    ]
