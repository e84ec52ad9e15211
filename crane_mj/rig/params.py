"""Every parameter of the rig, in SI units, with its source.

This module is the one place that holds a number of the rig. Three sources:

- ``paper``: published in Gavrilov (2016);
- ``identified``: derived from published numbers by a documented computation
  (see :mod:`crane_mj.rig.identify` and ``docs/identification.md``);
- ``chosen``: a modelling choice of this project, justified by a test or a
  benchmark named in its note.

Identified values are computed, never typed in: :func:`crane_mj.rig.registry.registry`
evaluates them. This module imports nothing: every other module may read it.
"""

# --- paper -----------------------------------------------------------------
SPAN_M = 1.520
"""Bridge span between the pin and the roller support [m]."""
BRIDGE_MASS_KG = 0.503
"""Bridge mass, distributed uniformly along the span [kg]."""
TROLLEY_MASS_KG = 1.9
"""Trolley with accelerometer and added weights [kg]."""
WEIGHT_MASS_KG = 2.63
"""Suspended weight ("load") with accelerometer and added weights [kg]."""
CONTACT_STIFFNESS_N_M = 1.0e7
"""Trolley-bridge contact stiffness C2 = 10,000 N/mm [N/m]."""
DAMPING_KG_S = 5.0
"""Equivalent viscous coefficient mu on each relative velocity [kg/s]."""
CORD_A_N_M = 340.0
"""Cord law: asymptotic stiffness a = 0.34 N/mm [N/m]."""
CORD_B_N_M = 2500.0
"""Cord law: exponential stiffness amplitude b = 2.5 N/mm [N/m]."""
CORD_C_1_M = 20.0
"""Cord law: decay rate c = 0.02 1/mm [1/m]."""
CORD_D_M = 0.082
"""Cord law: elongation d = 82 mm where the law switches [m]."""
CORD_C3_N_M = 870.0
"""Cord law: stiffness C3 = 0.87 N/mm below d [N/m]."""
CORD_LINEAR_N_M = 680.0
"""Equivalent linear cord stiffness 0.68 N/mm of the linearized models [N/m]."""
SWITCH_K_1_M = 1.0e6
"""Sharpness k = 1000 1/mm of the paper's arctan switch functions [1/m]."""
HELD_BRIDGE_DEFLECTION_M = 0.0693
"""Midspan deflection of the held state below the unloaded bridge [m]."""
HELD_CORD_ELONGATION_LAW_M = 0.1423
"""Cord elongation of the held state, models with the cord law [m]."""
HELD_CORD_ELONGATION_LINEAR_M = 0.1189
"""Cord elongation of the held state, models with the linear cord [m]."""

CRITERIA: tuple[str, ...] = (
    "bridge_displacement_amplitude_mm",
    "trolley_acceleration_amplitude_m_s2",
    "weight_acceleration_amplitude_m_s2",
    "bounce_duration_s",
)
"""Names of the paper's four comparison criteria (:mod:`crane_mj.paper.criteria`), in
the units their names say."""
PUBLISHED_EXPERIMENT: dict[str, float] = dict(zip(CRITERIA, (86.3, 17.8, 18.8, 0.060), strict=True))
"""The paper's Table: the rig's measured criteria. Used to fit nothing: every
model's value is compared with them (``crane-mj table``)."""
PUBLISHED_NONLINEAR_MODEL: dict[str, float] = dict(
    zip(CRITERIA, (86.4, 22.2, 18.9, 0.065), strict=True)
)
"""The paper's Table: its own model 4 ("nonlinear"), with its unpublished c1, m1."""

# --- chosen ----------------------------------------------------------------
GRAVITY_M_S2 = 9.81
"""Gravitational acceleration [m/s^2] (MuJoCo's default value)."""
SEGMENTS = 11
"""Rigid segments of the bridge chain (odd: one is centred at midspan): the
fewest within 1 % of N = 41 on every criterion and shake peak
(benchmarks/segment_convergence.py, bound kept by tests/test_segments.py);
tests/test_beam.py checks it against Euler-Bernoulli theory."""
SECTION_WIDTH_M = 0.010
"""Bar width (horizontal, across the span) [m]: the spec's plausible 10 x 12 mm bar."""
SECTION_HEIGHT_M = 0.012
"""Bar height (vertical) [m]: converts curvature to surface strain, eps = kappa*h/2."""
TIMESTEP_S = 2.0e-4
"""Integration timestep [s] of MuJoCo's ``discrete`` integrator, one step per
sample at :data:`SAMPLE_RATE_HZ`. Chosen by measurement:
benchmarks/timestep_convergence.py and tests/test_shake.py; the figures are in
docs/identification.md (timestep, integrator and solver)."""
SAMPLE_RATE_HZ = 5000.0
"""Default recording sample rate of the channels [Hz]: every step (the
accelerometer model, :func:`crane_mj.paper.criteria.accelerometer`, needs at
least ``criteria.MIN_SAMPLE_RATE_HZ``)."""
ACCELEROMETER_CUTOFF_HZ = 50.0
"""Cutoff of the accelerometer channels' low-pass (zero-phase 4th-order
Butterworth, :func:`crane_mj.paper.criteria.accelerometer`) [Hz]. Chosen: a typical
bandwidth of a rig accelerometer and its conditioning; identical for every
variant and solver."""
CORD_REST_LENGTH_M = 0.30
"""Natural (unstretched) length of the suspension cord [m]: how far the weight
rises from the unloaded cord before its top strikes the trolley's hanger. The
paper gives the cord's elongations, not its length; a rubber cord whose force
plateaus at 68-71 N between 82 and 142 mm of elongation works at roughly
30-50 % strain, which makes 0.3 m plausible. Its effect on the strong shakes is
measured by benchmarks/extremes_sensitivity.py."""
FLOOR_Z_M = -0.85
"""Height of the floor, where the foundation plate the hook's thread is tied to
lies, below the bridge's unloaded axis [m]: the lowest the weight can fall."""
GUIDE_ROPE_TOP_Z_M = 0.45
"""Height of the guide ropes' top and their crossbar above the bridge's
unloaded axis [m]: the crossbar stops the trolley's frame from above."""
WEIGHT_IMPACT_RESTITUTION = 0.5
"""Coefficient of restitution of the weight's strikes on the trolley's hanger
and on the foundation: steel parts striking through bolted brackets rebound
with 0.3-0.8; the middle of that range. tests/test_impacts.py measures it in
the model; benchmarks/extremes_sensitivity.py measures its effect."""
WEIGHT_IMPACT_DURATION_S = 2.0e-3
"""Duration of one of the weight's strikes [s]: steel through bolted brackets
meets for a few ms; 2 ms spans 10 steps of :data:`TIMESTEP_S`, enough to
resolve the contact's half period. tests/test_impacts.py measures both."""
GUARD_PENETRATION_M = 0.0075
"""The deepest allowed interpenetration of any two bodies [m]: half the hanger's
thickness, beyond which the weight is on its way through the trolley; above the
soft strikes' own compression at the campaigns' intensities (docs/model.md,
benchmarks/extremes_fema.py)."""
WHEEL_RADIUS_M = 0.015
"""Radius of the trolley's contact wheel (a sphere geom) [m]; geometry only."""

