"""Writes the model files ``models/crane_rig.xml`` and ``models/scene.xml`` from the parameters.

The committed files are generated, so every number in them comes from
:mod:`crane_mj.rig.params` (the paper's rig, :data:`crane_mj.rig.rigparams.PAPER`);
``tests/test_model_file.py`` fails when they are stale. Regenerate with
``python -m crane_mj.rig.generator``. This module computes what the text needs
(the contact's calibrated solrefs, the weight's strikes' solref, the
keyframes) and :mod:`crane_mj.rig.mjcf_text` writes it; ``docs/model.md``
describes the model. Every function takes the rig's parameters (default: the
paper's, the committed files): :func:`write` puts another rig (a lab's, or
another segment count) in a directory of its own. Units: SI. Entry points:
:data:`SCENE_PATH`, :func:`build`, :func:`write`, :func:`main`.
"""

from __future__ import annotations

import cmath
import math
import sys
import textwrap
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from crane_mj.common.errors import CraneError
from crane_mj.rig import callback, identify, mjcf_bodies, mjcf_text, variants
from crane_mj.rig.rigparams import PAPER, RigParams

MODELS_DIR = Path(str(resources.files("crane_mj.models")))
"""The model files: the repository's ``models/``, shipped as the package ``crane_mj.models``."""
RIG_PATH = MODELS_DIR / "crane_rig.xml"
"""The rig alone (no floor, no light)."""
SCENE_PATH = MODELS_DIR / "scene.xml"
"""The rig on a floor, lit and framed for a viewer: the model every command loads."""
MODEL_FILES = (RIG_PATH, SCENE_PATH)
"""Every model file (the scene includes the rig)."""
MIN_SEGMENTS = 5
"""The fewest bridge segments of a rig: each quarter-span strain gauge reads the
interior hinges either side of it (three segments put a gauge between the pin
and the first hinge)."""


def check_segments(segments: int) -> None:
    """Refuse a segment count the rig cannot be built of, with a one-line CraneError.

    Odd, so that one segment is centred at midspan (the trolley's wheel, the
    midspan site, the gap sensors), and at least :data:`MIN_SEGMENTS`.
    """
    if (isinstance(segments, bool) or not isinstance(segments, int)
            or segments < MIN_SEGMENTS or segments % 2 == 0):
        raise CraneError(f"segments: {segments!r}: the bridge needs an odd number of segments, "
                         f"at least {MIN_SEGMENTS} (one centred at midspan, a hinge either side "
                         "of each quarter-span gauge)")


def _held_qpos(model: mujoco.MjModel, rig: RigParams, elongation_m: float,
               tension_n: float) -> np.ndarray:
    """Static held configuration (qpos) of ``rig`` under the cord tension ``tension_n`` [N].

    The chain's exact statics under the trolley's weight plus the tension, the
    wheel pressed in by its load over the contact stiffness, and the weight
    ``elongation_m`` [m] below its unloaded cord position. EI is the one
    identified for the rig's chain.
    """
    load = identify.held_point_load_N(tension_n, rig)
    statics = identify.chain_statics(identify.identified(rig).chain_EI_N_m2, load, rig)
    qpos = np.zeros(model.nq)
    for i, angle in enumerate(statics.hinge_angles):
        name = "pin" if i == 0 else f"bend_{i}"
        qpos[model.joint(name).qposadr[0]] = angle
    qpos[model.joint("roller_x").qposadr[0]] = statics.nodes_x[-1] - rig.span_m
    trolley = -statics.midspan_deflection_m - load / rig.contact_stiffness_N_m
    qpos[model.joint("trolley_z").qposadr[0]] = trolley
    qpos[model.joint("weight_z").qposadr[0]] = trolley - elongation_m
    return qpos


