"""The rig's ``<worldbody>`` as MJCF text: its bodies, joints, geoms and sites.

The bridge chain, the supports, the guide ropes, the foundation plate, the
roller, the trolley with its wheel, frame and hanger, and the weight, in the
unloaded configuration (every joint at zero). Units: SI (m, kg). Entry points:
:func:`worldbody_xml`, and :func:`num` and :func:`vec`, the number format of
every MJCF text. ``docs/model.md`` describes the geometry.
"""

from __future__ import annotations

from crane_mj.rig.rigparams import RigParams

CORD_OFFSET_Y_M = 0.045
"""The cord and the weight hang beside the bar, offset across the rig's plane [m]:
the weight clears the bar and the wheel. No cord length depends on it."""
WEIGHT_RADIUS_M = 0.025
"""Radius of the weight's cylinder [m]."""
WEIGHT_HALF_HEIGHT_M = 0.04
"""Half height of the weight's cylinder [m]."""
HANGER_HALF_SIZE_M = (0.035, 0.028, 0.0075)
"""Half sizes (x, y, z) of the trolley's hanger, the bracket the cord hangs from,
centred on the cord, its underside at the cord's top end [m]: it spans the
weight's top face and reaches up to the trolley's frame."""
FRAME_Z_M = 0.035
"""Height of the trolley frame's centre above the wheel's centre [m]."""
FRAME_HALF_SIZE_M = (0.08, 0.05, 0.02)
"""Half sizes (x, y, z) of the trolley's frame [m]."""
ROPE_OFFSET_X_M = 0.06
"""Guide ropes stand this far either side of midspan [m]."""
ROPE_OFFSET_Y_M = -0.035
"""The guide ropes stand on the other side of the bar from the cord [m]."""
CROSSBAR_HALF_M = 0.004
"""Half height and half width of the square bar joining the guide ropes' tops [m]."""
FOUNDATION_HALF_SIZE_M = (0.08, 0.05, 0.005)
"""Half sizes of the foundation plate lying on the floor under the weight [m]."""
IMPACT_IMPEDANCE = 0.95
"""Constant solimp impedance d of the weight's strikes and of the trolley's stop
at the crossbar: MuJoCo applies a direct solref at this d as written."""
DAMPER_LEVER_M = 1.0
"""Length of the bridge-to-ground damper tendon [m]: long, so that the midspan's
few mm of horizontal travel tilts it by under 0.5 degree (its action stays vertical)."""
CONTACT_LEVER_M = 1000.0
"""Length of the trolley-bridge tendon [m] (the damper mu, and the bilateral
contact spring of the variants whose trolley cannot lift off). Its length
changes by dx^2/(2 lever) with the midspan's horizontal travel dx (about 4 mm
in the held state): 8 nm, 0.08 N at C2, so it acts as a vertical spring."""
ROLLER_MASS_KG = 0.01
"""Mass of the roller carriage that slides along x [kg]."""


def num(x: float) -> str:
    """A number as MJCF text: 12 significant digits."""
    return f"{x:.12g}"


def vec(*xs: float) -> str:
    """Numbers as an MJCF vector."""
    return " ".join(num(x) for x in xs)


def impact_solimp() -> str:
    """The solimp of the weight's strikes: the constant impedance :data:`IMPACT_IMPEDANCE`."""
    return vec(IMPACT_IMPEDANCE, IMPACT_IMPEDANCE, 0.001, 0.5, 2)


