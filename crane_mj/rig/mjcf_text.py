"""The MJCF text of the rig and of its scene, from :mod:`crane_mj.rig.params`.

Units: SI (m, kg, s, N). Entry points: :func:`rig_xml` (the rig, given its
solrefs and keyframes, which :mod:`crane_mj.rig.generator` computes) and
:func:`scene_xml`. The model itself is described in ``docs/model.md``.
"""

from __future__ import annotations

from crane_mj.rig import cordlaw, identify, variants
from crane_mj.rig import params as P

CORD_OFFSET_Y_M = 0.045
"""The cord and the weight hang beside the bar, offset across the rig's plane [m]:
the weight clears the bar and the wheel, so it can meet only the hanger above it
and the foundation below. No cord length depends on it."""
WEIGHT_RADIUS_M = 0.025
"""Radius of the weight's cylinder [m]."""
WEIGHT_HALF_HEIGHT_M = 0.04
"""Half height of the weight's cylinder [m]."""
HANGER_HALF_SIZE_M = (0.035, 0.028, 0.0075)
"""Half sizes (x, y, z) of the trolley's hanger, the bracket the cord hangs from,
centred on the cord, its underside at the cord's top end [m]: it spans the
weight's top face, and reaches up to the trolley's frame."""
FRAME_Z_M, FRAME_HALF_SIZE_M = 0.035, (0.08, 0.05, 0.02)
"""Centre height above the wheel's centre and half sizes of the trolley's frame [m]."""
ROPE_OFFSET_X_M = 0.06
"""Guide ropes stand this far either side of midspan [m]."""
ROPE_OFFSET_Y_M = -0.035
"""The guide ropes stand on the other side of the bar from the cord [m]."""
CROSSBAR_RADIUS_M = 0.004
"""Radius of the crossbar joining the guide ropes' tops [m]."""
FOUNDATION_HALF_SIZE_M = (0.08, 0.05, 0.005)
"""Half sizes of the foundation plate lying on the floor under the weight [m]."""
IMPACT_IMPEDANCE = 0.95
"""Constant solimp impedance d of the weight's strikes (and the trolley's stop):
high, so that the strike's spring-damper acts almost undiluted by MuJoCo's
constraint softness."""
DISTANCE_CUTOFF_M = 1.0
"""The distance sensors' range [m]: every gap they read stays under it."""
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
    """A number as MJCF text: 12 significant digits."""
    return f"{x:.12g}"


def vec(*xs: float) -> str:
    """Numbers as an MJCF vector."""
    return " ".join(_f(x) for x in xs)


