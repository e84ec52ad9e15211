"""Generator of the rig's MJCF file ``models/crane_rig.xml`` from :mod:`crane_mj.rig.params`.

The committed model file is generated, so every number in it comes from the one
place that holds the parameters; ``tests/test_model_file.py`` fails when the
file is stale. Regenerate with ``python -m crane_mj.rig.generator``.

Geometry (x along the span from the pin, z up, the rig's plane is x-z):

- bridge: a nested chain of ``SEGMENTS`` box bodies on the neutral axis z = 0;
  the first is pinned to the world at x = 0 (a hinge with no stiffness), the
  others hinge on their neighbour with stiffness EI/l; the last one's end is
  tied by an equality ``connect`` to a light roller body that slides along x at
  x = L (a roller support: vertical reaction, no horizontal one);
- trolley: a vertical slide joint (the guide ropes), a sphere "wheel" in a
  one-sided MuJoCo contact pair with the midspan segment's top face;
- weight: slides along x and z (it can swing in the rig's plane), hung from
  the trolley by the spatial tendon ``cord``; the cord law acts through the
  actuator ``cord_law`` whose bias is computed by a MuJoCo callback
  (:mod:`crane_mj.rig.callback`);
- dampers mu: tendons ``damper_ground`` (midspan to ground) and
  ``trolley_bridge`` (trolley to midspan), and the cord tendon's damping;
- bilateral contact of the variants whose trolley cannot lift off: the soft
  tendon equality ``bilateral_contact`` holding ``trolley_bridge`` at its
  touching length with the stiffness C2 (inactive in the file);
- hook: a joint equality holding ``weight_z`` at the held position.

Solver: MuJoCo's ``discrete`` integrator with PGS. The hinge springs sit on
the joint diagonals and are integrated implicitly (stable at any step), and so
are the constraint rows (contact, supports, hook, bilateral contact); PGS
leaves the tendon dampers and the cord callback explicit, which their slow
rates (mu / m, at most 200 1/s on the midspan) allow, and halves the cost of
a step against Newton's matrix-free metric (benchmarks/drop_speed.py).

All joint positions are zero in the unloaded configuration: straight bridge,
wheel just touching the bridge, cord at its natural length, gravity off.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np

from crane_mj.rig import callback, cord, identify
from crane_mj.rig import params as P

MODEL_PATH = Path(__file__).resolve().parent.parent.parent / "models" / "crane_rig.xml"

CORD_OFFSET_Y_M = 0.035
"""The cord and the weight hang beside the bar, offset across the rig's plane [m]."""
ROPE_OFFSET_X_M = 0.06
"""Guide ropes stand this far either side of midspan [m]."""
FLOOR_Z_M = -0.85
"""Floor level [m]."""
DAMPER_LEVER_M = 1.0
"""Length of the bridge-to-ground damper tendon [m]: long, so that the midspan's
few mm of horizontal travel tilts it by under 0.5 degree (its action stays vertical)."""
CONTACT_LEVER_M = 1000.0
"""Length of the trolley-bridge tendon [m] (the damper mu, and the bilateral
contact spring of the variants whose trolley cannot lift off). Its length
changes by dx^2/(2 lever) with the midspan's horizontal travel dx (about 4 mm
in the held state): 8 nm, 0.08 N at C2, so it acts as a vertical spring."""
SUPPORT_SOLREF = (2.0e-4, 1.0)
"""Time constant [s] and damping ratio of the roller and hook equality constraints:
stiff enough that the support settles by micrometres under the held load."""
CONTACT_IMPEDANCE = 1.0e-3
"""Constant solimp impedance d of the trolley contact. With d small the soft
contact is a penalty spring: static stiffness k/R exactly, and the external-force
leak of MuJoCo's soft constraint is of order d (0.1%)."""
ROLLER_MASS_KG = 0.01
"""Mass of the roller carriage that slides along x [kg]."""


def _f(x: float) -> str:
    return f"{x:.12g}"