def _chain_xml(rig: RigParams) -> str:
    """The bridge: the rig's segments as nested bodies, each on the last, seg_0 on a pin."""
    n = rig.segments
    seg = rig.span_m / n
    bodies: list[str] = []
    for i in range(n):
        pad = "  " * (i + 2)
        pos = "0 0 0" if i == 0 else vec(seg, 0, 0)
        joint = (
            '<joint name="pin" type="hinge" axis="0 1 0"/>'
            if i == 0
            else f'<joint name="bend_{i}" class="bend"/>'
        )
        centre = vec(seg / 2, 0, 0)
        lines = [
            f'{pad}<body name="seg_{i}" pos="{pos}">',
            f"{pad}  {joint}",
            f'{pad}  <geom name="seg_{i}_collision" class="segment_collision" pos="{centre}"/>',
        ]
        if i == n // 2:
            lines += [
                f'{pad}  <site name="midspan_site" pos="{centre}" size="0.004"/>',
                f'{pad}  <site name="midspan_top_site"'
                f' pos="{vec(seg / 2, 0, rig.section_height_m / 2)}" size="0.002"/>',
            ]
        if i == n - 1:
            lines.append(f'{pad}  <site name="roller_end_site" pos="{vec(seg, 0, 0)}"'
                         ' size="0.003"/>')
        bodies.append("\n".join(lines))
    closing = "\n".join(f"{'  ' * (i + 2)}</body>" for i in reversed(range(n)))
    return "\n".join(bodies) + "\n" + closing


def _ropes_xml(crossbar_z: float, rig: RigParams) -> str:
    """The guide ropes (visual), floor to top, and their crossbar centred at ``crossbar_z`` [m]."""
    xs = (rig.span_m / 2 - ROPE_OFFSET_X_M, rig.span_m / 2 + ROPE_OFFSET_X_M)
    y = ROPE_OFFSET_Y_M
    ropes = [
        f'    <geom name="guide_rope_{j}_visual" class="visual" type="cylinder" size="0.0015"\n'
        f'          fromto="{vec(x, y, rig.floor_z_m)} {vec(x, y, rig.guide_rope_top_z_m)}"'
        ' material="rope"/>'
        for j, x in enumerate(xs)
    ]
    crossbar = (f'    <geom name="guide_crossbar_visual" class="visual" type="box"'
                f' pos="{vec(rig.span_m / 2, y, crossbar_z)}"\n'
                f'          size="{vec(ROPE_OFFSET_X_M + 0.01, CROSSBAR_HALF_M, CROSSBAR_HALF_M)}"'
                ' material="dark_steel"/>')
    return "\n".join([*ropes, crossbar])


