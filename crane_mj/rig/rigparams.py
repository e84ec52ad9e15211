"""The rig's physical parameters as one value: the paper's rig, or a lab's own.

:class:`RigParams` holds every parameter a rig file (``--rig FILE``,
:mod:`crane_mj.rig.rigfile`) may set, in SI units, with its unit, source and
physical range as field metadata. Its defaults are the constants of
:mod:`crane_mj.rig.params` (:data:`PAPER`). The bridge's stiffness is given
either as the held state's midspan deflection it is identified from (the
paper's way) or directly as EI; exactly one of the two is set. A generated model
carries its parameters (:func:`to_text`, :func:`of_model`), so a compiled rig
knows what it was built from.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import mujoco

from crane_mj.rig import params as P

MODEL_TEXT = "rig_params"
"""Name of the model's ``<custom><text>`` element holding its parameters."""


@dataclass(frozen=True)
class Spec:
    """A parameter's unit, source, allowed range [low, high] and short note."""

    unit: str
    source: str
    low: float
    high: float
    note: str
    low_open: bool = False
    """The range excludes ``low`` (a value that must be positive)."""


def _f(default: float | int | None, unit: str, source: str, low: float, high: float,
       note: str, low_open: bool = False) -> Any:
    return field(default=default,
                 metadata={"spec": Spec(unit, source, low, high, note, low_open)})


@dataclass(frozen=True)
class RigParams:
    """Every physical parameter of a rig [SI units]; the defaults are the paper's rig."""

    span_m: float = _f(P.SPAN_M, "m", "paper", 0.2, 50.0, "pin to roller")
    bridge_mass_kg: float = _f(P.BRIDGE_MASS_KG, "kg", "paper", 0.0, 1e4,
                               "distributed along the span", True)
    trolley_mass_kg: float = _f(P.TROLLEY_MASS_KG, "kg", "paper", 0.0, 1e4,
                                "with accelerometer", True)
    weight_mass_kg: float = _f(P.WEIGHT_MASS_KG, "kg", "paper", 0.0, 1e4,
                               "with accelerometer", True)
    contact_stiffness_N_m: float = _f(P.CONTACT_STIFFNESS_N_M, "N/m", "paper", 1e3, 1e10, "C2")
    damping_kg_s: float = _f(P.DAMPING_KG_S, "kg/s", "paper", 0.0, 1e4,
                             "mu, on each relative velocity")
    cord_a_N_m: float = _f(P.CORD_A_N_M, "N/m", "paper", 0.0, 1e6, "Eq. 1")
    cord_b_N_m: float = _f(P.CORD_B_N_M, "N/m", "paper", 0.0, 1e6, "Eq. 1")
    cord_c_1_m: float = _f(P.CORD_C_1_M, "1/m", "paper", 0.0, 1e4, "Eq. 1")
    cord_d_m: float = _f(P.CORD_D_M, "m", "paper", 0.0, 10.0, "Eq. 1", True)
    cord_C3_N_m: float = _f(P.CORD_C3_N_M, "N/m", "paper", 0.0, 1e6, "Eq. 1", True)
    cord_linear_N_m: float = _f(P.CORD_LINEAR_N_M, "N/m", "paper", 0.0, 1e6,
                                "equivalent linear", True)
    switch_k_1_m: float = _f(P.SWITCH_K_1_M, "1/m", "paper", 1e3, 1e9,
                             "arctan switch sharpness")
    held_bridge_deflection_m: float | None = _f(P.HELD_BRIDGE_DEFLECTION_M, "m", "paper", 0.0,
                                                10.0, "X1(0); EI is identified from it", True)
    EI_N_m2: float | None = _f(None, "N m^2", "file", 0.0, 1e12,
                               "in place of the held deflection", True)
    held_cord_elongation_law_m: float = _f(P.HELD_CORD_ELONGATION_LAW_M, "m", "paper", 0.0,
                                           10.0, "models 2, 4", True)
    held_cord_elongation_linear_m: float = _f(P.HELD_CORD_ELONGATION_LINEAR_M, "m", "paper",
                                              0.0, 10.0, "models 1, 3", True)
    gravity_m_s2: float = _f(P.GRAVITY_M_S2, "m/s^2", "chosen", 0.0, 100.0, "MuJoCo default",
                             True)
    segments: int = _f(P.SEGMENTS, "-", "chosen", 5, 401,
                       "odd; the fewest converged, benchmarks/segment_convergence.py")
    section_width_m: float = _f(P.SECTION_WIDTH_M, "m", "chosen", 0.0, 1.0, "10 x 12 mm bar",
                                True)
    section_height_m: float = _f(P.SECTION_HEIGHT_M, "m", "chosen", 0.0, 1.0,
                                 "strain = curvature h/2", True)
    timestep_s: float = _f(P.TIMESTEP_S, "s", "chosen", 1e-6, 1e-3,
                           "benchmarks/timestep_convergence.py")
    cord_rest_length_m: float = _f(P.CORD_REST_LENGTH_M, "m", "chosen", 0.01, 100.0,
                                   "the weight's free rise to the hanger; "
                                   "benchmarks/extremes_sensitivity.py")
    floor_z_m: float = _f(P.FLOOR_Z_M, "m", "chosen", -100.0, 0.0,
                          "foundation plate: the weight's lowest fall", True)
    guide_rope_top_z_m: float = _f(P.GUIDE_ROPE_TOP_Z_M, "m", "chosen", 0.05, 100.0,
                                   "crossbar: bounds the trolley's upward travel")
    weight_impact_restitution: float = _f(P.WEIGHT_IMPACT_RESTITUTION, "-", "chosen", 0.05,
                                          0.95, "steel through bolted brackets: 0.3-0.8; "
                                          "tests/test_impacts.py")
    weight_impact_duration_s: float = _f(P.WEIGHT_IMPACT_DURATION_S, "s", "chosen", 1e-4, 0.1,
                                         "a few ms, 10 steps; tests/test_impacts.py")
    guard_penetration_m: float = _f(P.GUARD_PENETRATION_M, "m", "chosen", 1e-4, 0.1,
                                    "deepest allowed interpenetration of two bodies")
    wheel_radius_m: float = _f(P.WHEEL_RADIUS_M, "m", "chosen", 1e-3, 1.0, "geometry only")

    def __post_init__(self) -> None:
        """Refuse a rig whose bridge stiffness is given twice or not at all."""
        if (self.held_bridge_deflection_m is None) == (self.EI_N_m2 is None):
            raise ValueError("give exactly one of held_bridge_deflection_m and EI_N_m2")

    def replace(self, **changes: float | int | None) -> RigParams:
        """A copy with ``changes``; setting EI_N_m2 drops the held deflection, and back."""
        if changes.get("EI_N_m2") is not None and "held_bridge_deflection_m" not in changes:
            changes["held_bridge_deflection_m"] = None
        if changes.get("held_bridge_deflection_m") is not None and "EI_N_m2" not in changes:
            changes["EI_N_m2"] = None
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float | int]:
        """The parameters that are set, by key [SI]."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}

    def differs_from_paper(self) -> dict[str, float | int]:
        """The parameters that are not the paper rig's, by key [SI]."""
        paper = PAPER.as_dict()
        return {k: v for k, v in self.as_dict().items() if paper.get(k) != v}