def rig_xml(contact_solref: tuple[float, float], bilateral_solref: tuple[float, float],
            impact_solref: tuple[float, float], keyframes: str) -> str:
    """The rig's MJCF text with these solrefs and keyframes.

    The solrefs: the trolley contact's, the bilateral contact's, the weight's strikes'.
    """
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
    weight_half = WEIGHT_HALF_HEIGHT_M
    ys = CORD_OFFSET_Y_M
    frame_top = top + FRAME_Z_M + FRAME_HALF_SIZE_M[2]  # the trolley frame's top, unloaded
    crossbar_z = P.GUIDE_ROPE_TOP_Z_M - CROSSBAR_RADIUS_M  # the crossbar's centre
    # trolley_z's travel: up to the frame's top meeting the crossbar's underside;
    # down to the wheel at the floor, never reached (the bridge holds it)
    trolley_range = vec(P.FLOOR_Z_M - top, crossbar_z - CROSSBAR_RADIUS_M - frame_top)
    impact = f'solref="{vec(*impact_solref)}"'
    impact_imp = vec(IMPACT_IMPEDANCE, IMPACT_IMPEDANCE, 0.001, 0.5, 2)
    frame = f'pos="{vec(0, 0, FRAME_Z_M)}" size="{vec(*FRAME_HALF_SIZE_M)}"'
    hanger = (f'pos="{vec(0, ys, HANGER_HALF_SIZE_M[2])}" size="{vec(*HANGER_HALF_SIZE_M)}"')
    weight_size = vec(WEIGHT_RADIUS_M, weight_half)
    impact_site = vec(WEIGHT_RADIUS_M + 0.002, WEIGHT_RADIUS_M + 0.002, weight_half + 0.002)
    foundation = (f'pos="{vec(P.SPAN_M / 2, ys, P.FLOOR_Z_M + FOUNDATION_HALF_SIZE_M[2])}" '
                  f'size="{vec(*FOUNDATION_HALF_SIZE_M)}"')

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
            f'{pad}  <geom name="seg_{i}_visual" class="segment_visual" pos="{centre}"/>',
        ]
        if i == mid:
            lines += [
                f'{pad}  <site name="midspan_site" pos="{centre}" size="0.004"/>',
                f'{pad}  <site name="midspan_top_site" pos="{vec(seg / 2, 0, half_h)}"'
                ' size="0.002"/>',
            ]
        if i == n - 1:
            lines.append(f'{pad}  <site name="roller_end_site" pos="{vec(seg, 0, 0)}"'
                         ' size="0.003"/>')
        bodies.append("\n".join(lines))
    closing = "\n".join(f"{'  ' * (i + 2)}</body>" for i in reversed(range(n)))
    chain = "\n".join(bodies) + "\n" + closing

    # biasprm of the cord actuator: the cord law, with slack (see crane_mj.rig.cordlaw)
    bias = vec(*cordlaw.CordLaw.from_params().biasprm(cordlaw.Mode.LAW_SLACK))
    rope_xs = (P.SPAN_M / 2 - ROPE_OFFSET_X_M, P.SPAN_M / 2 + ROPE_OFFSET_X_M)
    ry = ROPE_OFFSET_Y_M
    ropes = "\n".join(
        f'    <geom name="guide_rope_{j}_visual" class="visual" type="cylinder" size="0.0015"\n'
        f'          fromto="{vec(x, ry, P.FLOOR_Z_M)} {vec(x, ry, P.GUIDE_ROPE_TOP_Z_M)}"'
        ' material="rope"/>'
        for j, x in enumerate(rope_xs)
    ) + (f'\n    <geom name="guide_crossbar_visual" class="visual" type="cylinder"'
         f' size="{_f(CROSSBAR_RADIUS_M)}"\n'
         f'          fromto="{vec(rope_xs[0], ry, crossbar_z)} {vec(rope_xs[1], ry, crossbar_z)}"'
         ' material="dark_steel"/>')
    pin_half = (-P.FLOOR_Z_M - half_h) / 2  # the supports' half heights, floor to bar
    roller_half = pin_half - 0.01
    bilateral_variants = " and ".join(v for v in variants.VARIANTS
                                      if not variants.get(v).one_sided_contact)
    modes = ", ".join(f"{int(cordlaw.Mode.of(variants.get(v)))} {v}" for v in variants.VARIANTS)
    return f"""<!-- Generated by crane_mj/rig/generator.py from crane_mj/rig/params.py: do not edit.
     Regenerate with: python -m crane_mj.rig.generator

     The crane test rig (Gavrilov 2016) alone: scene.xml includes it and adds the
     floor, the light and the viewer's settings. SI units: m, kg, s, N.

     The cord law needs crane_mj: the cord_law actuator's bias (biastype="user") is
     computed by crane_mj's mjcb_act_bias callback, installed by
     crane_mj.rig.compiled.make_rig or crane_mj.rig.callback.install(). Without it
     the cord carries no force. To get it: pip install crane_mj, then crane-mj view
     (the scene in MuJoCo's viewer with the callback; Enter releases the hook).

     Names are unique across element kinds: bodies are the parts (seg_i, roller,
     trolley, weight), joints their degrees of freedom (pin, bend_i, roller_x,
     trolley_z, weight_x, weight_z); geoms end in _visual (class visual, group 2)
     or _collision (class collision, group 3), sites in _site; sensors are named
     for what they read. -->
<mujoco model="crane_rig">
  <compiler angle="radian" autolimits="true"/>
  <!-- discrete integrator: the hinge springs and every constraint row implicit;
       PGS: half the cost of a step against Newton (benchmarks/drop_speed.py);
       no autoreset: crane_mj reports a diverging run instead -->
  <option timestep="{_f(P.TIMESTEP_S)}" gravity="0 0 {_f(-P.GRAVITY_M_S2)}" integrator="discrete"
          solver="PGS" cone="pyramidal">
    <flag autoreset="disable"/>
  </option>
  <size memory="1M"/>
  <!-- read by crane_mj: the chain's geometry, EI [N m^2], the cord's natural
       length [m], C2 [N/m]; gaugeN_weight: the weight of the right-hand hinge in
       the strain gauge's interpolation between its two hinges -->
  <custom>
    <numeric name="segments" data="{n}"/>
    <numeric name="segment_length" data="{_f(seg)}"/>
    <numeric name="section_height" data="{_f(P.SECTION_HEIGHT_M)}"/>
    <numeric name="EI" data="{_f(ident.EI_N_m2)}"/>
    <numeric name="cord_rest_length" data="{_f(P.CORD_REST_LENGTH_M)}"/>
    <numeric name="contact_stiffness" data="{_f(P.CONTACT_STIFFNESS_N_M)}"/>
{chr(10).join(gauge_custom)}
  </custom>
  <asset>
    <material name="steel" rgba="0.55 0.6 0.7 1"/>
    <material name="dark_steel" rgba="0.3 0.3 0.35 1"/>
    <material name="rope" rgba="0.8 0.8 0.7 1"/>
    <material name="rubber" rgba="0.2 0.2 0.2 1"/>
    <material name="trolley_paint" rgba="0.85 0.55 0.15 1"/>
    <material name="weight_paint" rgba="0.7 0.25 0.2 1"/>
    <material name="yarn" rgba="0.9 0.9 0.2 1"/>
    <material name="invisible" rgba="0 0 0 0"/>
  </asset>
  <default>
    <!-- no geom collides by contype/conaffinity: the contacts are the explicit
         pairs; no mass from density: each mass is given -->
    <geom contype="0" conaffinity="0" density="0"/>
    <default class="visual">
      <geom group="2" contype="0" conaffinity="0"/>
      <default class="segment_visual">
        <geom type="box" size="{vec(seg / 2, half_b, half_h)}" material="steel"/>
      </default>
    </default>
    <default class="collision">
      <geom group="3" contype="0" conaffinity="0"/>
      <default class="segment_collision">
        <!-- the bridge's mass, shared by its segments -->
        <geom type="box" size="{vec(seg / 2, half_b, half_h)}" mass="{_f(P.BRIDGE_MASS_KG / n)}"/>
      </default>
    </default>
    <default class="bend">
      <!-- EI / segment length [N m/rad]: the bending stiffness lumped in each hinge -->
      <joint type="hinge" axis="0 1 0" stiffness="{_f(k_hinge)}"/>
    </default>
  </default>
  <worldbody>
    <geom name="pin_support_visual" class="visual" type="box" pos="{vec(0, 0, -half_h - pin_half)}"
          size="{vec(0.02, 0.03, pin_half)}" material="dark_steel"/>
    <geom name="roller_support_visual" class="visual" type="box"
          pos="{vec(P.SPAN_M, 0, P.FLOOR_Z_M + roller_half)}" size="{vec(0.02, 0.03, roller_half)}"
          material="dark_steel"/>
{ropes}
    <!-- the foundation plate on the floor, under the weight: the hook's thread is
         tied to it, and the weight strikes it if it falls that far -->
    <geom name="foundation_collision" class="collision" type="box"
          {foundation}/>
    <geom name="foundation_visual" class="visual" type="box"
          {foundation} material="dark_steel"/>
    <!-- the ground end of the damper_ground tendon, {_f(DAMPER_LEVER_M)} m below midspan -->
    <site name="ground_anchor_site" pos="{vec(P.SPAN_M / 2, 0, -DAMPER_LEVER_M)}" size="0.003"/>
{chain}
    <body name="roller" pos="{vec(P.SPAN_M, 0, 0)}">
      <joint name="roller_x" type="slide" axis="1 0 0"/>
      <!-- the roller carriage: its mass is this geom's -->
      <geom name="roller_visual" class="visual" type="cylinder" size="{vec(0.01, 0.02)}"
            euler="1.5708 0 0" pos="{vec(0, 0, -half_h - 0.01)}" mass="{_f(ROLLER_MASS_KG)}"
            material="dark_steel"/>
    </body>
    <body name="trolley" pos="{vec(P.SPAN_M / 2, 0, top)}">
      <!-- its range stops the frame's top at the guide ropes' crossbar (a limit
           adds a constraint row only when reached), struck like the weight's
           strikes below; the bridge bounds it from below -->
      <joint name="trolley_z" type="slide" axis="0 0 1" range="{trolley_range}"
             solreflimit="{vec(*impact_solref)}" solimplimit="{impact_imp}"/>
      <!-- slide joints only: the rotational inertia is never used -->
      <inertial pos="0 0 0.02" mass="{_f(P.TROLLEY_MASS_KG)}" diaginertia="0.002 0.002 0.002"/>
      <geom name="wheel_collision" class="collision" type="sphere" size="{_f(r)}"/>
      <geom name="wheel_visual" class="visual" type="sphere" size="{_f(r)}" material="rubber"/>
      <!-- the frame, massless: the weight strikes it when it swings past the hanger -->
      <geom name="trolley_frame_collision" class="collision" type="box" {frame}/>
      <geom name="trolley_frame_visual" class="visual" type="box" {frame}
            material="trolley_paint"/>
      <!-- the hanger, the bracket under the frame the cord hangs from: massless,
           its underside at the cord's top end, so the weight's top strikes it
           when the cord's length reaches zero -->
      <geom name="hanger_collision" class="collision" type="box"
            {hanger}/>
      <geom name="hanger_visual" class="visual" type="box"
            {hanger} material="dark_steel"/>
      <site name="trolley_acc_site" pos="{vec(0, 0, FRAME_Z_M)}" size="0.006"/>
      <!-- the touch sensor sums the normal force of the trolley's contacts inside
           this sphere: the wheel's (a little larger than the wheel), not the
           hanger's, which lie beyond it -->
      <site name="wheel_touch_site" pos="0 0 0" size="{_f(1.1 * r)}"/>
      <site name="cord_top_site" pos="{vec(0, ys, cord_top_z)}" size="0.003"/>
      <!-- the top end of the trolley_bridge tendon, {_f(CONTACT_LEVER_M)} m above the wheel -->
      <site name="lever_top_site" pos="{vec(0, 0, CONTACT_LEVER_M)}" size="0.003"/>
    </body>
    <body name="weight" pos="{vec(P.SPAN_M / 2, ys, weight_top_z - weight_half)}">
      <joint name="weight_x" type="slide" axis="1 0 0"/>
      <joint name="weight_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="{_f(P.WEIGHT_MASS_KG)}" diaginertia="0.003 0.003 0.003"/>
      <geom name="weight_collision" class="collision" type="cylinder" size="{weight_size}"/>
      <geom name="weight_visual" class="visual" type="cylinder" size="{weight_size}"
            material="weight_paint"/>
      <site name="weight_acc_site" pos="0 0 0" size="0.006"/>
      <!-- the weight_impact touch sensor's volume: the cylinder with 2 mm to spare -->
      <site name="weight_impact_site" type="box" size="{impact_site}"/>
      <site name="cord_bottom_site" pos="{vec(0, 0, weight_half)}" size="0.003"/>
    </body>
  </worldbody>
  <contact>
    <!-- the one-sided trolley contact, stiffness C2 = {_f(P.CONTACT_STIFFNESS_N_M)} N/m.
         solref in the direct form (-stiffness, -damping): MuJoCo scales a direct
         stiffness by the row's effective mass and impedance, so this number is C2
         per unit of the force per unit penetration that a stiffness of 1 gives,
         measured on the held rig (generator.calibrated_solrefs). No damping of its
         own: the paper's mu acts through the trolley_bridge tendon.
         solimp (dmin dmax width midpoint power): a constant impedance d = {_f(CONTACT_IMPEDANCE)},
         so the soft contact is a penalty spring of exactly C2 and the force leak
         of MuJoCo's soft constraints is of order d -->
    <pair name="trolley_contact" geom1="wheel_collision" geom2="seg_{mid}_collision" condim="1"
          solref="{vec(*contact_solref)}"
          solimp="{vec(CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.001, 0.5, 2)}"/>
    <!-- the weight's strikes, on the hanger (the cord at zero length), on the
         trolley's frame (the weight swung past the hanger) and on the foundation:
         frictionless (condim 1), as the paper's model has no friction.
         solref in the direct form (-k, -b) per unit effective mass: a spring-damper,
         k = omega^2 and b = 2 zeta omega, that only pushes, with zeta and omega
         such that its rebound over approach speed is the restitution
         {_f(P.WEIGHT_IMPACT_RESTITUTION)} and its push lasts {_f(P.WEIGHT_IMPACT_DURATION_S)} s
         (generator.impact_solref). solimp: a constant impedance d = {_f(IMPACT_IMPEDANCE)},
         at which MuJoCo applies that k and b (it divides a direct solref by d).
         A contact forms only on touching: none while the weight hangs free -->
    <pair name="weight_hanger" geom1="weight_collision" geom2="hanger_collision" condim="1"
          {impact} solimp="{impact_imp}"/>
    <pair name="weight_trolley_frame" geom1="weight_collision" geom2="trolley_frame_collision"
          condim="1" {impact} solimp="{impact_imp}"/>
    <pair name="weight_foundation" geom1="weight_collision" geom2="foundation_collision"
          condim="1" {impact} solimp="{impact_imp}"/>
  </contact>
  <equality>
    <!-- supports' solref: time constant {_f(SUPPORT_SOLREF[0])} s, critically damped:
         they settle by micrometres under the held load -->
    <connect name="roller_support" body1="seg_{n - 1}" body2="roller" anchor="{vec(seg, 0, 0)}"
             solref="{vec(*SUPPORT_SOLREF)}"/>
    <!-- the hook holds weight_z at polycoef[0]: crane_mj writes the keyframe's
         weight_z there when it holds the rig, and releases it by deactivating it -->
    <joint name="hook" joint1="weight_z" polycoef="0 0 0 0 0" solref="{vec(*SUPPORT_SOLREF)}"/>
    <!-- the bilateral contact, inactive in the file: crane_mj activates it (and
         turns the trolley_contact pair off) for the {bilateral_variants}
         variants, whose trolley cannot lift off. It holds trolley_bridge at its
         touching length with the stiffness C2: solref direct, calibrated as the
         contact's; solimp as the contact's -->
    <tendon name="bilateral_contact" tendon1="trolley_bridge" polycoef="0 0 0 0 0"
            active="false" solref="{vec(*bilateral_solref)}"
            solimp="{vec(CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.001, 0.5, 2)}"/>
  </equality>
  <tendon>
    <!-- damping mu [N s/m] of the cord; its force is the cord_law actuator's -->
    <spatial name="cord" damping="{_f(P.DAMPING_KG_S)}" width="0.002" material="yarn">
      <site site="cord_top_site"/>
      <site site="cord_bottom_site"/>
    </spatial>
    <!-- the damper mu from midspan to the ground: {_f(DAMPER_LEVER_M)} m long, so the
         midspan's few mm of horizontal travel leave it vertical (not drawn) -->
    <spatial name="damper_ground" damping="{_f(P.DAMPING_KG_S)}" material="invisible">
      <site site="ground_anchor_site"/>
      <site site="midspan_site"/>
    </spatial>
    <!-- the damper mu from the trolley to midspan (and the bilateral contact's
         spring): a {_f(CONTACT_LEVER_M)} m lever, whose length changes by dx^2 / (2 lever)
         with the midspan's horizontal travel dx, so it reads the vertical gap only
         (not drawn) -->
    <spatial name="trolley_bridge" damping="{_f(P.DAMPING_KG_S)}" material="invisible">
      <site site="midspan_top_site"/>
      <site site="lever_top_site"/>
    </spatial>
  </tendon>
  <actuator>
    <!-- the cord force along the cord tendon, no control (gain 0): the bias of
         crane_mj's callback. biasprm = L0 [m], mode, a [N/m], b [N/m], c [1/m],
         d [m], C3 [N/m], k [N/m]: x = cord length - L0, the law of Eq. 1
         T = (a + b exp(-c x)) x above x = d and C3 x below, k the linear cord.
         mode, set by crane_mj per variant:
           {modes};
         the cord of a one-sided variant carries no force slack, a bilateral
         one's pushes compressed -->
    <general name="cord_law" tendon="cord" gaintype="fixed" gainprm="0" biastype="user"
             biasprm="{bias}"/>
  </actuator>
  <sensor>
    <accelerometer name="trolley_acc" site="trolley_acc_site"/>
    <accelerometer name="weight_acc" site="weight_acc_site"/>
    <!-- the wheel's normal force [N]: 0 while the trolley is off the bridge -->
    <touch name="contact_force" site="wheel_touch_site"/>
    <!-- the normal force of the weight's strikes [N], top or bottom -->
    <touch name="weight_impact" site="weight_impact_site"/>
    <!-- signed gaps [m], negative: the depth of an interpenetration, from the
         collision geoms (a distance sensor on a body reads all its geoms: on the
         trolley, the visual twins have their collision geoms' shapes, so none
         reads a false penetration) -->
    <distance name="gap_weight_trolley" geom1="weight_collision" body2="trolley"
              cutoff="{_f(DISTANCE_CUTOFF_M)}"/>
    <distance name="gap_weight_foundation" geom1="weight_collision" geom2="foundation_collision"
              cutoff="{_f(DISTANCE_CUTOFF_M)}"/>
    <!-- the weight hangs clear of the bar: this gap stays wide -->
    <distance name="gap_weight_bridge" geom1="weight_collision" geom2="seg_{mid}_collision"
              cutoff="{_f(DISTANCE_CUTOFF_M)}"/>
    <distance name="gap_wheel_bridge" geom1="wheel_collision" geom2="seg_{mid}_collision"
              cutoff="{_f(DISTANCE_CUTOFF_M)}"/>
    <framepos name="midspan_pos" objtype="site" objname="midspan_site"/>
    <jointpos name="trolley_z_pos" joint="trolley_z"/>
    <jointpos name="weight_z_pos" joint="weight_z"/>
    <jointpos name="weight_x_pos" joint="weight_x"/>
    <tendonpos name="cord_length" tendon="cord"/>
    <tendonpos name="trolley_bridge_length" tendon="trolley_bridge"/>
    <!-- the strain gauges at a quarter span from either end: the hinge rotations
         either side of each, interpolated by gaugeN_weight -->
{gauges}
  </sensor>
{keyframes}
</mujoco>
"""