def worldbody_xml(impact_solref: tuple[float, float], rig: RigParams) -> str:
    """The ``<worldbody>`` text of ``rig``.

    ``impact_solref``: the direct solref of the trolley's stop.
    """
    half_h = rig.section_height_m / 2
    r = rig.wheel_radius_m
    top = half_h + r  # trolley origin (wheel centre) in the unloaded configuration
    ys = CORD_OFFSET_Y_M
    weight_half = WEIGHT_HALF_HEIGHT_M
    weight_top_z = top - rig.cord_rest_length_m  # the cord's top end is the trolley's origin
    frame_top = top + FRAME_Z_M + FRAME_HALF_SIZE_M[2]  # the trolley frame's top, unloaded
    crossbar_z = rig.guide_rope_top_z_m - CROSSBAR_HALF_M  # the crossbar's centre
    # trolley_z's travel: up to the frame's top meeting the crossbar's underside;
    # down to the wheel at the floor, never reached (the bridge holds it)
    trolley_range = vec(rig.floor_z_m - top, crossbar_z - CROSSBAR_HALF_M - frame_top)
    frame = f'pos="{vec(0, 0, FRAME_Z_M)}" size="{vec(*FRAME_HALF_SIZE_M)}"'
    hanger = f'pos="{vec(0, ys, HANGER_HALF_SIZE_M[2])}" size="{vec(*HANGER_HALF_SIZE_M)}"'
    weight_size = vec(WEIGHT_RADIUS_M, weight_half)
    impact_site = vec(WEIGHT_RADIUS_M + 0.002, WEIGHT_RADIUS_M + 0.002, weight_half + 0.002)
    foundation = (f'pos="{vec(rig.span_m / 2, ys, rig.floor_z_m + FOUNDATION_HALF_SIZE_M[2])}" '
                  f'size="{vec(*FOUNDATION_HALF_SIZE_M)}"')
    pin_half = (-rig.floor_z_m - half_h) / 2  # the supports' half heights, floor to bar
    roller_half = pin_half - 0.01
    roller_pos = vec(rig.span_m, 0, rig.floor_z_m + roller_half)
    return f"""  <worldbody>
    <geom name="pin_support_visual" class="visual" type="box" pos="{vec(0, 0, -half_h - pin_half)}"
          size="{vec(0.02, 0.03, pin_half)}" material="dark_steel"/>
    <geom name="roller_support_visual" class="visual" type="box"
          pos="{roller_pos}" size="{vec(0.02, 0.03, roller_half)}"
          material="dark_steel"/>
{_ropes_xml(crossbar_z, rig)}
    <!-- the foundation plate on the floor, under the weight: the hook's thread is
         tied to it, and the weight strikes it if it falls that far -->
    <geom name="foundation_collision" class="collision" type="box"
          {foundation} material="dark_steel"/>
    <!-- the ground end of the damper_ground tendon, {num(DAMPER_LEVER_M)} m below midspan -->
    <site name="ground_anchor_site" pos="{vec(rig.span_m / 2, 0, -DAMPER_LEVER_M)}" size="0.003"/>
{_chain_xml(rig)}
    <body name="roller" pos="{vec(rig.span_m, 0, 0)}">
      <joint name="roller_x" type="slide" axis="1 0 0"/>
      <!-- the roller carriage: its mass is this geom's -->
      <geom name="roller_visual" class="visual" type="cylinder" size="{vec(0.01, 0.02)}"
            euler="1.5708 0 0" pos="{vec(0, 0, -half_h - 0.01)}" mass="{num(ROLLER_MASS_KG)}"
            material="dark_steel"/>
    </body>
    <body name="trolley" pos="{vec(rig.span_m / 2, 0, top)}">
      <!-- its range stops the frame's top at the guide ropes' crossbar (a limit
           adds a constraint row only when reached), struck like the weight's
           strikes; the bridge bounds it from below -->
      <joint name="trolley_z" type="slide" axis="0 0 1" range="{trolley_range}"
             solreflimit="{vec(*impact_solref)}" solimplimit="{impact_solimp()}"/>
      <!-- slide joints only: the rotational inertia is never used -->
      <inertial pos="0 0 0.02" mass="{num(rig.trolley_mass_kg)}" diaginertia="0.002 0.002 0.002"/>
      <geom name="wheel_collision" class="collision" type="sphere" size="{num(r)}"
            material="rubber"/>
      <!-- the frame, massless: the weight strikes it when it swings past the hanger -->
      <geom name="trolley_frame_collision" class="collision" type="box" {frame}
            material="trolley_paint"/>
      <!-- the hanger, the bracket under the frame the cord hangs from: massless,
           its underside at the cord's top end, so the weight's top strikes it
           when the cord's length reaches zero -->
      <geom name="hanger_collision" class="collision" type="box"
            {hanger} material="dark_steel"/>
      <!-- the touch sensor sums the normal force of the trolley's contacts inside
           this sphere: the wheel's (a little larger than the wheel), not the
           hanger's, which lie beyond it -->
      <site name="wheel_touch_site" pos="0 0 0" size="{num(1.1 * r)}"/>
      <site name="cord_top_site" pos="{vec(0, ys, 0)}" size="0.003"/>
      <!-- the top end of the trolley_bridge tendon, {num(CONTACT_LEVER_M)} m above the wheel -->
      <site name="lever_top_site" pos="{vec(0, 0, CONTACT_LEVER_M)}" size="0.003"/>
    </body>
    <body name="weight" pos="{vec(rig.span_m / 2, ys, weight_top_z - weight_half)}">
      <joint name="weight_x" type="slide" axis="1 0 0"/>
      <joint name="weight_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{num(rig.weight_mass_kg)}" diaginertia="0.003 0.003 0.003"/>
      <geom name="weight_collision" class="collision" type="cylinder" size="{weight_size}"
            material="weight_paint"/>
      <!-- the weight_impact touch sensor's volume: the cylinder with 2 mm to spare -->
      <site name="weight_impact_site" type="box" size="{impact_site}"/>
      <site name="cord_bottom_site" pos="{vec(0, 0, weight_half)}" size="0.003"/>
    </body>
  </worldbody>"""