def specs() -> dict[str, Spec]:
    """Each parameter's :class:`Spec`, by key, in the field order."""
    return {f.name: f.metadata["spec"] for f in dataclasses.fields(RigParams)}


PAPER = RigParams()
"""The paper's rig, with this project's chosen values: the default everywhere."""


def to_text(rig: RigParams) -> str:
    """The parameters as the text a model carries: ``key=value`` pairs, exact floats."""
    return " ".join(f"{k}={v!r}" for k, v in rig.as_dict().items())


def from_text(text: str) -> RigParams:
    """The parameters from :func:`to_text`'s text."""
    values: dict[str, float | int | None] = {}
    for pair in text.split():
        key, _, value = pair.partition("=")
        values[key] = int(value) if key == "segments" else float(value)
    values.setdefault("held_bridge_deflection_m", None)
    values.setdefault("EI_N_m2", None)
    missing = [k for k in specs() if k not in values]
    if missing:  # a partial text must not fall back on the paper's values unseen
        raise ValueError(f"no value for {', '.join(missing)}")
    return RigParams(**values)


def of_model(model: mujoco.MjModel) -> RigParams:
    """The parameters a generated model was built from (its ``rig_params`` text)."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, MODEL_TEXT)
    if i < 0:
        raise ValueError(f"the model has no <text name=\"{MODEL_TEXT}\">")
    start = int(model.text_adr[i])
    return from_text(bytes(model.text_data[start:start + int(model.text_size[i]) - 1]).decode())