def _vec(*xs: float) -> str:
    return " ".join(_f(x) for x in xs)


def _xml(contact_solref: tuple[float, float], bilateral_solref: tuple[float, float],
         keyframes: str) -> str:
    ident = identify.identified()
    n = P.SEGMENTS
    seg = P.SPAN_M / n
    gauge_custom: list[str] = []
    half_b, half_h = P.SECTION_WIDTH_M / 2, P.SECTION_HEIGHT_M / 2
    k_hinge = ident.EI_N_m2 / seg
    mid = n // 2
    r = P.WHEEL_RADIUS_M
    top = half_h + r  # trolley origin (wheel centre) in the unloaded configuration
    cord_top_z = 0.0
    weight_top_z = top + cord_top_z - P.CORD_REST_LENGTH_M
    weight_half = 0.04
    ys = CORD_OFFSET_Y_M

    gauge_lines = []
    for g, x_gauge in ((1, P.SPAN_M / 4), (2, 3 * P.SPAN_M / 4)):
        left = int(x_gauge // seg)  # hinge bend_j sits at x = j * seg
        weight_right = x_gauge / seg - left
        gauge_lines += [
            f'    <jointpos name="gauge{g}_left" joint="bend_{left}"/>',
            f'    <jointpos name="gauge{g}_right" joint="bend_{left + 1}"/>',
        ]
        gauge_custom.append(f'    <numeric name="gauge{g}_weight" data="{_f(weight_right)}"/>')
    gauges = "\n".join(gauge_lines)
    bodies: list[str] = []
    indent = "    "
    for i in range(n):
        pad = indent * (i + 2)
        pos = "0 0 0" if i == 0 else _vec(seg, 0, 0)
        joint = (
            '<joint name="pin" type="hinge" axis="0 1 0"/>'
            if i == 0
            else f'<joint name="bend_{i}" class="bend"/>'
        )
        lines = [
            f'{pad}<body name="seg_{i}" pos="{pos}">',
            f"{pad}  {joint}",
            f'{pad}  <geom name="seg_{i}" class="segment" pos="{_vec(seg / 2, 0, 0)}"/>',
        ]
        if i == mid:
            lines += [
                f'{pad}  <site name="midspan" pos="{_vec(seg / 2, 0, 0)}" size="0.004"/>',
                f'{pad}  <site name="midspan_top" pos="{_vec(seg / 2, 0, half_h)}" size="0.002"/>',
            ]
        if i == n - 1:
            lines.append(f'{pad}  <site name="roller_end" pos="{_vec(seg, 0, 0)}" size="0.003"/>')
        bodies.append("\n".join(lines))
    closing = "\n".join(f"{indent * (i + 2)}</body>" for i in reversed(range(n)))
    chain = "\n".join(bodies) + "\n" + closing

    # biasprm of the cord actuator: rest length, mode (1: law, slack), the law's
    # constants, the linear cord's stiffness (see crane_mj.rig.callback)
    bias = _vec(
        P.CORD_REST_LENGTH_M, 1, P.CORD_A_N_M, P.CORD_B_N_M, P.CORD_C_1_M, P.CORD_D_M,
        P.CORD_C3_N_M, P.CORD_LINEAR_N_M,
    )
    ropes = "\n".join(
        f'    <geom name="guide_rope_{j}" class="visual" type="cylinder" size="0.0015"'
        f' fromto="{_vec(P.SPAN_M / 2 + sx, ys * sy, FLOOR_Z_M)} '
        f'{_vec(P.SPAN_M / 2 + sx, ys * sy, 0.45)}" rgba="0.8 0.8 0.7 1"/>'
        for j, (sx, sy) in enumerate([(-ROPE_OFFSET_X_M, 1), (ROPE_OFFSET_X_M, 1)])
    )
    return f"""<!-- Generated by crane_mj/rig/generator.py from crane_mj/rig/params.py: do not edit.
     Regenerate with: python -m crane_mj.rig.generator -->
<mujoco model="crane_rig">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{_f(P.TIMESTEP_S)}" gravity="0 0 {_f(-P.GRAVITY_M_S2)}" integrator="discrete"
          solver="PGS" cone="pyramidal">
    <flag autoreset="disable"/>
  </option>
  <size memory="1M"/>
  <custom>
    <numeric name="segments" data="{n}"/>
    <numeric name="segment_length" data="{_f(seg)}"/>
    <numeric name="section_height" data="{_f(P.SECTION_HEIGHT_M)}"/>
    <numeric name="EI" data="{_f(ident.EI_N_m2)}"/>
    <numeric name="cord_rest_length" data="{_f(P.CORD_REST_LENGTH_M)}"/>
    <numeric name="contact_stiffness" data="{_f(P.CONTACT_STIFFNESS_N_M)}"/>
{chr(10).join(gauge_custom)}
  </custom>
  <default>
    <geom contype="0" conaffinity="0" density="0"/>
    <default class="segment">
      <geom type="box" size="{_vec(seg / 2, half_b, half_h)}" mass="{_f(P.BRIDGE_MASS_KG / n)}"
            rgba="0.55 0.6 0.7 1"/>
    </default>
    <default class="bend">
      <joint type="hinge" axis="0 1 0" stiffness="{_f(k_hinge)}"/>
    </default>
    <default class="visual">
      <geom group="1"/>
    </default>
  </default>
  <worldbody>
    <light pos="{_vec(P.SPAN_M / 2, -2, 2)}" dir="0 1 -1"/>
    <geom name="floor" class="visual" type="plane" pos="{_vec(P.SPAN_M / 2, 0, FLOOR_Z_M)}"
          size="1.2 0.5 0.01" rgba="0.35 0.35 0.35 1"/>
    <geom name="pin_support" class="visual" type="box" pos="{_vec(0, 0, (FLOOR_Z_M - half_h) / 2)}"
          size="{_vec(0.02, 0.03, (-FLOOR_Z_M - half_h) / 2)}" rgba="0.3 0.3 0.35 1"/>
    <geom name="roller_support" class="visual" type="box"
          pos="{_vec(P.SPAN_M, 0, (FLOOR_Z_M - half_h - 0.02) / 2)}"
          size="{_vec(0.02, 0.03, (-FLOOR_Z_M - half_h - 0.02) / 2)}" rgba="0.3 0.3 0.35 1"/>
{ropes}
    <site name="ground_anchor" pos="{_vec(P.SPAN_M / 2, 0, -DAMPER_LEVER_M)}" size="0.003"/>
{chain}
    <body name="roller" pos="{_vec(P.SPAN_M, 0, 0)}">
      <joint name="roller" type="slide" axis="1 0 0"/>
      <geom name="roller" class="visual" type="cylinder" size="{_vec(0.01, 0.02)}"
            euler="1.5708 0 0" pos="{_vec(0, 0, -half_h - 0.01)}" mass="{_f(ROLLER_MASS_KG)}"
            rgba="0.3 0.3 0.35 1"/>
    </body>
    <body name="trolley" pos="{_vec(P.SPAN_M / 2, 0, top)}">
      <joint name="trolley_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0.02" mass="{_f(P.TROLLEY_MASS_KG)}" diaginertia="0.002 0.002 0.002"/>
      <geom name="wheel" type="sphere" size="{_f(r)}" contype="1" conaffinity="1"
            rgba="0.2 0.2 0.2 1"/>
      <geom name="trolley_frame" class="visual" type="box" pos="0 0 0.035" size="0.08 0.05 0.02"
            rgba="0.85 0.55 0.15 1"/>
      <site name="trolley_acc" pos="0 0 0.035" size="0.006"/>
      <site name="wheel_touch" pos="0 0 0" size="{_f(1.3 * r)}"/>
      <site name="cord_top" pos="{_vec(0, ys, cord_top_z)}" size="0.003"/>
      <site name="lever_top" pos="{_vec(0, 0, CONTACT_LEVER_M)}" size="0.003"/>
    </body>
    <body name="weight" pos="{_vec(P.SPAN_M / 2, ys, weight_top_z - weight_half)}">
      <joint name="weight_x" type="slide" axis="1 0 0"/>
      <joint name="weight_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(P.WEIGHT_MASS_KG)}" diaginertia="0.003 0.003 0.003"/>
      <geom name="weight" class="visual" type="cylinder" size="{_vec(0.035, weight_half)}"
            rgba="0.7 0.25 0.2 1"/>
      <site name="weight_acc" pos="0 0 0" size="0.006"/>
      <site name="cord_bottom" pos="{_vec(0, 0, weight_half)}" size="0.003"/>
    </body>
  </worldbody>
  <contact>
    <pair name="trolley_contact" geom1="wheel" geom2="seg_{mid}" condim="1"
          solref="{_vec(*contact_solref)}"
          solimp="{_vec(CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.001, 0.5, 2)}"/>
  </contact>
  <equality>
    <connect name="roller_support" body1="seg_{n - 1}" body2="roller" anchor="{_vec(seg, 0, 0)}"
             solref="{_vec(*SUPPORT_SOLREF)}"/>
    <joint name="hook" joint1="weight_z" polycoef="0 0 0 0 0" solref="{_vec(*SUPPORT_SOLREF)}"/>
    <tendon name="bilateral_contact" tendon1="trolley_bridge" polycoef="0 0 0 0 0"
            active="false" solref="{_vec(*bilateral_solref)}"
            solimp="{_vec(CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.001, 0.5, 2)}"/>
  </equality>
  <tendon>
    <spatial name="cord" damping="{_f(P.DAMPING_KG_S)}" width="0.002" rgba="0.9 0.9 0.2 1">
      <site site="cord_top"/>
      <site site="cord_bottom"/>
    </spatial>
    <spatial name="damper_ground" damping="{_f(P.DAMPING_KG_S)}" rgba="0 0 0 0">
      <site site="ground_anchor"/>
      <site site="midspan"/>
    </spatial>
    <spatial name="trolley_bridge" damping="{_f(P.DAMPING_KG_S)}" rgba="0 0 0 0">
      <site site="midspan_top"/>
      <site site="lever_top"/>
    </spatial>
  </tendon>
  <actuator>
    <general name="cord_law" tendon="cord" gaintype="fixed" gainprm="0" biastype="user"
             biasprm="{bias}"/>
  </actuator>
  <sensor>
    <accelerometer name="trolley_acc" site="trolley_acc"/>
    <accelerometer name="weight_acc" site="weight_acc"/>
    <touch name="contact_force" site="wheel_touch"/>
    <framepos name="midspan_pos" objtype="site" objname="midspan"/>
    <jointpos name="trolley_z" joint="trolley_z"/>
    <jointpos name="weight_z" joint="weight_z"/>
    <jointpos name="weight_x" joint="weight_x"/>
    <tendonpos name="cord_length" tendon="cord"/>
    <tendonpos name="trolley_bridge_length" tendon="trolley_bridge"/>
{gauges}
  </sensor>
{keyframes}
</mujoco>
"""


def _held_qpos(model: mujoco.MjModel, elongation_m: float, tension_n: float) -> np.ndarray:
    """Static held configuration: the chain's exact statics under the trolley's
    weight plus ``tension_n``, the wheel pressed in by its load over the contact
    stiffness, and the weight ``elongation_m`` below its unloaded cord position.
    """
    ident = identify.identified()
    load = identify.held_point_load_N(tension_n)
    statics = identify.chain_statics(ident.EI_N_m2, load)
    qpos = np.zeros(model.nq)
    for i, angle in enumerate(statics.hinge_angles):
        name = "pin" if i == 0 else f"bend_{i}"
        qpos[model.joint(name).qposadr[0]] = angle
    qpos[model.joint("roller").qposadr[0]] = statics.nodes_x[-1] - P.SPAN_M
    trolley = -statics.midspan_deflection_m - load / P.CONTACT_STIFFNESS_N_M
    qpos[model.joint("trolley_z").qposadr[0]] = trolley
    qpos[model.joint("weight_z").qposadr[0]] = trolley - elongation_m
    return qpos


def _keyframes_xml(model: mujoco.MjModel) -> str:
    """Keyframes: ``held_law`` (cord law, 142.3 mm, static), ``held_linear`` (the
    paper's ICs of the linear-cord models: the same bridge, 118.9 mm of cord), and
    ``hanging_law``/``hanging_linear`` (hook off, static, for shake tests).
    """
    law_tension = float(cord.tension(P.HELD_CORD_ELONGATION_LAW_M))
    weight_n = P.WEIGHT_MASS_KG * P.GRAVITY_M_S2
    frames = {
        "held_law": _held_qpos(model, P.HELD_CORD_ELONGATION_LAW_M, law_tension),
        "held_linear": _held_qpos(model, P.HELD_CORD_ELONGATION_LINEAR_M, law_tension),
        "hanging_law": _held_qpos(model, identify.free_hanging_cord_elongation_m(), weight_n),
        "hanging_linear": _held_qpos(model, weight_n / P.CORD_LINEAR_N_M, weight_n),
    }
    lines = ["  <keyframe>"]
    for name, qpos in frames.items():
        lines.append(f'    <key name="{name}" qpos="{_vec(*qpos)}"/>')
    lines.append("  </keyframe>")
    return "\n".join(lines)


def _row_slope(model: mujoco.MjModel, row_type: int, eq_active: bool) -> float:
    """Force per unit penetration [N/m] of the one constraint row of ``row_type``
    in the held state, by evaluating it at two wheel positions 1 um apart.
    """
    data = mujoco.MjData(model)
    held = _held_qpos(
        model, P.HELD_CORD_ELONGATION_LAW_M, float(cord.tension(P.HELD_CORD_ELONGATION_LAW_M))
    )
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


def calibrated_solrefs() -> tuple[tuple[float, float], tuple[float, float]]:
    """Direct-form solrefs (-k, -b) of the one-sided trolley contact and of the
    bilateral contact (the ``bilateral_contact`` tendon equality) giving C2.

    MuJoCo scales a direct-form stiffness by the row's effective mass and
    impedance, so k is calibrated by a measurement: on a provisional model
    (k = 1) in the held state, the row's force is evaluated at two wheel
    positions 1 um apart; the slope is the force per unit penetration per
    unit k, and k = C2 / slope (the force law is linear in k). Neither row
    carries damping of its own: the paper's mu acts in parallel, through the
    ``trolley_bridge`` tendon. ``tests/test_rig.py`` measures the resulting
    stiffness of both in a static equilibrium.
    """
    provisional = callback.compile_xml(_xml((-1.0, 0.0), (-1.0, 0.0), ""))
    contact = _row_slope(provisional, mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS, False)
    provisional.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    bilateral = _row_slope(provisional, mujoco.mjtConstraint.mjCNSTR_EQUALITY, True)
    return (-P.CONTACT_STIFFNESS_N_M / contact, 0.0), (-P.CONTACT_STIFFNESS_N_M / bilateral, 0.0)


def build_xml() -> str:
    """The complete MJCF text of the rig."""
    contact, bilateral = calibrated_solrefs()
    without_keys = callback.compile_xml(_xml(contact, bilateral, ""))
    return _xml(contact, bilateral, _keyframes_xml(without_keys))


def main() -> None:
    """Write ``models/crane_rig.xml``."""
    MODEL_PATH.parent.mkdir(parents=True, exist_ok=True)
    MODEL_PATH.write_text(build_xml())
    print(f"wrote {MODEL_PATH}", file=sys.stderr)


if __name__ == "__main__":
    main()