def scene_xml(rig_file: str) -> str:
    """The scene's MJCF text: ``rig_file`` included, a floor, a light, the viewer's settings."""
    centre = vec(P.SPAN_M / 2, 0, P.FLOOR_Z_M / 4)
    return f"""<!-- Generated by crane_mj/rig/generator.py: do not edit.
     Regenerate with: python -m crane_mj.rig.generator

     The rig of crane_rig.xml on a floor, lit and framed for a viewer. The cord
     carries force only with crane_mj's callback (see crane_rig.xml):
       crane-mj view                                    the rig held, Enter releases it
       python -m mujoco.viewer --mjcf=models/scene.xml  the stock viewer, no cord force -->
<mujoco model="crane_rig scene">
  <include file="{rig_file}"/>

  <!-- the free camera looks at the middle of the rig, from far enough to see all of
       it (the {_f(CONTACT_LEVER_M)} m lever's site would otherwise set the extent) -->
  <statistic center="{centre}" extent="1.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="90" elevation="-15" offwidth="1280" offheight="720"/>
    <!-- contact force arrows: 2 mm per N -->
    <map force="0.002"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture name="checker" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="checker" texuniform="true" texrepeat="5 5"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="front" pos="{vec(P.SPAN_M / 2, -2, 2)}" dir="0 1 -1"/>
    <!-- scenery: the rig stands on its supports; what the weight can strike is
         the rig's foundation plate, this floor touches nothing -->
    <geom name="floor" type="plane" pos="{vec(P.SPAN_M / 2, 0, P.FLOOR_Z_M)}" size="0 0 0.05"
          material="groundplane" contype="0" conaffinity="0"/>
    <!-- the side view, across the rig's plane -->
    <camera name="side" pos="{vec(P.SPAN_M / 2, -1.9, P.FLOOR_Z_M / 4)}" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""