def _keyframes_xml(model: mujoco.MjModel, rig: RigParams) -> str:
    """The ``<keyframe>`` text of ``rig``: the held and the hanging states, for either cord.

    Held: the paper's initial conditions (hook on); hanging: hook off, static.
    """
    law_tension = identify.identified(rig).held_cord_tension_N
    weight_n = rig.weight_mass_kg * rig.gravity_m_s2
    hanging = identify.free_hanging_cord_elongation_m(rig)
    frames = {
        "held_law": _held_qpos(model, rig, rig.held_cord_elongation_law_m, law_tension),
        "held_linear": _held_qpos(model, rig, rig.held_cord_elongation_linear_m, law_tension),
        "hanging_law": _held_qpos(model, rig, hanging, weight_n),
        "hanging_linear": _held_qpos(model, rig, weight_n / rig.cord_linear_N_m, weight_n),
    }
    law = " and ".join(v for v in variants.VARIANTS if variants.get(v).cord_law)
    linear = " and ".join(v for v in variants.VARIANTS if not variants.get(v).cord_law)
    notes = {
        "held_law": f"held (hook on), static: the cord law at "
        f"{rig.held_cord_elongation_law_m * 1e3:g} mm of cord; the {law} variants start here",
        "held_linear": f"held: the same bridge and trolley, the weight at "
        f"{rig.held_cord_elongation_linear_m * 1e3:g} mm of cord; the {linear} variants start "
        "here (the paper's initial state, not static)",
        "hanging_law": "hook off, static under the weight, cord law: the rest before a shake",
        "hanging_linear": "hook off, static under the weight, linear cord: the rest before a shake",
    }
    lines = ["  <!-- qpos in the model's joint order; sets the states crane_mj starts from -->",
             "  <keyframe>"]
    for name, qpos in frames.items():
        lines.append(textwrap.fill(notes[name], 86, initial_indent="    <!-- ",
                                   subsequent_indent="         ", break_on_hyphens=False) + " -->")
        lines.append(f'    <key name="{name}" qpos="{mjcf_bodies.vec(*qpos)}"/>')
    lines.append("  </keyframe>")
    return "\n".join(lines)


def _row_slope(model: mujoco.MjModel, rig: RigParams, row_type: int, eq_active: bool) -> float:
    """Force per unit penetration [N/m] of the one row of ``row_type`` in ``rig``'s held state.

    Evaluated at two wheel positions 1 um apart.
    """
    data = mujoco.MjData(model)
    held = _held_qpos(model, rig, rig.held_cord_elongation_law_m,
                      identify.identified(rig).held_cord_tension_N)
    trolley = model.joint("trolley_z").qposadr[0]
    bilateral = model.equality("bilateral_contact").id
    forces = []
    for shift in (0.0, -1e-6):
        data.qpos[:] = held
        data.qpos[trolley] += shift
        data.eq_active[bilateral] = eq_active
        with callback.suspended():  # the same numbers whether or not a rig is loaded
            mujoco.mj_forward(model, data)
        rows = np.flatnonzero(data.efc_type == row_type)
        if row_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY:
            rows = rows[data.efc_id[rows] == bilateral]
        if len(rows) != 1:
            raise RuntimeError(f"expected one row of type {row_type} when held, found {len(rows)}")
        forces.append(float(data.efc_force[rows[0]]))
    return abs(forces[1] - forces[0]) / 1e-6


def calibrated_solrefs(
    rig: RigParams = PAPER,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Direct-form solrefs (-k, -b) of the trolley contact and the bilateral contact giving C2.

    The bilateral contact is the ``bilateral_contact`` tendon equality.
    MuJoCo scales a direct-form stiffness by the row's effective mass and
    impedance, so k is calibrated by a measurement: on a provisional model
    (k = 1) in the held state, the row's force is evaluated at two wheel
    positions 1 um apart; the slope is the force per unit penetration per
    unit k, and k = C2 / slope (the force law is linear in k). Neither row
    carries damping of its own: the paper's mu acts in parallel, through the
    ``trolley_bridge`` tendon. ``tests/test_rig.py`` measures the resulting
    stiffness of both in a static equilibrium. ``rig``: whose C2 and chain.
    """
    provisional = callback.compile_xml(
        mjcf_text.rig_xml((-1.0, 0.0), (-1.0, 0.0), impact_solref(rig), "", rig))
    contact = _row_slope(provisional, rig, mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS,
                         False)
    provisional.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    bilateral = _row_slope(provisional, rig, mujoco.mjtConstraint.mjCNSTR_EQUALITY, True)
    c2 = rig.contact_stiffness_N_m
    return (-c2 / contact, 0.0), (-c2 / bilateral, 0.0)


def _push_end(zeta: float) -> float:
    """Phase omega_d t [rad] at which a unit-mass spring-damper struck at rest stops pushing.

    Penetration x = exp(-zeta omega t) sin(omega_d t) / omega_d per unit approach
    speed; the push omega^2 x + 2 zeta omega x' falls to zero at this phase.
    """
    s = math.sqrt(1.0 - zeta * zeta)
    return math.pi - math.atan2(2.0 * zeta * s, 1.0 - 2.0 * zeta * zeta)


def _restitution(zeta: float) -> float:
    """Rebound over approach speed of a contact that only pushes, damping ratio ``zeta``."""
    s = math.sqrt(1.0 - zeta * zeta)
    phase = _push_end(zeta)
    return math.exp(-zeta * phase / s) * (zeta / s * math.sin(phase) - math.cos(phase))


def impact_solref(rig: RigParams = PAPER) -> tuple[float, float]:
    """Direct-form solref (-k, -b) of the weight's strikes, per unit effective mass.

    The target strike is a spring-damper (k = omega^2, b = 2 zeta omega) that
    only pushes, as a contact does: it lets go where its push falls to zero,
    before the penetration does. zeta is the damping ratio at which that
    release speed over the approach speed is the rig's
    ``weight_impact_restitution`` (bisection: it falls monotonically from 1 at
    zeta = 0), omega the natural frequency at which the push lasts its
    ``weight_impact_duration_s``.
    MuJoCo's discrete step treats a constraint row implicitly (backward Euler),
    which would damp a strike of a few steps numerically; so the solref is
    the one whose backward-Euler step of the rig's timestep [s] reproduces the
    target's exact motion over that step: eigenvalue (1 - exp(-mu h)) / h for
    the target's eigenvalue mu. ``tests/test_impacts.py`` measures the result.
    """
    lo, hi = 0.0, 0.99
    restitution, timestep_s = rig.weight_impact_restitution, rig.timestep_s
    if not _restitution(hi) < restitution < 1.0:
        raise CraneError(f"weight_impact_restitution = {restitution:g}: outside "
                         f"({_restitution(hi):.3f}, 1) of a pushing spring-damper")
    while hi - lo > 1e-13:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if _restitution(mid) > restitution else (lo, mid)
    zeta = (lo + hi) / 2
    damped = _push_end(zeta) / rig.weight_impact_duration_s  # omega_d [rad/s]
    mu = complex(-zeta * damped / math.sqrt(1.0 - zeta * zeta), damped)
    stepped = (1.0 - cmath.exp(-mu * timestep_s)) / timestep_s
    if stepped.real >= 0.0:  # the step's own dissipation exceeds what the restitution allows
        raise CraneError(
            f"weight_impact_duration_s: a strike of {rig.weight_impact_duration_s * 1e3:g} ms "
            f"with restitution {restitution:g} cannot be represented at a {timestep_s * 1e3:g} ms "
            "step (backward Euler dissipates more); lengthen the strike or shorten the step"
        )
    return -abs(stepped) ** 2, 2.0 * stepped.real


def build_xml(rig: RigParams = PAPER) -> str:
    """The complete MJCF text of ``rig``, its bridge a chain of ``rig.segments`` segments.

    EI, the contact's solrefs and the keyframes are each computed for that chain.
    """
    check_segments(rig.segments)
    contact, bilateral = calibrated_solrefs(rig)
    impact = impact_solref(rig)
    without_keys = callback.compile_xml(mjcf_text.rig_xml(contact, bilateral, impact, "", rig))
    return mjcf_text.rig_xml(contact, bilateral, impact, _keyframes_xml(without_keys, rig), rig)


def build(rig: RigParams = PAPER) -> dict[Path, str]:
    """The text of every model file of ``rig``, by its path in ``models/``: rig and scene."""
    return {RIG_PATH: build_xml(rig), SCENE_PATH: mjcf_text.scene_xml(RIG_PATH.name, rig)}


def write(directory: Path, rig: RigParams = PAPER) -> Path:
    """Write the model files of ``rig`` into ``directory``; the scene's path.

    The files keep their names (the scene includes the rig by name), so a
    directory holds one rig; ``crane_mj.rig.compiled.make_rig`` loads the scene.
    """
    files = build(rig)
    for path, text in files.items():
        (directory / path.name).write_text(text)
    return directory / SCENE_PATH.name


def main() -> None:
    """Write ``models/crane_rig.xml`` and ``models/scene.xml``."""
    write(MODELS_DIR)
    for path in MODEL_FILES:
        print(f"wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
